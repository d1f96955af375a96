"""Search for a joint certificate with a large robot-level capacity (evidence; the proof decides).

For one joint with gains k, |delta| <= Delta and b in [b-, b+], the search works on the problem
normalised to Delta = 1 (exact scaling law, :mod:`exo_verify.lyapunov.scaling`; the capacity
Gamma = alpha^(m-2) eta is invariant under it, docs/robot_level.md section 3) in two linear
programs over sample points of the homogeneous unit cube (cvxpy + Clarabel):

1. robust: max t  s.t.  t <= V <= 1,  N(b) +- Delta dV/de3 <= -t  at both vertices of b  (the
   per-joint LP with b, and V kept round: its largest and smallest values on the section decide how
   much of the invariant region the reported region of attraction keeps), with the exchange loop
   and the section rebalancing of
   :mod:`exo_verify.lyapunov.search`: is the family able to carry the b range at all?
2. capacity: with alpha fixed, max eta  s.t.  N(b) + Delta |dV/de3| + alpha s_i + eta |u0|^(m-1) <= 0,
   s_i >= |dV/dx2|^((m-1)/(m-2)), V >= tau, |w| <= 1.  The convex constraint on s_i is imposed by
   tangent cuts (Kelley's cutting planes): a cut is added wherever s_i under-estimates the power;
   violating points of a fine grid and random points join the working set.

The coefficients are then fixed as exact rationals for the given gains and Delta
(:func:`exo_verify.lyapunov.exact_coefficients`), and :func:`capacity_pair` picks, from samples of
the exact V, the pair (alpha, eta) to prove.  Nothing here is a proof.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .. import scaling
from ..certify import exact_coefficients
from ..proof.branch_and_bound import section
from ..search.family import prepare_family
from ..search.sampling import cube_grid, random_face_points
from .rates import evaluate, robot_rates_function

T_MIN = 1e-10
#: share of the robust LP's margin kept as a margin by the capacity LP
MARGIN_SHARE = 0.1


@dataclass
class JointSearch:
    """Outcome of :func:`search_joint` (exact coefficients for the given gains and Delta)."""

    found: bool
    family: str
    terms: list = field(default_factory=list)
    coefficients: list = field(default_factory=list)
    gamma_estimate: float = 0.0
    robust_margin: float = float("nan")
    reason: str = ""
    section: tuple = ()      # x half-widths (e-units) of the section the search balanced V on


def _rows(f, fam, X, k):
    T, N0, N1, G, D, U = evaluate(f, X * fam.scale, k)
    B = fam.basis
    return T @ B, N0 @ B, N1 @ B, G @ B, D @ B, U


def _solve(prob) -> bool:
    import cvxpy as cp

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.CLARABEL, max_iter=300)
    except cp.error.SolverError:
        return False
    return prob.status in ("optimal", "optimal_inaccurate")


def _robust_lp(fam, f, k, b_range, X, fine):
    """Step 1; returns (margin t, coefficients w, working set) with the section rebalanced."""
    import cvxpy as cp

    m = float(fam.terms[0].degree)
    t_val, adapt = -np.inf, 2
    for _ in range(15):
        T, N0, N1, G, D, U = _rows(f, fam, X, k)
        y, t = cp.Variable(fam.basis.shape[1]), cp.Variable()
        cons = [T @ y >= t, T @ y <= 1, fam.basis @ y <= 1, fam.basis @ y >= -1, t <= 1]
        cons += [(N0 + b * N1) @ y + sg * (G @ y) <= -t for b in b_range for sg in (1, -1)]
        if not _solve(cp.Problem(cp.Maximize(t), cons)) or not t.value > T_MIN:
            return -np.inf, None, X
        t_val, yv = float(t.value), y.value
        if adapt > 0:
            axis = _rows(f, fam, np.eye(3), k)[0] @ yv
            if np.all(axis > 0):
                factor = np.clip((axis[0] / axis) ** (1.0 / m), 0.2, 5.0)
                if np.max(np.abs(np.log(factor))) > np.log(1.5):
                    fam.scale = fam.scale * factor
                    adapt -= 1
                    continue
        T, N0, N1, G, D, U = _rows(f, fam, fine, k)
        worst = np.max([(N0 + b * N1) @ yv for b in b_range], axis=0) + np.abs(G @ yv)
        score = np.maximum(t_val / 2 - T @ yv, worst + t_val / 2)
        bad = np.argsort(-score)[:60]
        bad = bad[score[bad] > 0]
        if bad.size == 0:
            return t_val, fam.basis @ yv, X
        X = np.vstack([X, fine[bad]])
    return -np.inf, None, X


def _capacity_lp(fam, f, k, b_range, X, fine, alpha0: float, margin: float, rounds: int = 40):
    """Step 2; returns (eta, w) for the normalised problem (eta 0 when it fails).  ``margin`` keeps
    V >= margin and Phi <= -margin (a share of the robust margin: a settling-time bound needs it)."""
    import cvxpy as cp

    m = int(fam.terms[0].degree)
    p = (m - 1) / (m - 2)
    cuts: dict = {}
    best = (0.0, None)
    Rf = _rows(f, fam, fine, k)
    for _ in range(rounds):
        T, N0, N1, G, D, U = _rows(f, fam, X, k)
        Um = np.abs(U) ** (m - 1)
        n = X.shape[0]
        y, eta, s = cp.Variable(fam.basis.shape[1]), cp.Variable(), cp.Variable(n)
        cons = [T @ y >= margin, fam.basis @ y <= 1, fam.basis @ y >= -1, eta >= 0, s >= 0]
        cons += [(N0 + b * N1) @ y + cp.abs(G @ y) + alpha0 * s + eta * Um <= -margin for b in b_range]
        if cuts:
            idx = np.array([i for i, a in cuts.items() for _ in a])
            slope = np.array([p * v ** (p - 1) for a in cuts.values() for v in a])
            off = np.array([(p - 1) * v ** p for a in cuts.values() for v in a])
            Dw = D[idx] @ y
            cons += [s[idx] >= cp.multiply(slope, Dw) - off, s[idx] >= -cp.multiply(slope, Dw) - off]
        if not _solve(cp.Problem(cp.Maximize(eta), cons)) or y.value is None:
            break
        yv, ev = y.value, float(eta.value)
        dw = np.abs(D @ yv)
        new_cuts = np.nonzero(dw ** p > s.value * (1 + 1e-6) + 1e-12)[0]
        for i in new_cuts:
            cuts.setdefault(int(i), []).append(max(float(dw[i]), 1e-12))
        T2, N02, N12, G2, D2, U2 = Rf
        phi = (np.max([(N02 + b * N12) @ yv for b in b_range], axis=0) + np.abs(G2 @ yv)
               + alpha0 * np.abs(D2 @ yv) ** p + ev * np.abs(U2) ** (m - 1))
        bad = np.argsort(-phi)[:40]
        bad = bad[(phi[bad] > -margin / 2) | (T2[bad] @ yv <= margin / 2)]
        if new_cuts.size == 0 and bad.size == 0:
            return ev, fam.basis @ yv
        if bad.size:
            X = np.vstack([X, fine[bad]])
        best = (ev, fam.basis @ yv)
    return 0.0, best[1]


def search_joint(controller: str, gains: dict, delta: float, b_range, family: str, coupled: bool = True,
                 alpha0: float = 1.0, margin_share: float = MARGIN_SHARE, n_random: int = 6000,
                 seed: int = 1) -> JointSearch:
    """Search (see the module docstring); ``gains`` and ``delta`` (rad/s^3) as given.  Without
    coupling (``coupled=False``) the robust LP's coefficients are the certificate (largest margin)."""
    kn = scaling.normalise(controller, gains, delta)
    k = [kn["k1"], kn["k2"], kn["k3"]]
    fam = prepare_family(controller, family, kn)
    if int(fam.terms[0].degree) < 3 or fam.basis.shape[1] == 0:
        return JointSearch(False, family, reason=f"family {family} has no admissible coefficients of degree >= 3")
    f = robot_rates_function(controller, fam.terms)
    b_range = tuple(float(b) for b in b_range)
    fine = np.vstack([cube_grid(controller, 30), random_face_points(controller, n_random, np.random.default_rng(seed))])
    t_rob, w_rob, X = _robust_lp(fam, f, k, b_range, cube_grid(controller, 6), fine)
    if not t_rob > T_MIN:
        return JointSearch(False, family, reason=f"family {family} cannot carry b in [{b_range[0]:g}, {b_range[1]:g}] "
                                                 f"with |delta| <= {delta:g} (robust LP infeasible)")
    if not coupled:
        return _exact(controller, family, fam, gains, delta, w_rob, t_rob, 0.0,
                      f"robust LP margin {t_rob:.3g} (normalised; samples, not a proof)")
    eta, w = _capacity_lp(fam, f, k, b_range, X, fine, alpha0, margin_share * t_rob)
    if w is None or not eta > 0:
        return JointSearch(False, family, robust_margin=t_rob,
                           reason=f"family {family}: the capacity LP found no positive eta")
    m = int(fam.terms[0].degree)
    return _exact(controller, family, fam, gains, delta, w, t_rob, alpha0 ** (m - 2) * eta,
                  f"robust LP margin {t_rob:.3g}; capacity LP eta {eta:.3g} at alpha {alpha0:g} "
                  f"(normalised; samples, not a proof)")


def _exact(controller, family, fam, gains, delta, w, t_rob, gamma, reason) -> JointSearch:
    coeffs, fam_e, exact = exact_coefficients(controller, family, fam.terms, gains, delta, fam, w)
    if not exact:
        return JointSearch(False, family, robust_margin=t_rob, reason="singular constraints not exact")
    return JointSearch(True, family, list(fam.terms), coeffs, gamma, t_rob, reason,
                       tuple(float(v) for v in fam_e.scale))


def capacity_pair(controller: str, gains: dict, delta: float, b_range, terms, coeffs, section_box=None,
                  n_random: int = 20000, seed: int = 7) -> Optional[tuple]:
    """(alpha, eta, Gamma) maximising alpha^(m-2) eta for the exact V on samples of its section
    (e-units; ``section_box`` x half-widths, default :func:`exo_verify.lyapunov.proof.section`);
    None when no positive pair exists."""
    m = int(terms[0].degree)
    p = (m - 1) / (m - 2)
    f = robot_rates_function(controller, terms)
    X = np.vstack([cube_grid(controller, 40), random_face_points(controller, n_random, np.random.default_rng(seed))])
    X = X * np.array(section(delta) if section_box is None else section_box)
    w = np.array([float(c) for c in coeffs])
    T, N0, N1, G, D, U = evaluate(f, X, [gains["k1"], gains["k2"], gains["k3"]])
    A = -(np.max([(N0 + float(b) * N1) @ w for b in b_range], axis=0) + float(delta) * np.abs(G @ w))
    if np.any(A <= 0) or np.any(T @ w <= 0):
        return None
    Dp, Um = np.abs(D @ w) ** p, np.abs(U) ** (m - 1)
    best = None
    for alpha in np.geomspace(1e-12, 1e12, 481) * (A.min() / max(Dp.max(), 1e-300)):
        rem = A - alpha * Dp
        if np.any(rem <= 0):
            continue
        eta = float(np.min(rem[Um > 0] / Um[Um > 0])) if np.any(Um > 0) else 1.0
        g = alpha ** (m - 2) * eta
        if best is None or g > best[2]:
            best = (float(alpha), eta, g)
    return best

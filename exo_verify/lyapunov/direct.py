"""Direct search for Lyapunov coefficients: an LP on a working set plus an exchange loop.

Everything here is about one joint: gains k = (k1, k2, k3) and a bound Delta on
|d f/dt|.  Callers normally pass gains normalised to Delta = 1 by the exact scaling law
(:mod:`.scaling`), which keeps the coefficient sizes balanced.

Sampling coordinates: x = (sgn(e1)|e1|^(1/3), sgn(z2)|z2|^(1/2), e3) with z2 = e2 (DIC) or
psi (3-STA), on the faces of the homogeneous unit cube max|x_i| = 1.  V is even and the
field odd, so the worst-case V-dot satisfies Vdot(-x, -s) = Vdot(x, s): only the closed
half where the switching variable (e1 for DIC, psi for 3-STA) is >= 0 is sampled, with
s = +1 -- this covers the other side with s = -1, and on the switching surface both sign
values (the Filippov set is their convex hull, V-dot is affine in s).

LP (cvxpy + Clarabel), variables the free coefficients y (w = N y, N an exact basis of the
singular equality constraints of :mod:`.monomials`) and a margin t:

    max t  s.t.  V(x_i) >= t,  Vdot_nom(x_i) +/- Delta * dV/de3(x_i) <= -t,
                 singular non-negative monomials: coefficient <= 0,  -1 <= w <= 1.

The worst case over |df/dt| <= Delta is nominal V-dot + Delta*|dV/de3| (exact, affine).
An exchange loop adds the worst points of a fine grid and of local maximisation (CasADi
nlpsol / IPOPT) until none violates, or the LP optimum t <= 0 proves that no coefficients of
this family satisfy the conditions even on the finite working set.

A successful search is a *search* result: it is evidence, not a proof.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from fractions import Fraction as Fr
from typing import Optional

import casadi as ca
import numpy as np

from . import candidates, monomials

SWITCHING_COORD = {"dic": 0, "3sta": 1}
SINGULAR_MIN_X1 = 1e-3      # 3-STA samples keep |x1| >= this (|e1|^(-1/3) = 1/|x1|)
T_INFEASIBLE = 1e-10


# ---------------------------------------------------------------------------------------
# sampling on the homogeneous unit cube

def face_list(controller: str):
    """The half-cube faces sampled: (fixed coordinate j, value +/-1)."""
    sc = SWITCHING_COORD[controller]
    return [(j, v) for j in range(3) for v in (1.0, -1.0) if not (j == sc and v < 0)]


def _axis(n: int, half: bool, shift: float = 0.0) -> np.ndarray:
    if half:
        a = (np.arange(n + 1) + shift) / n
        return np.clip(a, 0.0, 1.0)
    a = (np.arange(-n, n + 1) + shift) / n
    return np.clip(a, -1.0, 1.0)


def cube_grid(controller: str, n: int, shift: float = 0.0) -> np.ndarray:
    """Grid points (P, 3) in x on the sampled half of the unit-cube faces, n steps per unit."""
    sc = SWITCHING_COORD[controller]
    pts = []
    for j, v in face_list(controller):
        others = [i for i in range(3) if i != j]
        axes = [_axis(n, i == sc, shift) for i in others]
        A, B = np.meshgrid(*axes, indexing="ij")
        P = np.empty((A.size, 3))
        P[:, j] = v
        P[:, others[0]] = A.ravel()
        P[:, others[1]] = B.ravel()
        pts.append(P)
    return _regularise(controller, np.unique(np.vstack(pts), axis=0))


def random_face_points(controller: str, n: int, rng) -> np.ndarray:
    """n random points (n, 3) on the sampled half faces, uniform in x, clustered near x1 = 0
    for a third of them (where |e1|^(1/3) changes fastest)."""
    faces = face_list(controller)
    sc = SWITCHING_COORD[controller]
    P = rng.uniform(-1, 1, size=(n, 3))
    P[:, sc] = np.abs(P[:, sc])
    near = rng.random(n) < 1 / 3
    P[near, 0] = np.sign(P[near, 0]) * np.abs(P[near, 0]) ** 4
    f = rng.integers(0, len(faces), size=n)
    for idx, (j, v) in enumerate(faces):
        P[f == idx, j] = v
    return _regularise(controller, P)


def _regularise(controller: str, P: np.ndarray) -> np.ndarray:
    if controller == "3sta":
        small = np.abs(P[:, 0]) < SINGULAR_MIN_X1
        P = P.copy()
        P[small, 0] = np.where(P[small, 0] < 0, -SINGULAR_MIN_X1, SINGULAR_MIN_X1)
    return P


# ---------------------------------------------------------------------------------------
# the family, its exact structure and fast evaluation

@dataclass
class Family:
    """A candidate family prepared for one controller and one gain set."""

    controller: str
    name: str
    terms: list
    basis: np.ndarray            # (n_terms, n_free): w = basis @ y
    basis_exact: list            # the same as lists of Fractions
    le_rows: np.ndarray          # (m, n_terms): singular non-negative monomials, row.w <= 0
    le_exact: list
    rates: ca.Function
    scale: np.ndarray = field(default_factory=lambda: np.ones(3))   # x = scale * (unit-cube point)


_RATES = {}


def rates_function(controller: str, family: str, terms) -> ca.Function:
    """Cached :func:`candidates.term_rates_function`, mapped over many points."""
    key = (controller, family, tuple(terms))
    if key not in _RATES:
        _RATES[key] = candidates.term_rates_function(controller, terms)
    return _RATES[key]


def prepare_family(controller: str, family: str, gains: dict, terms=None) -> Family:
    """Exact singular constraints and the free-coefficient basis for ``gains``."""
    terms = list(terms) if terms is not None else candidates.family_terms(controller, family)
    g = {k: Fr(float(gains[k])) for k in ("k1", "k2", "k3")}
    eq, le, _, _ = monomials.singular_constraints(controller, terms, g)
    basis = monomials.nullspace(eq, len(terms))
    B = np.array([[float(v) for v in b] for b in basis]).T.reshape(len(terms), len(basis))
    L = np.array([[float(v) for v in r] for r in le]).reshape(len(le), len(terms))
    return Family(controller, family, terms, B, basis, L, le, rates_function(controller, family, terms),
                  initial_scale(controller, gains))


def initial_scale(controller: str, gains: dict) -> np.ndarray:
    """Anisotropic section of the dilation orbits: x = scale * (point of the unit cube).

    Any set max(|x_j| / scale_j) = 1 meets every dilation orbit once, so it is as valid as
    the unit cube; balancing the coordinates by the gains keeps the LP margins of one order.
    DIC: e3 balances k1 [e1]^(1/3), e2 balances k1 via k2 [e2]^(1/2).  3-STA: psi balances
    k2 [e1]^(2/3) and e3 balances k1 [psi]^(1/2).
    """
    k1, k2 = float(gains["k1"]), float(gains["k2"])
    if controller == "dic":
        return np.array([1.0, max(k1 / k2, 1.0), k1])
    return np.array([1.0, k2 ** 0.5, k1 * k2 ** 0.5])


def evaluate_rates(fam: Family, X: np.ndarray, k, s: float = 1.0):
    """Per-term (T, Tdot, G), each (P, n_terms), at unit-cube points X (P, 3) (x = scale*X)."""
    X = X * fam.scale
    F = fam.rates.map(X.shape[0])
    T, Td, G = F(X.T, np.tile(np.asarray(k, float).reshape(3, 1), (1, X.shape[0])), s)
    return np.array(T).T, np.array(Td).T, np.array(G).T


def margins(fam: Family, X: np.ndarray, k, delta: float, w: np.ndarray):
    """V(x) and worst-case V-dot W(x) = w.Tdot + delta*|w.G| at the points X (P, 3)."""
    T, Td, G = evaluate_rates(fam, X, k)
    return T @ w, Td @ w + delta * np.abs(G @ w)


# ---------------------------------------------------------------------------------------
# LP

def solve_lp(fam: Family, rows, delta: float, extra_eq=None):
    """Solve the LP on precomputed rows (T, Tdot, G at the working set).

    Returns (t, w, y): the optimal margin and coefficients (w = basis @ y).
    """
    import cvxpy as cp

    T, Td, G = rows
    B = fam.basis
    nf = B.shape[1]
    if nf == 0:
        return -np.inf, np.zeros(len(fam.terms)), np.zeros(0)
    y, t = cp.Variable(nf), cp.Variable()
    TB, DB, GB = T @ B, Td @ B, G @ B
    cons = [TB @ y >= t, DB @ y + delta * (GB @ y) <= -t, DB @ y - delta * (GB @ y) <= -t,
            B @ y <= 1, B @ y >= -1, t <= 1]
    if fam.le_rows.shape[0]:
        cons.append((fam.le_rows @ B) @ y <= 0)
    if extra_eq is not None and len(extra_eq):
        cons.append((np.asarray(extra_eq) @ B) @ y == 0)
    prob = cp.Problem(cp.Maximize(t), cons)
    try:
        with warnings.catch_warnings():      # "inaccurate" optima are re-checked downstream anyway
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12,
                       max_iter=200)
    except cp.error.SolverError:
        return -np.inf, np.zeros(len(fam.terms)), np.zeros(nf)
    if t.value is None or prob.status not in ("optimal", "optimal_inaccurate"):
        return -np.inf, np.zeros(len(fam.terms)), np.zeros(nf)
    yv = np.asarray(y.value, float)
    return float(t.value), B @ yv, yv


# ---------------------------------------------------------------------------------------
# local maximisation (IPOPT)

_NLP = {}


def _face_nlp(fam: Family, j: int, v: float, kind: str):
    """nlpsol minimising V (kind 'V') or maximising w.Tdot + sigma*delta*w.G ('W+'/'W-')
    over the face x_j = v, parameters p = (w, k, delta)."""
    key = (fam.controller, fam.name, tuple(fam.terms), j, v, kind)
    if key in _NLP:
        return _NLP[key]
    n = len(fam.terms)
    y = ca.SX.sym("y", 2)
    p = ca.SX.sym("p", n + 7)
    w, k, delta, scale = p[:n], p[n:n + 3], p[n + 3], p[n + 4:n + 7]
    others = [i for i in range(3) if i != j]
    xs = [None, None, None]
    xs[j] = ca.SX(v)
    xs[others[0]], xs[others[1]] = y[0], y[1]
    T, Td, G = fam.rates(ca.vertcat(*xs) * scale, k, 1.0)
    if kind == "V":
        obj = ca.dot(w, T)
    else:
        sigma = 1.0 if kind == "W+" else -1.0
        obj = -(ca.dot(w, Td) + sigma * delta * ca.dot(w, G))
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.max_iter": 40, "ipopt.tol": 1e-8,
            "ipopt.sb": "yes", "show_eval_warnings": False, "calc_lam_p": False, "calc_lam_x": False}
    solver = ca.nlpsol(f"local_{j}_{'p' if v > 0 else 'm'}_{'V' if kind == 'V' else ('Wp' if kind == 'W+' else 'Wm')}", "ipopt", {"x": y, "p": p, "f": obj}, opts)
    _NLP[key] = (solver, others)
    return _NLP[key]


def local_worst(fam: Family, k, delta: float, w: np.ndarray, starts: np.ndarray, kind: str):
    """Refine start points (P, 3) by local optimisation; returns the refined points (P, 3)."""
    sc = SWITCHING_COORD[fam.controller]
    out = []
    p = np.concatenate([w, np.asarray(k, float), [delta], fam.scale])
    for x0 in starts:
        j = int(np.argmax(np.abs(x0)))
        v = float(np.sign(x0[j])) or 1.0
        if j == sc and v < 0:
            continue
        solver, others = _face_nlp(fam, j, v, kind)
        lb = [0.0 if i == sc else -1.0 for i in others]
        start = np.clip(x0[others] + 1e-6 * (np.abs(x0[others]) < 1e-6), lb, 1.0)
        try:
            res = solver(x0=start, p=p, lbx=lb, ubx=[1.0, 1.0])
            yopt = np.array(res["x"]).ravel()
        except RuntimeError:
            continue
        if not np.all(np.isfinite(yopt)):
            continue
        x = np.array(x0, float)
        x[j] = v
        x[others] = np.clip(yopt, lb, 1.0)
        out.append(x)
    return _regularise(fam.controller, np.array(out).reshape(-1, 3))


# ---------------------------------------------------------------------------------------
# exchange loop

@dataclass
class SearchResult:
    """Outcome of :func:`search` for one gain set (normally normalised to Delta = 1)."""

    feasible: bool              # the exchange loop converged with margin t > 0
    t: float                    # LP margin on the final working set
    w: np.ndarray               # coefficients (float), one per term
    rounds: int
    n_working: int
    reason: str
    worst_v: float = np.nan     # min V on the fine grid (+ local refinement)
    worst_vdot: float = np.nan  # max worst-case V-dot there
    working: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


def initial_working_set(controller: str, n: int = 6) -> np.ndarray:
    return cube_grid(controller, n)


def search(fam: Family, k, delta: float = 1.0, working: Optional[np.ndarray] = None,
           fine_n: int = 36, max_rounds: int = 15, add_per_round: int = 60,
           local_starts: int = 8, n_random: int = 3000, seed: int = 1, adapt: int = 2) -> SearchResult:
    """LP + exchange loop for one gain set; see the module docstring.

    Each round: solve the LP on the working set; evaluate the fine grid and fresh random
    points; refine the worst ones by IPOPT; add every point where V < t/2 or the worst-case
    V-dot > -t/2 (t/4 for the refined ones).  Converged when no point is added.  The first
    ``adapt`` feasible rounds also rebalance ``fam.scale`` (equal V on the three axes).
    """
    rng = np.random.default_rng(seed)
    X = initial_working_set(fam.controller) if working is None else working
    fine = cube_grid(fam.controller, fine_n, shift=0.0)
    cache = {}

    def rates(P, key=None):
        if key is not None and key in cache:
            return cache[key]
        r = evaluate_rates(fam, P, k)
        if key is not None:
            cache[key] = r
        return r

    t, w = -np.inf, np.zeros(len(fam.terms))
    m = float(fam.terms[0].degree)
    for rnd in range(1, max_rounds + 1):
        rows = rates(X)
        t, w, _ = solve_lp(fam, rows, delta)
        if not t > T_INFEASIBLE:
            return SearchResult(False, t, w, rnd, X.shape[0],
                                f"family infeasible: the LP has no positive margin on {X.shape[0]} points",
                                working=X)
        if adapt > 0:
            axis = evaluate_rates(fam, np.eye(3), k)[0] @ w
            if np.all(axis > 0):
                factor = np.clip((axis[0] / axis) ** (1.0 / m), 0.2, 5.0)
                if np.max(np.abs(np.log(factor))) > np.log(1.5):
                    fam.scale = fam.scale * factor
                    cache.clear()
                    adapt -= 1
                    continue
        P = np.vstack([fine, random_face_points(fam.controller, n_random, rng)])
        Tf, Tdf, Gf = rates(fine, "fine")
        Tr, Tdr, Gr = rates(P[fine.shape[0]:])
        Tf, Tdf, Gf = np.vstack([Tf, Tr]), np.vstack([Tdf, Tdr]), np.vstack([Gf, Gr])
        V, Gw = Tf @ w, Gf @ w
        W = Tdf @ w + delta * np.abs(Gw)
        score = np.maximum(t / 2 - V, W + t / 2)            # > 0: violated
        bad = np.argsort(-score)[:add_per_round]
        new = [P[bad[score[bad] > 0]]]
        starts_v = P[np.argsort(V)[:local_starts]]
        orderW = np.argsort(-W)[:2 * local_starts]
        loc = [local_worst(fam, k, delta, w, starts_v, "V")]
        for sig, kind in ((1, "W+"), (-1, "W-")):
            st = P[orderW[np.sign(Gw[orderW]) == sig]]
            if len(st):
                loc.append(local_worst(fam, k, delta, w, st, kind))
        loc = np.vstack(loc)
        lv, lw = margins(fam, loc, k, delta, w) if len(loc) else (np.zeros(0), np.zeros(0))
        new.append(loc[np.maximum(t / 4 - lv, lw + t / 4) > 0])
        new = np.vstack(new)
        if new.shape[0] == 0:
            return SearchResult(True, t, w, rnd, X.shape[0], "exchange loop converged",
                                min(V.min(), lv.min(initial=np.inf)), max(W.max(), lw.max(initial=-np.inf)),
                                working=X)
        X = np.vstack([X, new])
    return SearchResult(False, t, w, max_rounds, X.shape[0],
                        f"exchange loop did not converge in {max_rounds} rounds", working=X)


# ---------------------------------------------------------------------------------------
# independent dense re-check

@dataclass
class DenseCheck:
    """Sampled evidence on a grid the search never saw (NOT a proof)."""

    passed: bool
    n_points: int
    min_v: float
    max_vdot: float
    worst_point: list           # x-coordinates of the worst (largest) V-dot
    violators: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # unit-cube points


def dense_check(fam: Family, k, delta: float, w: np.ndarray, n: int = 57, n_random: int = 20000,
                seed: int = 12345, local: bool = True) -> DenseCheck:
    """Re-check V > 0 and worst-case V-dot < 0 on a shifted grid (``n`` steps per unit, offset
    by half a step: different resolution and offset from the search grids) plus random points
    (``seed``) and local maximisation from its worst points."""
    rng = np.random.default_rng(seed)
    X = np.vstack([cube_grid(fam.controller, n, shift=0.5), cube_grid(fam.controller, 7),
                   random_face_points(fam.controller, n_random, rng)])
    V, W = margins(fam, X, k, delta, w)
    if local:
        starts = X[np.argsort(-W)[:4]]
        G = evaluate_rates(fam, starts, k)[2] @ w
        loc = [local_worst(fam, k, delta, w, X[np.argsort(V)[:4]], "V")]
        for sig, kind in ((1, "W+"), (-1, "W-")):
            st = starts[np.sign(G) == sig]
            if len(st):
                loc.append(local_worst(fam, k, delta, w, st, kind))
        loc = np.vstack(loc)
        if len(loc):
            lv, lw = margins(fam, loc, k, delta, w)
            X, V, W = np.vstack([X, loc]), np.concatenate([V, lv]), np.concatenate([W, lw])
    i = int(np.argmax(W))
    score = np.maximum(-V, W)
    worst = np.argsort(-score)[:40]
    return DenseCheck(bool(V.min() > 0 and W.max() < 0), int(X.shape[0]), float(V.min()), float(W.max()),
                      [float(v) for v in X[i] * fam.scale], X[worst[score[worst] >= 0]])

"""Certificate stages of one joint: search coefficients, fix them exactly, re-check, prove.

* :func:`search_coefficients` -- LP + exchange at Delta, run on the problem normalised to
  Delta = 1 by the exact scaling law (:mod:`.scaling`);
* :func:`exact_coefficients` -- the coefficients mapped back to the given gains and Delta
  (V_e(e) = V_z(e / Delta)) as exact rationals, inside the exact null space of the singular
  constraints, so 3-STA's |e1|^(-1/3) monomials vanish exactly;
* :func:`search_certificate` -- search, fix, dense re-check (violators go back into the working
  set): a :class:`CertificateSearch` at the "numerically verified" level or nothing;
* :func:`prove_certificate` -- the interval proof of the exact coefficients (:mod:`.proof`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction as Fr
from typing import Callable, Optional

import numpy as np

from ..defaults import PROOF_SPLIT
from . import scaling
from .proof import ProofBudget, ProofResult, check_split, prove
from .search import dense_check, prepare_family, search
from .search.constraints import satisfied


def _finite(x):
    return float(x) if np.isfinite(x) else None


def search_coefficients(controller: str, family: str, gains: dict, delta: float, working=None, **options):
    """LP + exchange at ``delta`` by normalising to Delta = 1; returns (Family, SearchResult).
    ``options`` go to :func:`.search.search` (e.g. ``local_starts=0``: no IPOPT refinement)."""
    kn = scaling.normalise(controller, gains, delta)
    fam = prepare_family(controller, family, kn)
    res = search(fam, [kn["k1"], kn["k2"], kn["k3"]], 1.0, working=working, **options)
    return fam, res


def infeasible_states(controller: str, gains: dict, delta: float, fam, res):
    """States on which ``fam`` has no certificate, from a search ``res`` of :func:`search_coefficients`
    that ended without positive margin (:func:`.search.infeasibility.infeasible_points`); None when
    the search ended otherwise.  Coordinates of the problem normalised to Delta = 1."""
    from .search.infeasibility import infeasible_points

    if not res.lp_infeasible or res.working.shape[0] == 0:
        return None
    kn = scaling.normalise(controller, gains, delta)
    return infeasible_points(fam, [kn["k1"], kn["k2"], kn["k3"]], 1.0, res.working, checked=True,
                             support=res.support)


def family_infeasible_on(controller: str, family: str, gains: dict, delta: float, states):
    """(infeasible, states): whether the family's LP at ``gains`` has no positive margin on
    ``states`` (normalised coordinates, as :func:`infeasible_states` gives them) -- then the
    family cannot certify ``gains`` -- and, if so, the states that carry it: all of them when there
    are at most 4 (n_free + 1), else the few of a basic solution (all when no smaller set does)."""
    from .search.family import evaluate_rates
    from .search.infeasibility import infeasible_points, no_margin

    kn = scaling.normalise(controller, gains, delta)
    fam = prepare_family(controller, family, kn)
    k = [kn["k1"], kn["k2"], kn["k3"]]
    x = np.asarray(states, float).reshape(-1, 3)
    X = x / fam.scale
    rows = evaluate_rates(fam, X, k)
    if not no_margin(fam, rows, 1.0):
        return False, None
    if x.shape[0] <= 4 * (fam.basis.shape[1] + 1):
        return True, x
    S = infeasible_points(fam, k, 1.0, X, checked=True, rows=rows)
    return True, (x if S is None else S)


def search_common_certificate(controller: str, family: str, gains_list, delta: float):
    """Exact coefficients (terms, coefficients) of one V found for every gain set of ``gains_list`` by
    :func:`.search.robust.search_many` (the problem normalised to Delta = 1 by the scaling law, the
    states of the first gain set's section), or None.  Only for controllers whose singular
    constraints are empty at every gain set (DIC), so the same coefficients are admissible at all.
    Evidence, not a proof: the caller proves them at each gain set."""
    from .search.constraints import never_singular
    from .search.robust import search_many

    kns = [scaling.normalise(controller, g, delta) for g in gains_list]
    fam = prepare_family(controller, family, kns[0])
    if not never_singular(controller, fam.terms):
        return None
    res = search_many(fam, [[kn["k1"], kn["k2"], kn["k3"]] for kn in kns], 1.0, fine_n=24, n_random=1000,
                      max_rounds=8)
    if not res.feasible:
        return None
    coeffs, _, exact = exact_coefficients(controller, family, fam.terms, gains_list[0], delta, fam, res.w)
    return (list(fam.terms), coeffs) if exact else None


#: steps per unit of the grid :func:`violated_at_samples` evaluates
SAMPLE_STEPS = 12


def violated_at_samples(controller: str, family: str, gains: dict, delta: float, terms, coeffs) -> bool:
    """True when the coefficients give V < 0 or a worst-case V-dot > 0 at a grid point of the
    search's unit-cube faces (:data:`SAMPLE_STEPS` per unit), by more than a bound on the float
    evaluation's error (1e-9 of the sum of the terms' magnitudes).  Then V is no certificate at
    ``gains``: an interval proof shows V > 0 and worst-case V-dot < 0 at every state, so it cannot
    succeed, and a caller may skip it.  False says nothing (samples are not a proof)."""
    from .search.family import evaluate_rates
    from .search.sampling import cube_grid

    fam = prepare_family(controller, family, gains, terms)
    w = np.array([float(c) for c in coeffs])
    k = [gains["k1"], gains["k2"], gains["k3"]]
    grid = cube_grid(controller, SAMPLE_STEPS)
    first = np.zeros(grid.shape[0], dtype=bool)
    first[::SAMPLE_STRIDE] = True
    # every SAMPLE_STRIDE-th point first: most certificates that fail here fail there already, and
    # the answer is the same as the whole grid's (any point of it violating)
    return any(_violated(evaluate_rates(fam, grid[part], k), w, delta) for part in (first, ~first))


#: stride of the first pass of :func:`violated_at_samples` over its grid
SAMPLE_STRIDE = 8


def _violated(rates, w, delta) -> bool:
    """V < 0 or worst-case V-dot > 0 at one of the points of ``rates`` = (T, Tdot, G), beyond 1e-9 of
    the terms' summed magnitudes there."""
    T, Td, G = rates
    V, W = T @ w, Td @ w + delta * np.abs(G @ w)
    aw = np.abs(w)
    tol_v, tol_w = 1e-9 * (np.abs(T) @ aw), 1e-9 * (np.abs(Td) @ aw + delta * (np.abs(G) @ aw))
    return bool(np.any(V < -tol_v) or np.any(W > tol_w))


def exact_coefficients(controller, family, terms, gains, delta, fam_norm, w_norm):
    """Map normalised coefficients to the given gains and Delta, as exact rationals.

    V_e(e) = V_z(e / Delta); the result lies exactly in the null space of the singular
    equality constraints of the *given* gains (3-STA), so those monomials vanish exactly.
    Returns (coefficients, family prepared for the given gains, singular constraints exact).
    """
    w = np.array([wi * scaling.coefficient_factor(t, delta) for wi, t in zip(w_norm, terms)])
    w = w / np.max(np.abs(w))
    fam = prepare_family(controller, family, gains, terms)
    y, *_ = np.linalg.lstsq(fam.basis, w, rcond=None)
    y_exact = [Fr(float(v)) for v in y]  # exact binary values: no coefficient is rounded away at any scale
    coeffs = [sum((b[i] * yv for b, yv in zip(fam.basis_exact, y_exact)), Fr(0)) for i in range(len(terms))]
    fam.scale = fam_norm.scale * np.array([delta ** (1 / 3), delta ** 0.5, delta])
    return coeffs, fam, satisfied(fam.eq_exact, coeffs)


def scaled_coefficients(controller, family, terms, norm_gains, norm_coeffs, gains, delta):
    """A certificate found for normalised gains at Delta = 1, mapped by the scaling law to ``gains``
    at ``delta`` (``gains`` = the normalised ones scaled by ``delta``) as exact rationals.

    Returns (coefficients, singular constraints exact); the result still needs its own proof.
    """
    fam_n = prepare_family(controller, family, norm_gains, terms)
    coeffs, _, exact = exact_coefficients(controller, family, terms, gains, delta, fam_n,
                                          np.asarray(norm_coeffs, float))
    return coeffs, exact


@dataclass
class CertificateSearch:
    """Outcome of :func:`search_certificate` for one family.

    ``found``: coefficients passed the dense re-check ("numerically verified"); ``search`` and
    ``dense`` are the records of the last attempt (``dense`` None when no search was feasible).
    """

    found: bool
    family: str
    terms: list = field(default_factory=list)
    coefficients: list = field(default_factory=list)
    search: Optional[dict] = None
    dense: Optional[dict] = None
    rests_on: str = ""
    working: Optional[np.ndarray] = None    # the working set of the search that found the coefficients


def _search_record(res, family, attempt) -> dict:
    return {"family": family, "feasible": res.feasible, "lp_margin": _finite(res.t), "rounds": res.rounds,
            "working_points": res.n_working, "reason": res.reason, "attempt": attempt}


def search_certificate(controller: str, family: str, gains: dict, delta: float, joint: int = 1,
                       say: Optional[Callable[[str], None]] = None, attempts: int = 3,
                       search_delta: Optional[float] = None, working=None,
                       search_options: Optional[dict] = None) -> CertificateSearch:
    """Search, fix exactly, re-check; dense-check violators go back into the working set and the
    final re-check always uses a grid and random points (new seed) the search never saw.

    ``search_delta`` (>= delta) runs the search at a larger bound: worst-case V-dot grows with
    Delta, so coefficients that work at search_delta work at delta; the re-check (and the proof
    that follows) use the real delta.  ``working``: the first search's initial working set (normalised
    coordinates, e.g. that of an earlier search of the same joint); ``search_options`` go to every
    search (:func:`search_coefficients`).  Neither changes what a found certificate rests on: the
    re-check's points are new, and a proof follows.
    """
    say = say or (lambda msg: None)
    out = CertificateSearch(False, family)
    opts = dict(search_options or {})
    k = [gains["k1"], gains["k2"], gains["k3"]]
    sd = delta if search_delta is None else search_delta
    for attempt in range(attempts):
        fam_n, res = search_coefficients(controller, family, gains, sd, working, **opts)
        out.search = _search_record(res, family, attempt + 1)
        if not res.feasible:
            return out
        coeffs, fam_o, sign_ok = exact_coefficients(controller, family, fam_n.terms, gains, sd, fam_n, res.w)
        wf = np.array([float(c) for c in coeffs])
        say(f"joint {joint}: independent dense re-check ({family}, attempt {attempt + 1})")
        dc = dense_check(fam_o, k, delta, wf, n=57 + 4 * attempt, seed=1000 + attempt)
        out.dense = {"passed": dc.passed and sign_ok, "points": dc.n_points, "min_V": dc.min_v,
                     "max_worst_Vdot": dc.max_vdot, "worst_point_x": dc.worst_point,
                     "singular_constraints_exact": sign_ok}
        if dc.passed and sign_ok:
            out.found, out.terms, out.coefficients, out.working = True, list(fam_n.terms), coeffs, res.working
            out.rests_on = (f"LP+exchange ({res.rounds} rounds, {res.n_working} points) and a dense re-check on "
                            f"{dc.n_points} unseen points (max worst-case V-dot {dc.max_vdot:.3g}, min V "
                            f"{dc.min_v:.3g} on the unit cube); sampled evidence, NOT a proof")
            return out
        out.search["reason"] += f"; dense re-check found a violation (max worst-case V-dot {dc.max_vdot:.3g})"
        working = np.vstack([res.working, dc.violators])
    return out


def prove_certificate(controller, gains, delta, terms, coeffs, budget: ProofBudget = ProofBudget(),
                      split: str = PROOF_SPLIT, record: bool = True):
    """(ProofResult or None, note): the interval proof of the exact coefficients (``split``, ``record``:
    as :func:`exo_verify.lyapunov.proof.prove`)."""
    check_split(split)
    try:
        res: ProofResult = prove(controller, dict(gains), float(delta), list(terms), list(coeffs), budget, split,
                                 record)
    except Exception as exc:  # noqa: BLE001 - a failure to run is "not proven", stated, never "proven"
        return None, f"interval proof failed to run ({type(exc).__name__}: {exc})"
    return res, str(res.reason)

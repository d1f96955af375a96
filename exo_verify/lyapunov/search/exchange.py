"""The exchange (cutting-plane) loop of the direct search, and its local maximisation.

Each round solves the LP (:mod:`.lp`) on a working set of sample points, evaluates a fine grid
and fresh random points, refines the worst by local optimisation (CasADi nlpsol / IPOPT, or the
batched stencil of :mod:`.stencil`) and adds
every violating point, until none violates (the loop converged) or the LP optimum t <= 0 shows
that no coefficients of the family satisfy the conditions even on the finite working set.
A successful search is a *search* result: it is evidence, not a proof.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import casadi as ca
import numpy as np

from .family import Family, evaluate_rates, margins
from .lp import solve_lp
from .sampling import SWITCHING_COORD, cube_grid, face_states, random_face_points, regularise
from .stencil import stencil_worst
from .warm_lp import WarmLP

T_INFEASIBLE = 1e-10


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
    solver = ca.nlpsol(f"local_{j}_{'p' if v > 0 else 'm'}_{'V' if kind == 'V' else ('Wp' if kind == 'W+' else 'Wm')}",
                       "ipopt", {"x": y, "p": p, "f": obj}, opts)
    _NLP[key] = (solver, others)
    return _NLP[key]


def local_worst(fam: Family, k, delta: float, w: np.ndarray, starts: np.ndarray, kind: str):
    """Refine start points (P, 3) by local optimisation; returns the refined points (P, 3)."""
    sc = SWITCHING_COORD[fam.controller]
    out = []
    p = np.concatenate([w, np.asarray(k, float), [delta], fam.scale])
    X, face = face_states(fam.controller, starts)
    for x, j in zip(X, face):
        solver, others = _face_nlp(fam, int(j), float(x[j]), kind)
        lb = [0.0 if i == sc else -1.0 for i in others]
        start = np.clip(x[others] + 1e-6 * (np.abs(x[others]) < 1e-6), lb, 1.0)
        try:
            res = solver(x0=start, p=p, lbx=lb, ubx=[1.0, 1.0])
            yopt = np.array(res["x"]).ravel()
        except RuntimeError:
            continue
        if not np.all(np.isfinite(yopt)):
            continue
        x[others] = np.clip(yopt, lb, 1.0)
        out.append(x)
    return regularise(fam.controller, np.array(out).reshape(-1, 3))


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
    lp_infeasible: bool = False  # ended because the LP had no positive margin on ``working``
    support: Optional[np.ndarray] = None   # then, with lp="highs": mask of ``working``, the points
    # whose rows carry the final basic optimum's non-zero multipliers


def worst_violators(P: np.ndarray, V: np.ndarray, W: np.ndarray, t: float, most: int) -> np.ndarray:
    """At most ``most`` rows of P, worst first, where V < t/2 or the worst-case V-dot W > -t/2."""
    score = np.maximum(t / 2 - V, W + t / 2)            # > 0: violated
    bad = np.argsort(-score)[:most]
    return P[bad[score[bad] > 0]]


def initial_working_set(controller: str, n: int = 6) -> np.ndarray:
    return cube_grid(controller, n)


def extend_rates(fam: Family, k, rows, X: np.ndarray):
    """The term rates of X (P, 3), given ``rows``: those of its first rows (None: none).

    Only the new points are evaluated; the result has :func:`.family.evaluate_rates`' values and
    memory layout ((P, n) views of C-ordered (n, P) arrays), so products with it are bit for bit
    those with ``evaluate_rates(fam, X, k)``."""
    n = 0 if rows is None else rows[0].shape[0]
    if rows is not None and n == X.shape[0]:
        return rows
    new = evaluate_rates(fam, X[n:], k)
    if rows is None:
        return new
    return tuple(np.ascontiguousarray(np.hstack([a.T, b.T])).T for a, b in zip(rows, new))


class StackedRates:
    """The rates of the fine grid followed by a round's random points, in one C-ordered buffer per
    output (the array ``np.vstack`` would build), the fine grid's part written once."""

    def __init__(self):
        self.bufs, self.n_fine = None, -1

    def stack(self, fine_rows, rand_rows):
        nf, nr = fine_rows[0].shape[0], rand_rows[0].shape[0]
        if self.bufs is None or self.n_fine != nf or self.bufs[0].shape[0] != nf + nr:
            self.bufs = tuple(np.empty((nf + nr, a.shape[1])) for a in fine_rows)
            self.n_fine = nf
            for b, a in zip(self.bufs, fine_rows):
                b[:nf] = a
        for b, a in zip(self.bufs, rand_rows):
            b[nf:] = a
        return self.bufs

    def reset(self):
        self.bufs = None


def _violators(fam, k, delta, P, rows, t, w, add_per_round, local_starts, refiner=None):
    """The points of the round that go into the working set, and (min V, max worst-case V-dot) seen;
    ``refiner`` refines the worst states (default :func:`local_worst`)."""
    refiner = local_worst if refiner is None else refiner
    Tf, Tdf, Gf = rows
    V, Gw = Tf @ w, Gf @ w
    W = Tdf @ w + delta * np.abs(Gw)
    new = [worst_violators(P, V, W, t, add_per_round)]
    lv = lw = np.zeros(0)
    if local_starts > 0:
        starts_v = P[np.argsort(V)[:local_starts]]
        orderW = np.argsort(-W)[:2 * local_starts]
        loc = [refiner(fam, k, delta, w, starts_v, "V")]
        for sig, kind in ((1, "W+"), (-1, "W-")):
            st = P[orderW[np.sign(Gw[orderW]) == sig]]
            if len(st):
                loc.append(refiner(fam, k, delta, w, st, kind))
        loc = np.vstack(loc)
        if len(loc):
            lv, lw = margins(fam, loc, k, delta, w)
            new.append(loc[np.maximum(t / 4 - lv, lw + t / 4) > 0])
    return np.vstack(new), min(V.min(), lv.min(initial=np.inf)), max(W.max(), lw.max(initial=-np.inf))


def search(fam: Family, k, delta: float = 1.0, working: Optional[np.ndarray] = None,
           fine_n: int = 36, max_rounds: int = 15, add_per_round: int = 60,
           local_starts: int = 8, n_random: int = 3000, seed: int = 1, adapt: int = 2,
           staged: bool = False, lp: str = "clarabel", refine: str = "ipopt",
           stage_grid_n: Optional[int] = None) -> SearchResult:
    """LP + exchange loop for one gain set; see the module docstring.

    Each round: solve the LP on the working set; evaluate the fine grid and fresh random
    points; refine the worst ones by IPOPT; add every point where V < t/2 or the worst-case
    V-dot > -t/2 (t/4 for the refined ones).  Converged when no point is added.  The first
    ``adapt`` feasible rounds also rebalance ``fam.scale`` (equal V on the three axes).
    ``staged``: the rounds run without the IPOPT refinement until no grid or random point is
    added, and with it from then on (the refinement costs about half of a round and rarely
    changes a "family infeasible" ending; a search that converges has passed the same final
    test as without ``staged``).  ``max_rounds`` counts the rounds of both stages.
    ``lp``: "clarabel" (:func:`.lp.solve_lp`, every round from scratch) or "highs" (the same LP
    re-solved from the last round's basis, :class:`.warm_lp.WarmLP`: same optimal value, possibly
    another optimal vertex).  ``refine``: "ipopt" (:func:`local_worst`) or "stencil" (all worst
    states at once by a shrinking stencil, :func:`.stencil.stencil_worst`).  ``stage_grid_n`` (with
    ``staged``): the rounds without refinement evaluate a grid of this many steps instead of the fine
    one (its rates cost a fraction; a search ending "family infeasible" rests on its LP alone); the
    round that switches to the refinement and every round after it use the fine grid, so a search
    that converges has passed the same final test.
    """
    if lp not in ("clarabel", "highs"):
        raise ValueError(f"lp must be 'clarabel' or 'highs', not {lp!r}")
    if refine not in ("ipopt", "stencil"):
        raise ValueError(f"refine must be 'ipopt' or 'stencil', not {refine!r}")
    refiner = local_worst if refine == "ipopt" else stencil_worst
    rng = np.random.default_rng(seed)
    X = initial_working_set(fam.controller) if working is None else working
    fine = cube_grid(fam.controller, fine_n, shift=0.0)
    coarse = cube_grid(fam.controller, stage_grid_n, shift=0.0) if staged and stage_grid_n else fine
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
    starts = 0 if staged else local_starts
    warm = WarmLP(fam, delta) if lp == "highs" else None
    xrows, stacked = None, StackedRates()
    for rnd in range(1, max_rounds + 1):
        rows = xrows = extend_rates(fam, k, xrows, X)
        t, w, _ = warm.solve(rows) if warm is not None else solve_lp(fam, rows, delta)
        if not t > T_INFEASIBLE:
            return SearchResult(False, t, w, rnd, X.shape[0],
                                f"family infeasible: the LP has no positive margin on {X.shape[0]} points",
                                working=X, lp_infeasible=True,
                                support=None if warm is None else warm.support())
        if adapt > 0:
            axis = evaluate_rates(fam, np.eye(3), k)[0] @ w
            if np.all(axis > 0):
                factor = np.clip((axis[0] / axis) ** (1.0 / m), 0.2, 5.0)
                if np.max(np.abs(np.log(factor))) > np.log(1.5):
                    fam.scale = fam.scale * factor
                    cache.clear()
                    xrows = None
                    stacked.reset()
                    if warm is not None:
                        warm.reset()
                    adapt -= 1
                    continue
        rand = random_face_points(fam.controller, n_random, rng)
        rand_rows = rates(rand)
        grid = coarse if starts < local_starts else fine
        P, rows = np.vstack([grid, rand]), stacked.stack(rates(grid, "fine" if grid is fine else "coarse"), rand_rows)
        new, worst_v, worst_vdot = _violators(fam, k, delta, P, rows, t, w, add_per_round, starts, refiner)
        if new.shape[0] == 0 and starts < local_starts:
            starts = local_starts
            if grid is not fine:
                P, rows = np.vstack([fine, rand]), stacked.stack(rates(fine, "fine"), rand_rows)
            new, worst_v, worst_vdot = _violators(fam, k, delta, P, rows, t, w, add_per_round, starts, refiner)
        if new.shape[0] == 0:
            return SearchResult(True, t, w, rnd, X.shape[0], "exchange loop converged", worst_v, worst_vdot,
                                working=X)
        X = np.vstack([X, new])
    return SearchResult(False, t, w, max_rounds, X.shape[0],
                        f"exchange loop did not converge in {max_rounds} rounds", working=X)

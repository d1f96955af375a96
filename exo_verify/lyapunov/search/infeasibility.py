"""Small point sets on which a candidate family has no certificate, and the test that reuses them.

When the LP of :mod:`.lp` has no positive margin on a working set (the search's "family
infeasible" outcome), no coefficients of the family make V > 0 and the worst-case V-dot < 0 at
all of those points.  A basic optimal solution of the same LP (HiGHS' dual simplex) has at
most n_free + 1 active rows with non-zero multipliers; by LP duality the LP restricted to
those rows' points has the same optimum, so a handful of points carry the whole verdict.

Such points are useful at *other* gains: the conditions at a point are necessary for any
certificate, so if the LP has no positive margin on a neighbour's points at these gains, the
family cannot certify these gains either -- the same conclusion, and the same test (the LP's
margin t <= :data:`.exchange.T_INFEASIBLE`), as the search's own first round.  The points are
stored in the normalised problem's coordinates x (not the unit cube of one gain set), so they
mean the same state at every gain set of one Delta.

* :func:`infeasible_points`: the points of a basic solution, checked to be infeasible on their own;
* :func:`no_margin`: the LP on given rows (T, Tdot, G at some states), True when it has no positive margin.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .exchange import T_INFEASIBLE
from .family import Family, evaluate_rates
from .lp import NORMALISED_FAMILIES, _scaled_rows, conic_data, solve_lp
from .warm_lp import WarmLP


def basic_support(fam: Family, X: np.ndarray, rows, delta: float) -> Optional[np.ndarray]:
    """Mask of the points of X whose LP rows (``rows`` = (T, Tdot, G) at X) carry a non-zero
    multiplier in HiGHS' basic optimum, or None when HiGHS finds a positive margin or fails.

    The dual simplex of highspy (:class:`.warm_lp.WarmLP`, one cold solve) where it takes the family,
    else (columns normalised, or a HiGHS failure) scipy's HiGHS dual simplex on the same LP."""
    from scipy.optimize import linprog

    if fam.name not in NORMALISED_FAMILIES and fam.basis.shape[1] > 0:
        lp = WarmLP(fam, delta)
        t, _, _ = lp.solve(rows)
        if not t <= T_INFEASIBLE:
            return None
        mask = lp.support()
        if mask is not None:
            return mask

    scaled = _scaled_rows(fam, rows, None)
    nf = fam.basis.shape[1]
    c, A, b, _ = conic_data(*scaled[2:], np.eye(nf) if scaled[0] else fam.basis, delta)
    res = linprog(c, A_ub=A, b_ub=b, bounds=(None, None), method="highs-ds")
    if res.status != 0 or not -res.fun <= T_INFEASIBLE:
        return None
    P = X.shape[0]
    return np.abs(np.asarray(res.ineqlin.marginals)[:3 * P]).reshape(3, P).max(axis=0) > 0


def infeasible_points(fam: Family, k, delta: float, X: np.ndarray, checked: bool = False,
                      rows=None, support: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
    """(Q, 3) states x = scale * X on which the family's LP has no positive margin, Q small.

    ``X`` (P, 3): unit-cube points of ``fam`` (its current scale) where the LP at gains ``k`` was
    found without positive margin; ``rows``: (T, Tdot, G) at X when the caller has them.  Returns
    the support of a basic optimal solution when the LP on it alone has no positive margin either
    (checked with the search's own LP); None when it has, or when the LP on X has a positive margin
    (not tested again when ``checked``: the caller's LP on X just found none).  Where the support
    does not carry the verdict the LP is barely without margin (t of order 1e-14) and such states
    seldom carry it at other gains either, so none are kept.  ``support``: a mask of X from a basic
    optimum the caller already has (the search's warm-started LP, :meth:`.warm_lp.WarmLP.support`),
    used instead of solving the LP on X again; it is checked in the same way.
    """
    rows = evaluate_rates(fam, X, k) if rows is None else rows
    if not checked and not no_margin(fam, rows, delta):
        return None
    mask = basic_support(fam, X, rows, delta) if support is None else support
    if mask is not None and mask.any() and no_margin(fam, tuple(r[mask] for r in rows), delta):
        return X[mask] * fam.scale
    return None


def no_margin(fam: Family, rows, delta: float) -> bool:
    """True when the LP on ``rows`` ((T, Tdot, G) at some states) has no positive margin."""
    if rows[0].shape[0] == 0:
        return False
    t, _, _ = solve_lp(fam, rows, delta)
    return not t > T_INFEASIBLE


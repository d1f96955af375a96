"""The linear program of the direct search (cvxpy + Clarabel).

Variables: the free coefficients y (w = basis @ y, the basis of :mod:`.family`, so every
singular monomial vanishes exactly) and a margin t:

    max t  s.t.  V(x_i) >= t,  Vdot_nom(x_i) +/- Delta * dV/de3(x_i) <= -t,  -1 <= w <= 1,  t <= 1.

The worst case over |df/dt| <= Delta is nominal V-dot + Delta*|dV/de3| (exact, affine).
"""

from __future__ import annotations

import warnings

import numpy as np

from .family import Family


def solve_lp(fam: Family, rows, delta: float):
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

"""The linear program of the direct search (cvxpy + Clarabel).

Variables: the free coefficients y (w = basis @ y, the basis of :mod:`.family`, so every
singular monomial vanishes exactly) and a margin t:

    max t  s.t.  V(x_i) >= t,  Vdot_nom(x_i) +/- Delta * dV/de3(x_i) <= -t,  -1 <= c_j y_j <= 1,  t <= 1,

with c the column scales of :func:`column_scales` (each free coefficient's column has max |V| = 1)
for the families of :data:`NORMALISED_FAMILIES`, c = 1 and the box on w = basis @ y otherwise.

The worst case over |df/dt| <= Delta is nominal V-dot + Delta*|dV/de3| (exact, affine).
"""

from __future__ import annotations

import warnings

import numpy as np

from ...defaults import choose
from .family import Family

#: families whose LP scales every free coefficient so that its term column has max |V| = 1 on the
#: working set.  Only the high degrees need it (gf8's raw columns span ~1e12 and Clarabel then fails or
#: returns poor optima); the families up to gf6 keep their original LP, so their coefficients, proofs
#: and regression fixtures are unchanged bit for bit (normalising them too changes no verdict).
NORMALISED_FAMILIES = ("gf7", "gf8")


def column_scales(TB: np.ndarray, DB: np.ndarray) -> np.ndarray:
    """Per free coefficient: the largest |V| (else |V-dot|) of its column on the working set.

    Term values at the (gain-balanced) section span many orders of magnitude for high degrees
    (about 1e12 for gf8); dividing each column by its size keeps the LP well conditioned.  The
    constraints are homogeneous in (y, t), so the scaling changes which optimum is found (the box
    now bounds each term's contribution) but never whether t > 0 is feasible.
    """
    c = np.max(np.abs(TB), axis=0) if TB.size else np.zeros(TB.shape[1])
    d = np.max(np.abs(DB), axis=0) if DB.size else np.zeros(DB.shape[1])
    c = np.where(c > 0, c, d)
    return np.where(np.isfinite(c) & (c > 0), c, 1.0)


def achieved_margin(TB, DB, GB, delta: float, y: np.ndarray) -> float:
    """The margin the coefficients y really reach on the rows (not the solver's claim)."""
    v = TB @ y
    dv, gv = DB @ y, delta * np.abs(GB @ y)
    return float(min(np.min(v), np.min(-(dv + gv)))) if v.size else -np.inf


def conic_data(TBn, DBn, GBn, box, delta: float):
    """The LP ``max t`` in Clarabel's standard form ``min c.x  s.t.  A x + s = b, s >= 0``, x = (t, v).

    Rows, in order: t - TBn v <= 0; t + (DBn + delta GBn) v <= 0; t + (DBn - delta GBn) v <= 0;
    box v <= 1 and -box v <= 1 (``box`` the matrix the bound applies to: identity or the basis);
    t <= 1.  This is, entry for entry and in the same order (tested against cvxpy's
    ``get_problem_data``), the problem cvxpy hands Clarabel for the LP of :func:`solve_lp_cvxpy`, so
    Clarabel returns the same iterates without cvxpy's canonicalisation (about 60 ms a solve) or
    import (0.75 s a process).  Returns (c, A (scipy CSC), b, number of rows).
    """
    P, nf = TBn.shape
    one = np.ones((P, 1))
    nb = box.shape[0]
    top = np.vstack([np.hstack([one, -TBn]), np.hstack([one, DBn + delta * GBn]),
                     np.hstack([one, DBn - delta * GBn])])
    rows = np.vstack([top, np.hstack([np.zeros((nb, 1)), box]), np.hstack([np.zeros((nb, 1)), -box]),
                      np.hstack([[[1.0]], np.zeros((1, nf))])])
    b = np.concatenate([np.zeros(3 * P), np.ones(2 * nb + 1)])
    c = np.zeros(nf + 1)
    c[0] = -1.0
    return c, dense_to_csc(rows), b, rows.shape[0]


def dense_to_csc(M: np.ndarray):
    """``scipy.sparse.csc_array(M)`` (zeros dropped, row indices ascending in every column), built
    from ``np.nonzero`` without scipy's general conversion."""
    import scipy.sparse as sp

    cols, rws = np.nonzero(M.T)
    indptr = np.zeros(M.shape[1] + 1, dtype=np.int64)
    np.cumsum(np.bincount(cols, minlength=M.shape[1]), out=indptr[1:])
    return sp.csc_array((M.T[cols, rws], rws.astype(np.int64), indptr), shape=M.shape)


def _clarabel(c, A, b, m):
    """Clarabel on the standard form of :func:`conic_data` with the search's tolerances: (status, x)."""
    import clarabel
    import scipy.sparse as sp

    n = c.size
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs, st.tol_gap_rel, st.tol_feas, st.max_iter = 1e-12, 1e-12, 1e-12, 200
    P = sp.csc_array((np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(n + 1, dtype=np.int64)), shape=(n, n))
    solver = clarabel.DefaultSolver(P, c, A, b, [clarabel.NonnegativeConeT(m)], st)
    sol = solver.solve()
    return str(sol.status), np.asarray(sol.x, float)


def _scaled_rows(fam: Family, rows, normalise):
    """(normalise, column scales c, TB/c, DB/c, GB/c) of the LP on ``rows`` (see :func:`solve_lp`)."""
    T, Td, G = rows
    B = fam.basis
    TB, DB, GB = T @ B, Td @ B, G @ B
    normalise = fam.name in NORMALISED_FAMILIES if normalise is None else normalise
    c = column_scales(TB, DB) if normalise else np.ones(B.shape[1])
    return normalise, c, TB / c, DB / c, GB / c


def _result(fam, scaled, delta, vv, tv):
    """(t, w, y) from the solver's scaled coefficients vv and margin tv."""
    normalise, c, TBn, DBn, GBn = scaled
    if normalise:
        tv = min(tv, achieved_margin(TBn, DBn, GBn, delta, vv))
    yv = vv / c
    return tv, fam.basis @ yv, yv


def _no_solution(fam):
    return -np.inf, np.zeros(len(fam.terms)), np.zeros(fam.basis.shape[1])


def solve_lp(fam: Family, rows, delta: float, normalise: bool | None = None, backend: str | None = None):
    """Solve the LP on precomputed rows (T, Tdot, G at the working set).

    Returns (t, w, y): the margin and coefficients (w = basis @ y).  Only Clarabel's "Solved" /
    "AlmostSolved" (cvxpy's "optimal" / "optimal_inaccurate") count.  With ``normalise``
    (default: the family is in :data:`NORMALISED_FAMILIES`) the free coefficients are scaled by
    :func:`column_scales`, the box |.| <= 1 bounds the scaled ones, and the returned t is the
    margin the returned coefficients really reach on the rows (V >= t, worst-case V-dot <= -t
    there), never more than the solver's value.  Without it the LP and its result are exactly
    those of the families up to gf6 before.  ``backend``: a name of :data:`LP_BACKENDS`, default
    ``defaults.LP_BACKEND`` ("direct": the LP goes to Clarabel in the form cvxpy would build,
    :func:`conic_data`; "cvxpy": :func:`solve_lp_cvxpy`, the same LP written in cvxpy, the
    benchmarks' reference; ``EXO_VERIFY_CVXPY_LP=1`` makes it the default).
    """
    return lp_backend(backend)(fam, rows, delta, normalise)


def lp_backend(name: str | None = None):
    """The solver function of the LP backend ``name`` (None: the default, ``defaults.strategy_default``);
    an unknown name raises InputError naming the choices."""
    return choose("lp_backend", LP_BACKENDS, name, "LP backend")


def solve_lp_direct(fam: Family, rows, delta: float, normalise: bool | None = None):
    """The LP of :func:`solve_lp` handed to Clarabel directly (:func:`conic_data`)."""
    nf = fam.basis.shape[1]
    if nf == 0:
        return _no_solution(fam)
    scaled = _scaled_rows(fam, rows, normalise)
    data = conic_data(*scaled[2:], np.eye(nf) if scaled[0] else fam.basis, delta)
    if not (np.all(np.isfinite(data[1].data)) and np.all(np.isfinite(data[2]))):
        return _no_solution(fam)        # cvxpy refuses such data too
    try:
        status, x = _clarabel(*data)
    except BaseException as exc:          # Clarabel raises PanicException (a BaseException) on bad data
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        return _no_solution(fam)
    if status not in ("Solved", "AlmostSolved") or x.size != nf + 1 or not np.all(np.isfinite(x)):
        return _no_solution(fam)
    return _result(fam, scaled, delta, x[1:], float(x[0]))


def solve_lp_cvxpy(fam: Family, rows, delta: float, normalise: bool | None = None):
    """The LP of :func:`solve_lp` written in cvxpy (the reference the direct form is tested against)."""
    import cvxpy as cp

    B = fam.basis
    nf = B.shape[1]
    if nf == 0:
        return _no_solution(fam)
    scaled = _scaled_rows(fam, rows, normalise)
    _, _, TBn, DBn, GBn = scaled
    v, t = cp.Variable(nf), cp.Variable()
    box = [v <= 1, v >= -1] if scaled[0] else [B @ v <= 1, B @ v >= -1]
    cons = [TBn @ v >= t, DBn @ v + delta * (GBn @ v) <= -t, DBn @ v - delta * (GBn @ v) <= -t,
            *box, t <= 1]
    prob = cp.Problem(cp.Maximize(t), cons)
    try:
        with warnings.catch_warnings():      # "inaccurate" optima are re-checked downstream
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12,
                       max_iter=200)
    except (cp.error.SolverError, ValueError):
        return _no_solution(fam)
    if t.value is None or v.value is None or prob.status not in ("optimal", "optimal_inaccurate"):
        return _no_solution(fam)
    return _result(fam, scaled, delta, np.asarray(v.value, float), float(t.value))


#: The LP backends of :func:`solve_lp` by name (the default: ``defaults.LP_BACKEND``).
LP_BACKENDS = {"direct": solve_lp_direct, "cvxpy": solve_lp_cvxpy}

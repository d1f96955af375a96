"""The LP of :mod:`.lp` on a growing working set, re-solved by HiGHS' dual simplex from its last basis.

Within one search the working set only grows: each round appends the violating points and keeps
the rows of the earlier ones unchanged (until the family's scale is rebalanced, which changes every
row).  The LP of :func:`.lp.solve_lp` is ``max t`` over (t, v) with three rows per point and the
fixed box and ``t <= 1`` rows, so a round adds rows and nothing else.  After rows are added the
previous optimal basis stays dual feasible, and HiGHS' dual simplex (highspy, the HiGHS project's
own Python interface) starts from it; a re-solve takes a few iterations (2-8 ms at 1,500-2,000
rows, against 35-100 ms for Clarabel's interior-point method from scratch).

The LP is the same one, entry for entry (:func:`.lp.conic_data`), so its optimal value is the
same; where the optimum is not unique, the simplex returns a vertex of the optimal face and
Clarabel a point inside it, so the coefficients, and the rounds after them, may differ.  Used only
where that is harmless (the fast search of a map point or a synthesis candidate, whose converged
certificates count only when their interval proof succeeds; see ``docs/map.md``, ``docs/synthesis.md``).

Families of :data:`.lp.NORMALISED_FAMILIES` scale each free coefficient by its column's size on
the working set, which changes every row when the working set grows.  Their model keeps the scales
c0 of the round it was built in: its variables are v = c0 * y, so the rows already in it stay
valid, and the round's own bound |c_j y_j| <= 1 becomes the column bound |v_j| <= c0_j / c_j.  That
is the LP of :func:`.lp.solve_lp` after a change of variables (the same feasible y, the same
objective), so the same optimal value; the margin returned is, as there, the one the coefficients
reach on the rows.  Any HiGHS status other than optimal goes to :func:`.lp.solve_lp` instead, and
the next round starts a new model.
"""

from __future__ import annotations

import numpy as np

from .family import Family
from .lp import NORMALISED_FAMILIES, _result, _scaled_rows, conic_data, solve_lp

#: HiGHS options of the re-solves: the dual simplex, no presolve (the LP is small and dense, and a
#: presolved model cannot keep its basis when rows are added), no output, and at most 5,000 simplex
#: iterations a solve (a budget in work: a re-solve takes tens to a few hundred, a cold solve a few
#: hundred; on a degenerate gf8 LP the dual simplex was seen to cycle without end), after which the
#: round goes to Clarabel's LP
HIGHS_OPTIONS = {"output_flag": False, "presolve": "off", "solver": "simplex", "simplex_strategy": 1,
                 "simplex_iteration_limit": 5000}


class WarmLP:
    """The LP of one search, kept between rounds (one object per search and family scale).

    :meth:`solve` takes the rows (T, Tdot, G) of the whole working set; the points already in the
    model must be its first rows, unchanged (checked: otherwise the model is built anew).
    """

    def __init__(self, fam: Family, delta: float):
        self.fam, self.delta = fam, float(delta)
        self.highs = None
        self.known = None          # (T, Tdot, G) rows of the points in the model
        self.row_point = np.zeros(0, dtype=np.int64)   # per model row: its point (-1: box, t <= 1)
        self.rebuilds = 0          # models built from scratch (for tests and benchmarks)
        self.normalised = fam.name in NORMALISED_FAMILIES
        self.c0 = None             # normalised families: the column scales of the model's variables

    def reset(self) -> None:
        """Forget the model (the family's scale changed, so every row did)."""
        self.highs, self.known, self.c0 = None, None, None

    def support(self) -> np.ndarray | None:
        """Mask of the points whose rows carry a non-zero multiplier in the last optimum (a basic
        solution of the dual simplex: at most n_free + 1 of them), or None without a model."""
        if self.highs is None or self.known is None:
            return None
        dual = np.asarray(self.highs.getSolution().row_dual, float)
        if dual.size != self.row_point.size:
            return None
        mask = np.zeros(self.known[0].shape[0], dtype=bool)
        mask[self.row_point[(np.abs(dual) > 0) & (self.row_point >= 0)]] = True
        return mask

    def solve(self, rows):
        """(t, w, y) as :func:`.lp.solve_lp` on ``rows``."""
        fam = self.fam
        if fam.basis.shape[1] == 0:
            return solve_lp(fam, rows, self.delta)
        P = rows[0].shape[0]
        n_old = 0 if self.known is None else self.known[0].shape[0]
        if self.highs is None or P < n_old or not all(np.array_equal(r[:n_old], k) for r, k in zip(rows, self.known)):
            self._build()
            n_old = 0
        scaled = self._scaled(rows)
        try:
            x = self._add_and_run(scaled, n_old, P)
        except BaseException as exc:     # pragma: no cover - a HiGHS failure falls back to Clarabel
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            x = None
        if x is None:
            self.reset()
            return solve_lp(fam, rows, self.delta)
        self.known = tuple(r.copy() for r in rows)
        return _result(fam, scaled, self.delta, x[1:], float(x[0]))

    def _scaled(self, rows):
        """The rows as :func:`.lp._scaled_rows` gives them, in the model's variables: for a
        normalised family divided by c0, with the column bounds |v_j| <= c0_j / c_j of this round."""
        if not self.normalised:
            return _scaled_rows(self.fam, rows, False)
        _, c, TBn, DBn, GBn = _scaled_rows(self.fam, rows, True)
        if self.c0 is None:            # the round the model was built in
            self.c0 = c
        r = c / self.c0
        ub = 1.0 / r
        n = ub.size
        self.highs.changeColsBounds(n, np.arange(1, n + 1, dtype=np.int32), -ub, ub)
        return True, self.c0, TBn * r, DBn * r, GBn * r

    def _build(self) -> None:
        """A new model with the columns (t, v), the objective max t, and the box and t <= 1 rows
        (normalised families: column bounds instead of box rows, set each round by :meth:`_scaled`)."""
        import highspy

        fam = self.fam
        nf = fam.basis.shape[1]
        h = highspy.Highs()
        for key, val in HIGHS_OPTIONS.items():
            h.setOptionValue(key, val)
        inf = highspy.kHighsInf
        h.addVars(nf + 1, np.full(nf + 1, -inf), np.full(nf + 1, inf))
        h.changeColsCost(1, np.array([0], dtype=np.int32), np.array([-1.0]))
        self.c0 = None                 # set from this round's rows by :meth:`_scaled`
        box = np.zeros((0, nf)) if self.normalised else fam.basis
        _, A, b, m = conic_data(np.zeros((0, nf)), np.zeros((0, nf)), np.zeros((0, nf)), box, self.delta)
        _add_rows(h, A, b)
        self.highs, self.known = h, tuple(np.zeros((0, len(fam.terms))) for _ in range(3))
        self.row_point = np.full(m, -1, dtype=np.int64)
        self.rebuilds += 1

    def _add_and_run(self, scaled, n_old: int, P: int):
        """Add the rows of points n_old..P-1, run, and return x = (t, v), or None unless optimal."""
        import highspy

        _, _, TBn, DBn, GBn = scaled
        if P > n_old:
            new = slice(n_old, P)
            _, A, b, m = conic_data(TBn[new], DBn[new], GBn[new], np.zeros((0, TBn.shape[1])), self.delta)
            keep = 3 * (P - n_old)      # the three rows per point; the trailing t <= 1 row is already in
            _add_rows(self.highs, A[:keep], b[:keep])
            self.row_point = np.concatenate([self.row_point, np.tile(np.arange(n_old, P), 3)])
        self.highs.run()
        if self.highs.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        x = np.asarray(self.highs.getSolution().col_value, float)
        return x if x.size == TBn.shape[1] + 1 and np.all(np.isfinite(x)) else None


def _add_rows(h, A, b) -> None:
    """Rows ``A x <= b`` (A scipy sparse) added to the HiGHS model ``h``."""
    import highspy

    A = A.tocsr()
    m = A.shape[0]
    if m == 0:
        return
    h.addRows(m, np.full(m, -highspy.kHighsInf), np.asarray(b, float), A.nnz, A.indptr.astype(np.int32),
              A.indices.astype(np.int32), A.data.astype(float))

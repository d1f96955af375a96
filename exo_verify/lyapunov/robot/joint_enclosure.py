"""Rigorous enclosures of the robot-level condition Phi of one joint on batches of boxes.

    Phi = max over b vertices, signs of d:  N(b) +- D |dV/de3|  +  alpha |dV/dx2|^((m-1)/(m-2))  +  eta |u0|^(m-1)

Boxes, side signs and the zero-power signs on coordinate planes are handled as in
:mod:`exo_verify.lyapunov.proof.enclosure` (both sign values wherever a box touches a plane).
The polynomial parts are enclosed by :class:`~exo_verify.lyapunov.proof.enclosure.IntervalPoly`
(natural extension intersected with the mean-value form, outward rounding).  The sum of
upper bounds of the three parts bounds the sup of their sum (each is bounded over the whole box).

Fractional power without trusting ``pow``: for A >= 0 and r = a/c (a = m-1, c = m-2), a float U
is an upper bound of A^r iff U^c >= A^a; :func:`pow_upper` takes ``A ** r``, steps it up by
ulps and accepts it only when the lower bound of U^c (outward-rounded products) is >= the upper
bound of A^a; :func:`pow_lower` is the mirror image (accept L when upper(L^c) <= lower(A^a)).
Where no candidate is accepted the bound is +inf (resp. 0): never a non-bound.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ... import intervals as iv
from ..proof.enclosure import IntervalPoly, fold, sign_combos, sign_groups
from .joint_condition import JointPolynomials

_STEPS = 4
#: entries per call settled by the exact fallback (the rest keep the trivial bound)
_FALLBACK = 10000


def _int_power_bounds(x, k: int):
    """(lower, upper) of x^k for arrays x >= 0 (degenerate intervals), outward rounded (overflow: inf)."""
    with np.errstate(over="ignore", under="ignore"):
        lo, hi = iv.powers_nonneg((x, x), k)
    return lo[k], hi[k]


def _slack(A):
    """Relative slack covering the rounding of the exponent a/c (error <= 1.2e-16, amplified by |ln A|)
    and of pow itself, so that a few ulp steps settle the check."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return 4e-16 * (3.0 + np.abs(np.nan_to_num(np.log(A), posinf=800.0, neginf=800.0)))


def _exact_fallback(A, cand, a: int, c: int, upper: bool, out, pending) -> None:
    """Entries the vectorised check could not settle (under- or overflow of the integer powers):
    step the candidate and check exactly in rational arithmetic (at most a few ulps each)."""
    for i in np.nonzero(pending)[0][:_FALLBACK]:
        x, v = Fraction(float(A.flat[i])) ** a, float(cand.flat[i])
        if not np.isfinite(v):
            continue
        for _ in range(_STEPS):
            if upper and Fraction(v) ** c >= x or (not upper and Fraction(v) ** c <= x):
                out.flat[i] = v
                break
            v = float(np.nextafter(v, np.inf if upper else 0.0))


def pow_upper(A: np.ndarray, a: int, c: int) -> np.ndarray:
    """Rigorous upper bounds of A^(a/c) for A >= 0 (arrays; +inf where none is established)."""
    A = np.asarray(A, float)
    with np.errstate(over="ignore", invalid="ignore", under="ignore", divide="ignore"):
        U = np.power(A, a / c) * (1 + _slack(A))
    target = _int_power_bounds(A, a)[1]
    out = np.full(A.shape, np.inf)
    pending = np.isfinite(U) & (A > 0)
    start = U.copy()
    for _ in range(_STEPS):
        U = iv.up(U)
        ok = pending & np.isfinite(target) & (target > 0) & (_int_power_bounds(U, c)[0] >= target)
        out[ok] = U[ok]
        pending &= ~ok
    _exact_fallback(A, start, a, c, True, out, pending)
    out[A == 0] = 0.0
    return out


def pow_lower(A: np.ndarray, a: int, c: int) -> np.ndarray:
    """Rigorous lower bounds of A^(a/c) for A >= 0 (arrays; 0 where none is established)."""
    A = np.asarray(A, float)
    with np.errstate(over="ignore", invalid="ignore", under="ignore", divide="ignore"):
        L = np.power(A, a / c) * (1 - _slack(A))
    target = _int_power_bounds(A, a)[0]
    out = np.zeros(A.shape)
    pending = np.isfinite(L) & (A > 0)
    start = L.copy()
    for _ in range(_STEPS):
        L = np.maximum(iv.down(L), 0.0)
        ok = pending & np.isfinite(target) & (_int_power_bounds(L, c)[1] <= target) & (L > 0)
        out[ok] = L[ok]
        pending &= ~ok
    _exact_fallback(A, start, a, c, False, out, pending)
    return out


def _abs_bounds(enc):
    """(lower, upper) of |P| from an enclosure (lo, hi) of P."""
    lo, hi = enc
    upper = np.maximum(np.abs(lo), np.abs(hi))
    lower = np.where((lo > 0) | (hi < 0), np.minimum(np.abs(lo), np.abs(hi)), 0.0)
    return lower, upper


class JointEvaluator:
    """Bounds of V and of Phi on batches of boxes with fixed side signs (same interface as
    :class:`exo_verify.lyapunov.proof.enclosure.Evaluator`, plus :meth:`v_upper`)."""

    def __init__(self, jp: JointPolynomials, delta, alpha, eta, rate_target=0.0):
        self.d = jp
        self.delta, self.alpha, self.eta = Fraction(delta), Fraction(alpha), Fraction(eta)
        #: kappa*: :meth:`bounds` returns upper bounds of Phi + kappa* V^((m-1)/m), so that a box
        #: proven (bound < 0) has Phi <= -kappa* V^((m-1)/m) on it (float >= 0; 0: Phi itself)
        self.rate_target = float(rate_target)
        m = int(jp.degree) if Fraction(jp.degree).denominator == 1 else None
        if m is None:
            raise ValueError("the robot-level condition needs an integer degree m")
        self.m = m
        self._alpha_iv = iv.fraction_interval(self.alpha)
        self._eta_iv = iv.fraction_interval(self.eta)
        polys = [x for nb in jp.nominal for x in nb] + jp.g + jp.D + jp.u0
        self.zero_sign = [any(par[j] and A[j] == 0 for A, par, _, _ in polys) for j in range(3)]
        self.has_sigma = any(ps for nb in jp.nominal for _, _, ps, _ in nb)
        self._cache = {}

    def poly(self, kind, s, t=None, sigma=1, vertex=0, pm=1) -> IntervalPoly:
        """V, P (vertex ``vertex`` of b, sign ``pm`` of the d term), D = dV/dx2 or U = u0, signs fixed."""
        key = (kind, s, t, sigma, vertex, pm)
        if key not in self._cache:
            if kind == "V":
                coeffs = fold(self.d.V, s, s, 1)
            elif kind == "P":
                coeffs = fold(self.d.nominal[vertex], s, t, sigma)
                fold(self.d.g, s, t, sigma, scale=pm * self.delta, into=coeffs)
            else:
                coeffs = fold(self.d.D if kind == "D" else self.d.u0, s, t, sigma)
            self._cache[key] = IntervalPoly(coeffs)
        return self._cache[key]

    def combos(self, s, touch):
        """The sign assignments of a box (:func:`..proof.enclosure.sign_combos`)."""
        return sign_combos(s, touch, self.zero_sign, self.d.sw, self.has_sigma)

    def _coupling_upper(self, s, t, sg, lo, hi, form):
        """Upper bound of alpha |D|^p + eta |u0|^(m-1) (zero when both constants are zero)."""
        total = None
        if self.alpha != 0:
            A = _abs_bounds(getattr(self.poly("D", s, t, sg), form)(lo, hi))[1]
            term = iv.scale_nonneg(self._alpha_iv, (np.zeros_like(A), pow_upper(A, self.m - 1, self.m - 2)))[1]
            total = term
        if self.eta != 0:
            Uu = _abs_bounds(getattr(self.poly("U", s, t, sg), form)(lo, hi))[1]
            term = iv.scale_nonneg(self._eta_iv, (np.zeros_like(Uu), _int_power_bounds(Uu, self.m - 1)[1]))[1]
            total = term if total is None else iv.up(total + term)
        return total

    def _coupling_lower(self, s, lo, hi):
        total = None
        sg = s[self.d.sw]
        if self.alpha != 0:
            A = _abs_bounds(self.poly("D", s, s, sg).natural(lo, hi))[0]
            total = iv.scale_nonneg(self._alpha_iv, (pow_lower(A, self.m - 1, self.m - 2), np.zeros_like(A)))[0]
        if self.eta != 0:
            Uu = _abs_bounds(self.poly("U", s, s, sg).natural(lo, hi))[0]
            term = iv.scale_nonneg(self._eta_iv, (_int_power_bounds(Uu, self.m - 1)[0], np.zeros_like(Uu)))[0]
            total = term if total is None else iv.down(total + term)
        return total

    def _phi_upper(self, s, tch, lo, hi):
        best = np.full(lo.shape[0], -np.inf)
        for t, sg in self.combos(s, tch):
            extra = self._coupling_upper(s, t, sg, lo, hi, "enclose")
            for vertex in range(len(self.d.nominal)):
                for pm in (1, -1):
                    up = self.poly("P", s, t, sg, vertex, pm).enclose(lo, hi)[1]
                    best = np.maximum(best, up if extra is None else iv.up(up + extra))
        return best

    def bounds(self, lo, hi, signs):
        """(lower bound of V, upper bound of Phi) for boxes in u with side signs (N x 3)."""
        vlo, vhi = np.empty(lo.shape[0]), np.empty(lo.shape[0])
        wup = np.empty(lo.shape[0])
        for idx, s, tch in sign_groups(lo, signs):
            vlo[idx], vhi[idx] = self.poly("V", s, s, 1).enclose(lo[idx], hi[idx])
            wup[idx] = self._phi_upper(s, tch, lo[idx], hi[idx])
        if self.rate_target > 0:
            with np.errstate(over="ignore", invalid="ignore"):
                shift = iv.up(self.rate_target * pow_upper(vhi, self.m - 1, self.m))
                wup = np.where(np.isfinite(shift), iv.up(wup + shift), np.inf)
        return vlo, wup

    def point_values(self, x, signs):
        """Rigorous (upper bound of V, lower bound of Phi + kappa* V^((m-1)/m)) at points x in u (N x 3),
        off the planes (with a rate target a point where that is >= 0 refutes the target, not the V)."""
        vhi = np.empty(x.shape[0])
        wlo = np.empty(x.shape[0])
        vlo = np.empty(x.shape[0])
        code = ((signs > 0).astype(np.int64) * np.array([1, 2, 4])).sum(1)
        for c in np.unique(code):
            idx = np.nonzero(code == c)[0]
            s = tuple(int(v) for v in signs[idx[0]])
            a = x[idx]
            vlo[idx], vhi[idx] = self.poly("V", s, s, 1).natural(a, a)
            sg = s[self.d.sw]
            extra = self._coupling_lower(s, a, a)
            best = np.full(idx.size, -np.inf)
            for vertex in range(len(self.d.nominal)):
                for pm in (1, -1):
                    low = self.poly("P", s, s, sg, vertex, pm).natural(a, a)[0]
                    best = np.maximum(best, low if extra is None else iv.down(low + extra))
            wlo[idx] = best
        if self.rate_target > 0:
            with np.errstate(under="ignore"):
                wlo = iv.down(wlo + iv.down(self.rate_target * pow_lower(np.maximum(vlo, 0.0), self.m - 1, self.m)))
        return vhi, wlo

    def bounds_v(self, lo, hi, signs):
        """Lower bounds of V on boxes in u with side signs."""
        out = np.empty(lo.shape[0])
        code = ((signs > 0).astype(np.int64) * np.array([1, 2, 4])).sum(1)
        for c in np.unique(code):
            idx = np.nonzero(code == c)[0]
            s = tuple(int(v) for v in signs[idx[0]])
            out[idx] = self.poly("V", s, s, 1).enclose(lo[idx], hi[idx])[0]
        return out

    def dvdx2_upper(self, lo, hi, signs):
        """Upper bounds of |dV/dx2| on boxes in u with side signs (every sign value on the planes)."""
        out = np.zeros(lo.shape[0])
        for idx, s, tch in sign_groups(lo, signs):
            for t, sg in self.combos(s, tch):
                up = _abs_bounds(self.poly("D", s, t, sg).enclose(lo[idx], hi[idx]))[1]
                out[idx] = np.maximum(out[idx], up)
        return out

    def v_upper(self, lo, hi, signs):
        """Upper bounds of V on boxes in u with side signs."""
        out = np.empty(lo.shape[0])
        code = ((signs > 0).astype(np.int64) * np.array([1, 2, 4])).sum(1)
        for c in np.unique(code):
            idx = np.nonzero(code == c)[0]
            s = tuple(int(v) for v in signs[idx[0]])
            out[idx] = self.poly("V", s, s, 1).enclose(lo[idx], hi[idx])[1]
        return out

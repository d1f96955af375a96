"""Rigorous enclosures of V and of the worst-case V-dot on batches of boxes.

A box lies in u = |x| (x the signed roots of :mod:`.field`) on one side of every coordinate
plane, with side signs s.  On a box every sign(x_j) multiplying a positive power of |x_j| takes
the box's side value; a sign of power zero (the switching sign, and sign(x_j)|x_j|^0 from a
non-smooth V) takes its one-sided value when the box is off the plane x_j = 0 and BOTH values
+-1 when the box touches it (:meth:`Evaluator.combos`): V-dot is affine in each such sign, so this
covers the Filippov set-valued field and the Clarke gradient.

Each polynomial is enclosed by the intersection of its natural interval extension and its
mean-value form about the box centre, with outward rounding (:mod:`exo_verify.intervals`).
"""

from __future__ import annotations

import math
from fractions import Fraction
from itertools import product

import numpy as np

from ... import intervals as iv
from . import natural_c
from .field import Derived


def fold(xpoly: list, s, t, sigma, scale=Fraction(1), into=None) -> dict:
    """Fix the signs: dict A -> exact coefficient of prod u_j^A_j (u = |x|).

    Keys in the order of their first monomial in ``xpoly`` (after those already in ``into``).
    The signed coefficients of one key are summed as integer numerators over the common
    denominator of ``xpoly`` and turned into one Fraction per key (the same exact values as a
    sum of Fractions, without normalising every partial sum).
    """
    out = {} if into is None else into
    coeffs = [c if isinstance(c, Fraction) else Fraction(c) for *_, c in xpoly]
    den = math.lcm(*(c.denominator for c in coeffs)) if coeffs else 1
    acc: dict = {}
    for (A, par, ps, _), c in zip(xpoly, coeffs):
        sign = 1
        for j in range(3):
            if par[j]:
                sign *= s[j] if A[j] > 0 else t[j]
        if ps:
            sign *= sigma
        num = c.numerator * (den // c.denominator)
        acc[A] = acc.get(A, 0) + (num if sign > 0 else -num)
    scale = Fraction(scale)
    for A, num in acc.items():
        value = Fraction(num, den) * scale
        out[A] = out[A] + value if A in out else value
    return out


class IntervalPoly:
    """A real polynomial in u in [0, inf)^3 with outward-rounded interval evaluation."""

    def __init__(self, coeffs: dict):
        items = [(A, c) for A, c in coeffs.items() if c != 0]
        self.exact = dict(items)
        self.A = [A for A, _ in items]
        self.c = [iv.fraction_interval(c) for _, c in items]
        self.maxpow = [max((A[j] for A in self.A), default=0) for j in range(3)]
        self._deriv = {}
        self._packed = None
        self._enclosure = None       # PackedEnclosure of this polynomial and its derivatives
        self._has_deriv = None       # (3,) whether each derivative has terms

    def derivative(self, j: int) -> "IntervalPoly":
        if j not in self._deriv:
            d = {}
            for A, c in self.exact.items():
                if A[j] > 0:
                    B = list(A)
                    B[j] -= 1
                    d[tuple(B)] = c * A[j]      # A -> A - e_j is one to one: no two monomials meet
            self._deriv[j] = IntervalPoly(d)
        return self._deriv[j]

    def natural(self, lo, hi, interval_kernel=None):
        """Natural interval extension on boxes lo, hi (N x 3, 0 <= lo <= hi): compiled
        (:mod:`.natural_c`, bit-identical) when available, else :meth:`natural_numpy`;
        ``interval_kernel``: a name of :data:`.natural_c.INTERVAL_KERNELS` (None: the default)."""
        fn = natural_c.kernel(interval_kernel) if self.A else None
        if fn is not None and self.packed().fits:
            return natural_c.natural(fn, self._packed, lo, hi)
        return self.natural_numpy(lo, hi)

    def packed(self) -> "natural_c.PackedPoly":
        if self._packed is None:
            self._packed = natural_c.PackedPoly(self.A, self.c, self.maxpow)
        return self._packed

    def natural_numpy(self, lo, hi):
        """The natural extension by numpy, one vectorised operation per monomial and step."""
        n = lo.shape[0]
        acc = (np.zeros(n), np.zeros(n))
        if not self.A:
            return acc
        pw = [iv.powers_nonneg((lo[:, j], hi[:, j]), self.maxpow[j]) for j in range(3)]
        for A, c in zip(self.A, self.c):
            m = None
            for j in range(3):
                if A[j]:
                    f = (pw[j][0][A[j]], pw[j][1][A[j]])
                    m = f if m is None else iv.mul_nonneg(m, f)
            if m is None:
                m = (np.ones(n), np.ones(n))
            acc = iv.add(acc, iv.scale_nonneg(c, m))
        return acc

    def enclose(self, lo, hi, smear=None, interval_kernel=None):
        """Natural extension intersected with the mean-value form about the box centre: compiled
        in one call (:func:`.natural_c.enclose`, the same operations in the same order, tested bit
        for bit) when the kernel is available, else :meth:`enclose_numpy`.

        ``smear``: None, or a C-contiguous float64 (N, 3) array; where the derivative in u_j has
        terms and a box has width w_j > 0, ``smear[i, j]`` becomes the larger of itself and
        max |enclosure of dP/du_j| * w_j, the measure of the smear split rule
        (:func:`.branch_and_bound.search_section`).  ``interval_kernel``: as in :meth:`natural`."""
        if self.A and natural_c.kernel(interval_kernel) is not None:
            self.packed_enclosure()
            if self._enclosure.fits:
                use = self._has_deriv & ((hi - lo) > 0).any(axis=0)
                return natural_c.enclose(self._enclosure, lo, hi, use, smear)
        return self.enclose_numpy(lo, hi, smear, interval_kernel)

    def packed_enclosure(self) -> "natural_c.PackedEnclosure":
        """This polynomial and its three derivatives packed for the compiled kernel (built once);
        ``self._has_deriv`` says which derivatives have terms."""
        if self._enclosure is None:
            ds = [self.derivative(j) for j in range(3)]
            self._enclosure = natural_c.PackedEnclosure([self.packed()] + [d.packed() for d in ds])
            self._has_deriv = np.array([bool(d.A) for d in ds])
        return self._enclosure

    def enclose_numpy(self, lo, hi, smear=None, interval_kernel=None):
        """:meth:`enclose` by numpy operations (each natural extension still compiled when it can be
        and ``interval_kernel`` allows, as in :meth:`natural`)."""
        nat = self.natural(lo, hi, interval_kernel)
        if not self.A:
            return nat
        width = hi - lo
        mid = np.clip(lo + 0.5 * width, lo, hi)
        mv = self.natural(mid, mid, interval_kernel)
        for j in range(3):
            if not np.any(width[:, j] > 0):
                continue
            dj = self.derivative(j)
            if not dj.A:
                continue
            d = dj.natural(lo, hi, interval_kernel)
            if smear is not None:
                wide = width[:, j] > 0
                m = np.maximum(np.abs(d[0]), np.abs(d[1])) * width[:, j]
                smear[wide, j] = np.maximum(smear[wide, j], m[wide])
            w = (iv.down(lo[:, j] - mid[:, j]), iv.up(hi[:, j] - mid[:, j]))
            mv = iv.add(mv, iv.mul(d, w))
        return np.maximum(nat[0], mv[0]), np.minimum(nat[1], mv[1])


class Evaluator:
    """Bounds of V and of the worst-case V-dot on batches of boxes with fixed side signs;
    ``interval_kernel``: a name of :data:`.natural_c.INTERVAL_KERNELS` (None: the default)."""

    def __init__(self, d: Derived, interval_kernel: str | None = None):
        natural_c.check_kernel(interval_kernel)
        self.interval_kernel = interval_kernel
        self.d = d
        self.zero_sign = [any(par[j] and A[j] == 0 for A, par, _, _ in d.nominal + d.g) for j in range(3)]
        self.has_sigma = any(ps for _, _, ps, _ in d.nominal)
        self._cache = {}
        self._groups = {}                 # (side signs, contact flags) -> table indices, or None
        self._table = natural_c.BoundsTable()
        self._index = {}                  # id of a polynomial of the cache -> its table index

    def poly(self, kind, s, t, sigma, pm=1) -> IntervalPoly:
        """V (``kind`` "V") or P+- = nominal V-dot + pm Delta dV/de3 ("W") with the signs fixed:
        side signs s, zero-power signs t, switching sign sigma."""
        key = (kind, s, t, sigma, pm)
        if key not in self._cache:
            if kind == "V":
                coeffs = fold(self.d.V, s, s, 1)
            else:
                coeffs = fold(self.d.nominal, s, t, sigma)
                fold(self.d.g, s, t, sigma, scale=pm * self.d.delta, into=coeffs)
            self._cache[key] = IntervalPoly(coeffs)
        return self._cache[key]

    def combos(self, s, touch):
        """All (t, sigma) sign assignments a box with side signs s and contact flags must satisfy."""
        return sign_combos(s, touch, self.zero_sign, self.d.sw, self.has_sigma)

    def bounds(self, lo, hi, signs, smear=None):
        """(lower bound of V, upper bound of worst V-dot) for boxes in u with side signs (N x 3).

        ``smear``: None, or an (N, 3) array that receives, per box and coordinate, the largest
        max |dP/du_j| * w_j over V and every W polynomial of the box (:meth:`IntervalPoly.enclose`).
        One compiled call for the whole batch when the kernel takes every polynomial
        (:meth:`compiled_bounds`, the same operations in the same order), else one enclosure per
        polynomial and group of boxes (:meth:`group_bounds`)."""
        fast = self.compiled_bounds(lo, hi, signs, smear)
        return fast if fast is not None else self.group_bounds(lo, hi, signs, smear)

    def compiled_bounds(self, lo, hi, signs, smear=None):
        """:meth:`bounds` by one call of ``exo_bounds`` (:func:`.natural_c.bounds`), or None when the
        kernel is unavailable or a polynomial of the batch is empty or beyond its exponent limit."""
        if natural_c.kernel(self.interval_kernel) is None or lo.shape[0] == 0:
            return None
        touch, code = group_codes(lo, signs)
        _, at, grp = np.unique(code, return_index=True, return_inverse=True)
        members, first, count = [], [], []
        for i in at:
            key = (tuple(int(x) for x in signs[i]), tuple(bool(x) for x in touch[i]))
            if key not in self._groups:
                self._groups[key] = self._register(*key)
            ids = self._groups[key]
            if ids is None:
                return None
            first.append(len(members))
            count.append(len(ids))
            members.extend(ids)
        sm = None if smear is None else np.zeros((lo.shape[0], 3))
        vlo, wup = natural_c.bounds(self._table, lo, hi, grp.reshape(-1), first, count, members, sm)
        if smear is not None:
            smear[:] = sm
        return vlo, wup

    def _register(self, s, touch):
        """Table indices of a group's polynomials (V, then W over its sign assignments), or None."""
        polys = [self.poly("V", s, s, 1)] + [self.poly("W", s, t, sg, pm) for t, sg in self.combos(s, touch)
                                              for pm in (1, -1)]
        if any(not p.A or not p.packed_enclosure().fits for p in polys):
            return None
        for p in polys:
            if id(p) not in self._index:
                self._index[id(p)] = self._table.add(p.packed_enclosure(), p._has_deriv)
        return [self._index[id(p)] for p in polys]

    def group_bounds(self, lo, hi, signs, smear=None):
        """:meth:`bounds` group by group, one :meth:`IntervalPoly.enclose` per polynomial."""
        n = lo.shape[0]
        vlo = np.empty(n)
        wup = np.empty(n)
        for idx, s, tch in sign_groups(lo, signs):
            glo, ghi = lo[idx], hi[idx]
            sm = None if smear is None else np.zeros((idx.size, 3))
            vlo[idx] = self.poly("V", s, s, 1).enclose(glo, ghi, sm, self.interval_kernel)[0]
            best = np.full(idx.size, -np.inf)
            for t, sg in self.combos(s, tch):
                for pm in (1, -1):
                    best = np.maximum(best, self.poly("W", s, t, sg, pm).enclose(glo, ghi, sm,
                                                                                  self.interval_kernel)[1])
            wup[idx] = best
            if smear is not None:
                smear[idx] = sm
        return vlo, wup

    def side_bounds(self, lo, hi, signs, form: str = "enclose"):
        """(upper bound of V, lower bound of worst V-dot) on boxes in u with the boxes' own side
        signs (valid off the coordinate planes); ``form`` is "natural" or "enclose"."""
        n = lo.shape[0]
        vhi = np.empty(n)
        wlo = np.empty(n)
        code = ((signs > 0).astype(np.int64) * np.array([1, 2, 4])).sum(1)
        for c in np.unique(code):
            idx = np.nonzero(code == c)[0]
            s = tuple(int(v) for v in signs[idx[0]])

            def bound(poly, a=lo[idx], b=hi[idx]):   # this group's boxes, fixed at definition
                return getattr(poly, form)(a, b, interval_kernel=self.interval_kernel)

            vhi[idx] = bound(self.poly("V", s, s, 1))[1]
            sg = s[self.d.sw]
            wlo[idx] = np.maximum(bound(self.poly("W", s, s, sg, 1))[0], bound(self.poly("W", s, s, sg, -1))[0])
        return vhi, wlo

    def point_values(self, x, signs):
        """Rigorous (upper bound of V, lower bound of worst V-dot) at points x in u (N x 3), off the planes."""
        return self.side_bounds(x, x, signs, "natural")


def sign_combos(s, touch, zero_sign, sw: int, has_sigma: bool) -> list:
    """The (t, sigma) sign assignments of a box with side signs ``s`` (3,) and contact flags
    ``touch`` (3,): a coordinate whose box touches 0 takes both signs where a zero power of it
    carries a sign (``zero_sign``), the switching coordinate ``sw`` both signs of sigma where a term
    carries sign(s) (``has_sigma``); elsewhere the side sign."""
    opts = [((-1, 1) if (touch[j] and zero_sign[j]) else (s[j],)) for j in range(3)]
    sig = (-1, 1) if (touch[sw] and has_sigma) else (s[sw],)
    return [(t, sg) for t in product(*opts) for sg in sig]


def group_codes(lo, signs):
    """(contact flags, group code) of boxes with lower corners ``lo`` and side signs ``signs`` (both
    N x 3): boxes share a code when they share side signs and which coordinates touch 0."""
    touch = lo == 0.0
    code = ((signs > 0).astype(np.int64) * np.array([1, 2, 4])).sum(1) \
        + (touch.astype(np.int64) * np.array([8, 16, 32])).sum(1)
    return touch, code


def sign_groups(lo, signs):
    """Yield (indices, side signs, contact flags) of the groups of boxes (lower corners ``lo``,
    side signs ``signs``, both N x 3) of one :func:`group_codes` code."""
    touch, code = group_codes(lo, signs)
    for c in np.unique(code):
        idx = np.nonzero(code == c)[0]
        yield idx, tuple(int(x) for x in signs[idx[0]]), tuple(bool(x) for x in touch[idx[0]])

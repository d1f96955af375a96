"""Exact bounds of homogeneous polynomials in x >= 0 on dyadic boxes (python-flint integer polynomials).

A polynomial P in x = (x1, x2, x3) >= 0, homogeneous of degree D, is written P = (P+ - P-) / q with
P+ and P- of positive integer coefficients and q > 0.  A box is given by integers Lo <= Hi and an
exponent E: it is [Lo / 2^E, Hi / 2^E] (every float, and every halving of a float box, is such a
dyadic box).  By homogeneity P(X / 2^E) = P(X) / 2^(E D), so all bounds are exact integers at the
scale q 2^(E D).  Every monomial is non-decreasing in each x_j >= 0, so on the box

    P+(Lo) - P-(Hi) <= q 2^(E D) P(x) <= P+(Hi) - P-(Lo)                  (natural bound)

and, with the centre M = Lo + Hi and radii R = Hi - Lo at the scale 2^(E+1), by the mean value
theorem

    |P(x) - P(m)| <= sum_j r_j max |dP/dx_j| over the box                   (mean-value bound),

with max |dP/dx_j| from the natural bound of the derivative (homogeneous of degree D - 1).  Every
evaluation is exact integer arithmetic (FLINT ``fmpz_mpoly``), combined by the exact interval operations
of :mod:`.exact_intervals` (the core ``exo-verify selftest`` runs the IEEE 1788 vectors against): nothing is
rounded.
"""

from __future__ import annotations

from fractions import Fraction
from math import lcm

import flint

from . import exact_intervals as xi

CTX = flint.fmpz_mpoly_ctx.get(("x1", "x2", "x3"), "lex")


class NotHomogeneous(ValueError):
    """The polynomial has monomials of different total degrees."""


class ExactPoly:
    """A homogeneous polynomial {(a1, a2, a3): Fraction} with exact bounds on dyadic boxes.

    Bounds are returned as exact pairs (numerator, denominator > 0)."""

    def __init__(self, coeffs: dict, q: int | None = None):
        items = {k: Fraction(c) for k, c in coeffs.items() if c != 0}
        degrees = {sum(k) for k in items}
        if len(degrees) > 1:
            raise NotHomogeneous(f"monomials of total degrees {sorted(degrees)}")
        self.degree = degrees.pop() if degrees else 0
        self.q = q if q is not None else lcm(*(c.denominator for c in items.values())) if items else 1
        ints = {k: c * self.q for k, c in items.items()}
        if any(v.denominator != 1 for v in ints.values()):
            raise ValueError("the common denominator does not clear the coefficients")
        self.pos = CTX.from_dict({k: int(v) for k, v in ints.items() if v > 0})
        self.neg = CTX.from_dict({k: -int(v) for k, v in ints.items() if v < 0})
        self.full = self.pos - self.neg
        self.items = items
        self._derivs = None

    def derivatives(self):
        """dP/dx_j (j = 0, 1, 2) with the same q, so that their bounds share the scale."""
        if self._derivs is None:
            out = []
            for j in range(3):
                d = {}
                for A, c in self.items.items():
                    if A[j] > 0:
                        B = list(A)
                        B[j] -= 1
                        d[tuple(B)] = d.get(tuple(B), Fraction(0)) + c * A[j]
                out.append(ExactPoly(d, self.q))
            self._derivs = out
        return self._derivs

    def natural(self, lo, hi):
        """(lower, upper) at the scale q 2^(E D) of the box [lo, hi] / 2^E (lo, hi: 3 ints, 0 <= lo <= hi)."""
        return (self.pos(*lo) - self.neg(*hi), self.pos(*hi) - self.neg(*lo))

    def _mean_value(self, lo, hi):
        """Mean-value bound (lower, upper) at the scale q 2^((E + 1) D)."""
        mid = [a + b for a, b in zip(lo, hi)]
        lo2, hi2 = [2 * a for a in lo], [2 * b for b in hi]
        acc = xi.interval(int(self.full(*mid)))
        for j, dp in enumerate(self.derivatives()):
            r = hi[j] - lo[j]
            if r:
                a, b = dp.natural(lo2, hi2)
                acc = xi.add(acc, xi.symmetric_mul((int(a), int(b)), r))
        return acc

    def _scale(self, e: int, extra: int) -> int:
        return self.q << ((e + extra) * self.degree)

    def upper(self, lo, hi, e: int):
        """An exact upper bound of P on the box: (numerator, denominator)."""
        nat = self.natural(lo, hi)[1]
        if nat < 0:
            return int(nat), self._scale(e, 0)
        mv = self._mean_value(lo, hi)[1]
        return int(min(nat * (1 << self.degree), mv)), self._scale(e, 1)

    def lower(self, lo, hi, e: int):
        """An exact lower bound of P on the box: (numerator, denominator)."""
        nat = self.natural(lo, hi)[0]
        if nat > 0:
            return int(nat), self._scale(e, 0)
        mv = self._mean_value(lo, hi)[0]
        return int(max(nat * (1 << self.degree), mv)), self._scale(e, 1)


def dyadic(values) -> tuple:
    """(integers N, exponent E) with values = N / 2^E exactly, for floats or dyadic rationals."""
    fr = [Fraction(v) for v in values]
    e = 0
    for f in fr:
        d = f.denominator
        if d & (d - 1):
            raise ValueError(f"{f} is not a dyadic rational")
        e = max(e, d.bit_length() - 1)
    return [int(f * (1 << e)) for f in fr], e

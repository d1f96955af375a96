"""Exact enclosures of polynomials in x >= 0 on boxes, with python-flint's exact rational polynomials.

A polynomial P in x = (x1, x2, x3) >= 0 is split as P = P+ - P- with P+, P- of positive
coefficients; every monomial is non-decreasing in each x_j >= 0, so on the box [lo, hi]

    P+(lo) - P-(hi) <= P(x) <= P+(hi) - P-(lo)                    (natural bound)

and, with the centre m and the radii r = (hi - lo)/2, by the mean value theorem

    |P(x) - P(m)| <= sum_j r_j max |dP/dx_j| over the box          (mean-value bound),

where max |dP/dx_j| is taken from the natural bound of the derivative.  All evaluations are exact
rational arithmetic (FLINT ``fmpq_mpoly``): there is no rounding to account for.
"""

from __future__ import annotations

from fractions import Fraction

import flint

from . import exact_intervals as xi

CTX = flint.fmpq_mpoly_ctx.get(("x1", "x2", "x3"), "lex")


def fmpq(value) -> flint.fmpq:
    """An exact rational (fmpq, Fraction, int, or float taken as its exact binary value) as fmpq."""
    if isinstance(value, flint.fmpq):
        return value
    f = Fraction(value)
    return flint.fmpq(f.numerator, f.denominator)


class ExactPoly:
    """A polynomial {(a1, a2, a3): Fraction} with exact natural and mean-value bounds on boxes."""

    def __init__(self, coeffs: dict):
        items = {k: fmpq(c) for k, c in coeffs.items() if c != 0}
        self.zero = not items
        self.pos = CTX.from_dict({k: c for k, c in items.items() if c > 0})
        self.neg = CTX.from_dict({k: -c for k, c in items.items() if c < 0})
        self.full = self.pos - self.neg
        self._derivs = None

    def derivatives(self):
        if self._derivs is None:
            self._derivs = [ExactPoly._from(self.full.derivative(j)) for j in range(3)]
        return self._derivs

    @staticmethod
    def _from(p) -> "ExactPoly":
        return ExactPoly({k: c for k, c in p.to_dict().items()})

    def natural(self, lo, hi):
        """[P+(lo) - P-(hi), P+(hi) - P-(lo)] on the box (lo, hi: 3 fmpq each, 0 <= lo <= hi)."""
        if self.zero:
            return (flint.fmpq(0), flint.fmpq(0))
        return (self.pos(*lo) - self.neg(*hi), self.pos(*hi) - self.neg(*lo))

    def upper(self, lo, hi):
        """An exact upper bound of P on the box: natural bound, tightened by the mean-value bound."""
        up = self.natural(lo, hi)[1]
        return min(up, self.mean_value(lo, hi)[1]) if up >= 0 else up

    def lower(self, lo, hi):
        """An exact lower bound of P on the box: natural bound, tightened by the mean-value bound."""
        low = self.natural(lo, hi)[0]
        return max(low, self.mean_value(lo, hi)[0]) if low <= 0 else low

    def mean_value(self, lo, hi):
        m = [(a + b) / 2 for a, b in zip(lo, hi)]
        centre = self.full(*m) if not self.zero else flint.fmpq(0)
        acc = xi.interval(centre)
        for j, dp in enumerate(self.derivatives()):
            r = (hi[j] - lo[j]) / 2
            if r == 0 or dp.zero:
                continue
            acc = xi.add(acc, xi.symmetric_mul(dp.natural(lo, hi), r))
        return acc

"""Closed intervals with exact rational ends: the arithmetic of the independent checker.

An interval is a pair ``(lo, hi)`` of exact rationals (``fractions.Fraction`` or python-flint
``fmpq``; the functions only use ``+``, ``-``, ``*`` and comparisons of the ends, so they work
for both).  There is no rounding: every result is the exact range of the operation over the
operands, so enclosure needs no error analysis.  Only bounded, non-empty intervals are
represented (the checker never needs others).

This module shares no code with :mod:`exo_verify.intervals` (the prover's float64 arithmetic
with outward rounding); ``exo-verify selftest`` runs the IEEE 1788 test vectors against both.
"""

from __future__ import annotations

from fractions import Fraction


def interval(lo, hi=None):
    """The interval [lo, hi] (a point when ``hi`` is omitted); ValueError when lo > hi."""
    hi = lo if hi is None else hi
    if lo > hi:
        raise ValueError(f"empty interval [{lo}, {hi}]")
    return (lo, hi)


def neg(a):
    return (-a[1], -a[0])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1])


def sub(a, b):
    return (a[0] - b[1], a[1] - b[0])


def mul(a, b):
    """Exact product range: the extremes of the four end products."""
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return (min(p), max(p))


def sqr(a):
    lo, hi = a
    if lo >= 0:
        return (lo * lo, hi * hi)
    if hi <= 0:
        return (hi * hi, lo * lo)
    return (lo * 0, max(lo * lo, hi * hi))


def pown(a, n: int):
    """a^n for an integer n >= 0 (n = 0 gives [1, 1]); negative n is not part of this core."""
    if n < 0:
        raise ValueError("pown with a negative exponent is not implemented")
    lo, hi = a
    if n == 0:
        return (lo * 0 + 1, lo * 0 + 1)
    if n % 2 == 1:
        return (lo ** n, hi ** n)
    return sqr(pown(a, n // 2)) if n > 2 else sqr(a)


def symmetric_mul(a, r):
    """a * [-r, r] for r >= 0: [-m r, m r] with m = max(|a.lo|, |a.hi|)."""
    m = max(abs(a[0]), abs(a[1]))
    return (-m * r, m * r)


def exact(x) -> Fraction:
    """A float or integer as the exact rational it denotes."""
    return Fraction(x)

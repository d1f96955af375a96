"""Interval arithmetic with outward rounding, vectorised over many boxes (numpy).

An interval is a pair of float64 arrays ``(lo, hi)`` of equal shape (one entry per box).
Every operation returns an interval that contains the exact real result for all real
operands inside the input intervals.

Error bound (what the enclosure rests on)
-----------------------------------------
Each float64 ``+``, ``-`` and ``*`` of numpy is an IEEE-754 operation rounded to
nearest, so its result differs from the exact real result by at most half a unit in
the last place (ulp), or by at most 2^-1075 in the subnormal range.  After every such
operation the lower end is moved one float down and the upper end one float up
(``np.nextafter``), which covers that error; so the computed intervals are enclosures
(at the price of about 2 ulp of extra width per operation).  Overflow to +-inf keeps
the enclosure valid (an infinite end is a trivially true bound).  No ``pow``, ``exp``
or other library function with unspecified accuracy is used: integer powers are
products.  Rational constants enter through :func:`fraction_interval`, which gives
the two floats bracketing the exact rational.  This relies on numpy computing in
IEEE double precision with round-to-nearest (the default on x86-64/SSE2 and
aarch64; no x87 extended precision, no fused multiply-add contraction).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

_NEG = -np.inf
_POS = np.inf


def down(x):
    """The next float below ``x`` (elementwise): a lower bound of a rounded result."""
    return np.nextafter(x, _NEG)


def up(x):
    """The next float above ``x`` (elementwise): an upper bound of a rounded result."""
    return np.nextafter(x, _POS)


def fraction_interval(c: Fraction) -> tuple[float, float]:
    """Floats ``(lo, hi)`` with ``lo <= c <= hi`` (equal when ``c`` is a binary float)."""
    c = Fraction(c)
    try:
        f = float(c)  # correctly rounded in CPython
    except OverflowError:
        big = float(np.finfo(np.float64).max)
        return (big, _POS) if c > 0 else (_NEG, -big)
    exact = Fraction(f)
    if exact == c:
        return f, f
    if exact < c:
        return f, float(np.nextafter(f, _POS))
    return float(np.nextafter(f, _NEG)), f


def add(a, b):
    """Interval sum of ``a = (lo, hi)`` and ``b = (lo, hi)``."""
    return down(a[0] + b[0]), up(a[1] + b[1])


def mul(a, b):
    """Interval product (general signs)."""
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    lo = np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3]))
    hi = np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3]))
    return down(lo), up(hi)


def mul_nonneg(a, b):
    """Product of two intervals that lie in [0, inf) (lower end clamped at the true bound 0)."""
    return np.maximum(down(a[0] * b[0]), 0.0), up(a[1] * b[1])


def scale_nonneg(c: tuple[float, float], m):
    """Product of a scalar interval ``c = (clo, chi)`` and an interval ``m`` in [0, inf)."""
    clo, chi = c
    if clo >= 0.0:
        return down(clo * m[0]), up(chi * m[1])
    if chi <= 0.0:
        return down(clo * m[1]), up(chi * m[0])
    return down(clo * m[1]), up(chi * m[1])


def powers_nonneg(x, max_power: int):
    """Enclosures of ``x**k`` for k = 0..max_power, for an interval ``x`` in [0, inf).

    Returns two lists ``(lo_list, hi_list)`` of arrays; entry k encloses x^k.
    """
    lo_list = [np.ones_like(x[0])]
    hi_list = [np.ones_like(x[1])]
    for _ in range(max_power):
        lo, hi = mul_nonneg((lo_list[-1], hi_list[-1]), x)
        lo_list.append(lo)
        hi_list.append(hi)
    return lo_list, hi_list

"""Run-time checks of the floating-point behaviour that :mod:`exo_verify.intervals` relies on.

The prover's enclosures are sound only if numpy's float64 array arithmetic is IEEE 754 binary64
with round-to-nearest-even, keeps subnormals (no flush-to-zero / denormals-are-zero), rounds
every operation once to 53 bits (no x87 extended precision, no double rounding, no contraction of
``a * b + c`` into a fused multiply-add) and ``np.nextafter`` steps to the adjacent float.  Every
check computes its operands in numpy arrays (length 1 and a long array, so that scalar and
SIMD loops are both exercised) and compares with exact rational (Fraction) references.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .itl import float_down, float_up

_LONG = 1031  # an odd length: vector loops plus a scalar remainder


@dataclass(frozen=True)
class PlatformCheck:
    """One named check: ``passed`` and a one-line ``detail`` of what was computed."""

    name: str
    passed: bool
    detail: str


def _arr(x: float, n: int = 1) -> np.ndarray:
    return np.full(n, x, dtype=np.float64)


def _all(values: np.ndarray, expected: float) -> bool:
    """Every entry equals ``expected`` bit for bit (so -0.0 != 0.0)."""
    v = np.asarray(values, dtype=np.float64)
    return bool(np.all(v.view(np.int64) == np.float64(expected).view(np.int64)))


def round_nearest(c: Fraction) -> float:
    """The float64 nearest to the exact rational ``c``, ties to even (IEEE roundTiesToEven)."""
    lo, hi = float_down(c), float_up(c)
    if lo == hi:
        return lo
    if math.isinf(lo) or math.isinf(hi):  # beyond +-MAX: IEEE overflows from MAX + ulp(MAX) / 2 on
        edge = Fraction(2) ** 1024 - Fraction(2) ** 970
        return (hi if c >= edge else lo) if c > 0 else (lo if c <= -edge else hi)
    dl, dh = c - Fraction(lo), Fraction(hi) - c
    if dl != dh:
        return lo if dl < dh else hi
    return lo if (int(np.float64(lo).view(np.int64)) & 1) == 0 else hi


def check_round_to_nearest() -> PlatformCheck:
    """1 + 2^-53 == 1, 1 + 2^-52 != 1, ties to even (1 + 3 2^-53 -> 1 + 2^-51), symmetric for -1."""
    u = 2.0 ** -53
    cases = [(1.0, u, 1.0), (1.0, 2 * u, 1.0 + 2 * u), (1.0, 3 * u, 1.0 + 4 * u),
             (-1.0, -u, -1.0), (-1.0, -3 * u, -1.0 - 4 * u), (1.0, u * (1 + 2.0 ** -30), 1.0 + 2 * u)]
    bad = [f"{a!r} + {b!r}" for a, b, want in cases for n in (1, _LONG) if not _all(_arr(a, n) + _arr(b, n), want)]
    return PlatformCheck("round_to_nearest_even", not bad,
                         "numpy float64 + rounds to nearest, ties to even" if not bad else
                         f"not round-to-nearest-even: {bad[0]}")


def check_subnormals() -> PlatformCheck:
    """Subnormals survive numpy *, / and + (no flush-to-zero) and are read as non-zero (no DAZ)."""
    tiny, smallest_normal = 2.0 ** -1074, 2.0 ** -1022
    cases = [("2^-1074 * 1", lambda n: _arr(tiny, n) * _arr(1.0, n), tiny),
             ("2^-1022 / 2", lambda n: _arr(smallest_normal, n) / _arr(2.0, n), 2.0 ** -1023),
             ("2^-1074 + 2^-1074", lambda n: _arr(tiny, n) + _arr(tiny, n), 2.0 ** -1073),
             ("2^-1074 * 2^52", lambda n: _arr(tiny, n) * _arr(2.0 ** 52, n), smallest_normal),
             ("2^-1022 - 2^-1074", lambda n: _arr(smallest_normal, n) - _arr(tiny, n), smallest_normal - tiny)]
    bad = [text for text, f, want in cases for n in (1, _LONG) if not (_all(f(n), want) and want > 0)]
    return PlatformCheck("no_flush_to_zero", not bad,
                         "subnormal results and operands are kept (2^-1074 * 1 = 2^-1074, 2^-1022 / 2 = 2^-1023)"
                         if not bad else f"subnormals flushed to zero: {bad[0]} is wrong")


def check_no_extended_precision() -> PlatformCheck:
    """Each operation rounds once to 53 bits: 1 + (2^-53 + 2^-70) = 1 + 2^-52 (rounding first to a
    64-bit x87 significand gives the tie 1 + 2^-53, then 1), and (1 + 2^-53) - 1 = 0 in one expression."""
    b = 2.0 ** -53 + 2.0 ** -70
    want = round_nearest(1 + Fraction(b))
    double_rounded = round_nearest(round_nearest_bits(1 + Fraction(b), 64))
    ok = want != double_rounded
    for n in (1, _LONG):
        ok &= _all(_arr(1.0, n) + _arr(b, n), want)
        one = _arr(1.0, n)
        ok &= _all((one + _arr(2.0 ** -53, n)) - one, 0.0)
    return PlatformCheck("no_extended_precision", ok,
                         (f"1 + (2^-53 + 2^-70) = {want.hex()} "
                          f"(80-bit double rounding would give {double_rounded.hex()})") if ok
                         else "numpy float64 results differ from single rounding to 53 bits (extended precision?)")


def round_nearest_bits(c: Fraction, bits: int) -> Fraction:
    """``c`` (> 0) rounded to nearest-even with a ``bits``-bit significand (no exponent limits)."""
    e = math.floor(math.log2(c))
    while Fraction(2) ** e > c:
        e -= 1
    while Fraction(2) ** (e + 1) <= c:
        e += 1
    scale = Fraction(2) ** (bits - 1 - e)
    m = c * scale
    q, r = divmod(m.numerator, m.denominator)
    if 2 * r > m.denominator or (2 * r == m.denominator and q % 2 == 1):
        q += 1
    return Fraction(q) / scale


def check_no_fma_contraction() -> PlatformCheck:
    """numpy's a * b + c (as in intervals.up_cheap and the product hulls) rounds twice: with
    a = b = 1 + 2^-30, c = -(1 + 2^-29) the exact a b + c = 2^-60 (what a fused multiply-add
    gives) but round(round(a b) + c) = 0."""
    a = b = 1.0 + 2.0 ** -30
    c = -(1.0 + 2.0 ** -29)
    two_roundings = round_nearest(Fraction(round_nearest(Fraction(a) * Fraction(b))) + Fraction(c))
    fused = round_nearest(Fraction(a) * Fraction(b) + Fraction(c))
    ok = two_roundings != fused
    for n in (1, _LONG):
        x, y, z = _arr(a, n), _arr(b, n), _arr(c, n)
        ok &= _all(x * y + z, two_roundings) and _all(z + x * y, two_roundings)
        ok &= _all(np.abs(x) * y + z, two_roundings)
    return PlatformCheck("no_fma_contraction", ok,
                         f"a*b+c = {two_roundings!r} (two roundings; a fused multiply-add gives {fused!r})" if ok
                         else "numpy a*b+c is not round(round(a*b)+c): a fused multiply-add is contracted")


@np.errstate(all="ignore")
def check_nextafter() -> PlatformCheck:
    """np.nextafter(x, +-inf) is the adjacent float (bit pattern +-1) for normal, subnormal, zero,
    binade boundaries and the largest float; nextafter(+-MAX, +-inf) = +-inf."""
    rng = random.Random(1788)
    xs = [1.0, -1.0, 2.0, 0.5, 2.0 ** -1074, 2.0 ** -1022, 3.0 * 2 ** -1070, 1e308, -1e-310, 1.7976931348623157e308]
    xs += [math.ldexp(rng.uniform(1, 2), rng.randint(-1074, 1023)) * rng.choice((-1, 1)) for _ in range(2000)]
    x = np.array(xs)
    bits = x.view(np.int64)
    up, down = np.nextafter(x, np.inf), np.nextafter(x, -np.inf)
    step = np.where(x > 0, 1, -1)
    ok = bool(np.all(up.view(np.int64) - bits == step))
    ok &= bool(np.all(bits - down.view(np.int64) == step))
    ok &= bool(np.all((up > x) & (down < x)))
    ok &= np.nextafter(0.0, np.inf) == 2.0 ** -1074 and np.nextafter(0.0, -np.inf) == -(2.0 ** -1074)
    ok &= np.nextafter(1.7976931348623157e308, np.inf) == np.inf
    ok &= all(float(Fraction(float(u)) - Fraction(v)) == math.ulp(v)
              for u, v in zip(up[:10], xs[:10]) if 0 < v and math.isfinite(u))
    return PlatformCheck("nextafter_one_ulp", bool(ok),
                         f"np.nextafter moves {len(xs)} floats (normal, subnormal, 0, MAX) by exactly one ulp"
                         if ok else "np.nextafter does not step to the adjacent float")


@np.errstate(all="ignore")
def check_correct_rounding() -> PlatformCheck:
    """numpy's + - * / and sqrt of random float64 operands (normal and subnormal range) equal the
    exact results rounded to nearest-even (the half-ulp error bound the prover assumes)."""
    rng = random.Random(2015)
    def draw():
        return math.ldexp(rng.uniform(1, 2), rng.randint(-1074, 1000)) * rng.choice((-1, 1))
    a = np.array([draw() for _ in range(400)] + [2.0 ** -1074, 1e-310, 1.5, 3.0])
    b = np.array([math.ldexp(draw(), rng.randint(-40, 40)) if i % 3 else draw() for i in range(len(a))])
    b = np.where(b == 0, 1.0, b)
    with np.errstate(all="ignore"):
        got = {"+": a + b, "-": a - b, "*": a * b, "/": a / b, "sqrt": np.sqrt(np.abs(a))}
    bad = []
    for i in range(len(a)):
        fa, fb = Fraction(float(a[i])), Fraction(float(b[i]))
        for op, exact in (("+", fa + fb), ("-", fa - fb), ("*", fa * fb), ("/", fa / fb)):
            want = round_nearest(exact)
            if got[op][i] != want:
                bad.append(f"{a[i].hex()} {op} {b[i].hex()}")
        root, x = float(got["sqrt"][i]), abs(fa)
        below = (Fraction(math.nextafter(root, -math.inf)) + Fraction(root)) / 2  # midpoints to the
        above = (Fraction(math.nextafter(root, math.inf)) + Fraction(root)) / 2  # neighbouring floats
        if not (0 < root < math.inf and below ** 2 <= x <= above ** 2):
            bad.append(f"sqrt {abs(a[i]).hex()}")
    return PlatformCheck("correct_rounding", not bad,
                         f"+ - * / sqrt of {len(a)} random operand pairs are correctly rounded" if not bad
                         else f"{len(bad)} results not correctly rounded, e.g. {bad[0]}")


CHECKS = (check_round_to_nearest, check_subnormals, check_no_extended_precision, check_no_fma_contraction,
          check_nextafter, check_correct_rounding)


def run_platform_checks() -> list[PlatformCheck]:
    """Every platform check, in a fixed order."""
    with np.errstate(all="ignore"):
        return [check() for check in CHECKS]

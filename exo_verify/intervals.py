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

import math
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
    """Floats ``(lo, hi)`` with ``lo <= c <= hi`` (equal when ``c`` is a binary float).

    In integers throughout: f = n / d is CPython's correctly rounded true division (what
    ``float(Fraction)`` computes), and f = a / b exactly (``as_integer_ratio``) is compared with
    n / d by a*d against n*b (b, d > 0), so no Fraction is built.
    """
    if isinstance(c, Fraction):
        n, d = c.numerator, c.denominator
    elif isinstance(c, int):
        n, d = int(c), 1
    else:
        c = Fraction(c)
        n, d = c.numerator, c.denominator
    try:
        f = n / d
    except OverflowError:
        big = float(np.finfo(np.float64).max)
        return (big, _POS) if n > 0 else (_NEG, -big)
    a, b = f.as_integer_ratio()
    lhs, rhs = a * d, n * b
    if lhs == rhs:
        return f, f
    if lhs < rhs:
        return f, math.nextafter(f, _POS)
    return math.nextafter(f, _NEG), f


def add(a, b):
    """Interval sum of ``a = (lo, hi)`` and ``b = (lo, hi)``."""
    return down(a[0] + b[0]), up(a[1] + b[1])


def mul(a, b):
    """Interval product (general signs)."""
    lo, hi = _product_hull(a, b)
    return down(lo), up(hi)


def _product_hull(a, b):
    """(min, max) of the four float end products of ``a`` and ``b``, not yet rounded outward."""
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return (np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3])),
            np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3])))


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


# --- extensions (interval evaluation of CasADi Functions, robot-level model bounds) ------------
# Their ends are moved outward by up_cheap / down_cheap (at least one float, cheaper than
# np.nextafter).  A NaN end carries no information (from inf - inf, 0 * inf, inf / inf on
# unbounded inputs) and is read as an infinite end (``clean``); finite inputs never give NaN.

_STEP = 2.0 ** -52
_TINY = 2.0 ** -1022
_MAX = float(np.finfo(np.float64).max)


def up_cheap(x):
    """x + (|x| 2^-52 + 2^-1022): at least the next float above x (so an upper bound of any real
    that x approximates to within half an ulp).

    For |x| in [2^k, 2^(k+1)), ulp(x) = 2^(k-52) <= |x| 2^-52 (exact unless it underflows); for
    |x| < 2^-970 the added 2^-1022 (the smallest normal float, chosen so that no subnormal operand
    slows the arithmetic down) is >= ulp(x).  The rounded step is >= ulp(x), and rounding
    x + step to nearest gives a float >= x + ulp(x) >= succ(x).  Overflow gives inf.  An upper end
    that overflowed to -inf (the exact value is below -MAX) is first replaced by -MAX, a valid
    upper bound, so finite operands never give a NaN end.
    """
    x = np.maximum(x, -_MAX)
    return x + (np.abs(x) * _STEP + _TINY)


def down_cheap(x):
    """x - (|x| 2^-52 + 2^-1022): at most the next float below x (mirror of :func:`up_cheap`; a lower
    end that overflowed to +inf is first replaced by MAX)."""
    x = np.minimum(x, _MAX)
    return x - (np.abs(x) * _STEP + _TINY)


def add_cheap(a, b):
    """Interval sum as :func:`add`, ends moved outward by :func:`down_cheap` / :func:`up_cheap`."""
    return down_cheap(a[0] + b[0]), up_cheap(a[1] + b[1])


def mul_cheap(a, b):
    """Interval product as :func:`mul`, ends moved outward by :func:`down_cheap` / :func:`up_cheap`."""
    lo, hi = _product_hull(a, b)
    return down_cheap(lo), up_cheap(hi)


def neg(a):
    """-a (exact)."""
    return -a[1], -a[0]


def sub(a, b):
    """Interval difference a - b: each end is one IEEE subtraction, then one float outward."""
    return down_cheap(a[0] - b[1]), up_cheap(a[1] - b[0])


def twice(a):
    """2 a: multiplication by 2 is exact in binary floating point (overflow gives inf, still a bound)."""
    return 2.0 * a[0], 2.0 * a[1]


def div(a, b):
    """Interval quotient a / b.

    Soundness: where 0 is not in b, x / y is continuous on the box and monotone in each argument
    (d/dx = 1/y and d/dy = -x/y^2 have constant signs on each orthant piece), so its range is
    spanned by the four corner quotients; each IEEE division is correctly rounded, so one float
    outward covers its error.  Where b contains 0 the result is (-inf, inf).
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = (a[0] / b[0], a[0] / b[1], a[1] / b[0], a[1] / b[1])
    lo = np.minimum(np.minimum(q[0], q[1]), np.minimum(q[2], q[3]))
    hi = np.maximum(np.maximum(q[0], q[1]), np.maximum(q[2], q[3]))
    zero_in = ~((b[0] > 0) | (b[1] < 0))
    return np.where(zero_in, _NEG, down_cheap(lo)), np.where(zero_in, _POS, up_cheap(hi))


def sqr(a):
    """a^2 for a general-sign interval (tighter than mul(a, a): the result is >= 0).

    x^2 is decreasing on (-inf, 0] and increasing on [0, inf): the range is [lo^2, hi^2] for lo >= 0,
    [hi^2, lo^2] for hi <= 0 and [0, max(lo^2, hi^2)] otherwise; products rounded outward, the
    lower end clamped at the true bound 0.
    """
    lo, hi = a
    l2, h2 = lo * lo, hi * hi
    pos, neg_ = lo >= 0, hi <= 0
    rlo = np.where(pos, down_cheap(l2), np.where(neg_, down_cheap(h2), 0.0))
    rhi = np.where(pos, h2, np.where(neg_, l2, np.maximum(l2, h2)))
    return np.maximum(rlo, 0.0), up_cheap(rhi)


def _pow_nonneg(x, k: int, rounding):
    """x^k for floats x >= 0 by k - 1 multiplications, each rounded with ``rounding`` (down or up);
    monotone rounding of products of non-negative numbers keeps the direction of the bound."""
    r = x
    for _ in range(k - 1):
        r = rounding(r * x)
    return r


def pown(a, k: int):
    """a^k for an integer k (general signs).

    k = 0: [1, 1].  k > 0 even: x^k = |x|^k with |x| in [m, M] (m = 0 where a contains 0), and
    t -> t^k is increasing on [0, inf).  k > 0 odd: x^k is increasing, so [lo^k, hi^k], each end
    computed as sign(x) |x|^k with |x|^k rounded in the direction that keeps the bound.  k < 0:
    1 / a^(-k) by :func:`div`.  No ``pow`` is used: powers are products.
    """
    k = int(k)
    lo, hi = np.asarray(a[0], dtype=float), np.asarray(a[1], dtype=float)
    if k == 0:
        one = np.ones(np.broadcast(lo, hi).shape)
        return one, one.copy()
    if k < 0:
        return div((1.0, 1.0), pown(a, -k))
    if k == 1:
        return lo, hi
    if k % 2 == 0:
        m = np.where(lo >= 0, lo, np.where(hi <= 0, -hi, 0.0))
        big = np.maximum(np.abs(lo), np.abs(hi))
        return np.maximum(_pow_nonneg(m, k, down_cheap), 0.0), _pow_nonneg(big, k, up_cheap)
    rlo = np.where(lo >= 0, _pow_nonneg(np.abs(lo), k, down_cheap), -_pow_nonneg(np.abs(lo), k, up_cheap))
    rhi = np.where(hi >= 0, _pow_nonneg(np.abs(hi), k, up_cheap), -_pow_nonneg(np.abs(hi), k, down_cheap))
    return rlo, rhi


def sqrt(a):
    """Square root on the part of a inside [0, inf) (IEEE sqrt is correctly rounded: one float
    outward covers it; the lower end is clamped at the true bound 0).  hi < 0 gives a NaN upper end."""
    with np.errstate(invalid="ignore"):
        lo = np.maximum(down_cheap(np.sqrt(np.maximum(a[0], 0.0))), 0.0)
        hi = up_cheap(np.sqrt(a[1]))
    return lo, hi


def fabs(a):
    """|a| (exact): [lo, hi] if lo >= 0, [-hi, -lo] if hi <= 0, else [0, max(-lo, hi)]."""
    lo, hi = a
    pos, neg_ = lo >= 0, hi <= 0
    rlo = np.where(pos, lo, np.where(neg_, -hi, 0.0))
    rhi = np.where(pos, hi, np.where(neg_, -lo, np.maximum(-lo, hi)))
    return rlo, rhi


def fmin(a, b):
    """min(a, b) (exact: min is non-decreasing in both arguments)."""
    return np.minimum(a[0], b[0]), np.minimum(a[1], b[1])


def fmax(a, b):
    """max(a, b) (exact: max is non-decreasing in both arguments)."""
    return np.maximum(a[0], b[0]), np.maximum(a[1], b[1])


def mul_up_nonneg(a, b):
    """Upper bound of x y for reals 0 <= x <= a, 0 <= y <= b (arrays).  Exactly 0 where a or b is 0
    (then x or y is 0); elsewhere the product rounded up."""
    with np.errstate(invalid="ignore"):
        return np.where((a == 0) | (b == 0), 0.0, up_cheap(a * b))


def add_up_nonneg(a, b):
    """Upper bound of x + y for reals 0 <= x <= a, 0 <= y <= b.  A float sum of non-negative
    numbers is 0 only when both are 0 (then it is exact); elsewhere it is rounded up."""
    s = a + b
    return np.where(s == 0, 0.0, up_cheap(s))


# --- interval matrices: pairs (lo, hi) of arrays (..., r, c); magnitude bounds: arrays >= 0 ------

def eye_like(a: np.ndarray) -> np.ndarray:
    """Identity matrices of the shape of a (..., n, n)."""
    return np.broadcast_to(np.eye(a.shape[-1]), a.shape).copy()


def mag(a) -> np.ndarray:
    """Upper bound of |x| over the interval matrix a (NaN ends count as unbounded)."""
    m = np.maximum(np.abs(a[0]), np.abs(a[1]))
    return np.where(np.isnan(m), _POS, m)


def clean(a):
    """The interval with NaN ends (from 0 * inf) replaced by infinite ends (no information)."""
    return np.where(np.isnan(a[0]), -_POS, a[0]), np.where(np.isnan(a[1]), _POS, a[1])


class Mids:
    """Float midpoints of the operands of :func:`matmul`, one list per evaluation.

    On a box's reference evaluation (the zero region) the midpoints of the operands are recorded;
    every other region replays them in the same order.  Any float midpoint gives a valid
    enclosure (the radius covers the interval around it); fixed midpoints make every product a
    non-decreasing function of the operand intervals, so the bounds are isotone in the region.
    """

    def __init__(self, stored=None):
        self.recording = stored is None
        self.stored = [] if stored is None else stored
        self.position = 0

    def __call__(self, a) -> np.ndarray:
        if self.recording:
            m = 0.5 * a[0] + 0.5 * a[1]
            m = np.where(np.isfinite(m), m, 0.0)
            self.stored.append(m)
            return m
        m = self.stored[self.position]
        self.position += 1
        return m


def radius(a, m: np.ndarray) -> np.ndarray:
    """r >= 0 with a inside [m - r, m + r] (0 where a is the point m)."""
    d = np.maximum(a[1] - m, m - a[0])
    return np.where(d == 0, 0.0, up_cheap(d))


def matmul(a, b, mids: Mids):
    """Interval product of interval matrices a (..., r, k), b (..., k, c) in midpoint-radius form.

    With a in <ma, ra>, b in <mb, rb>: |ab - ma mb| <= |ma| rb + ra (|mb| + rb); the float product
    fl(ma mb) (any summation order, FMA or not) is within gamma_k |ma||mb| of ma mb
    (gamma_k = k u / (1 - k u), u = 2^-53); the non-negative float expressions are covered by the
    factor 1 + 1e-12 and 1e-300 (underflow); the ends are rounded outward.
    """
    ma, mb = mids(a), mids(b)
    ra, rb = radius(a, ma), radius(b, mb)
    k = ma.shape[-1]
    gamma = k * 2.0 ** -53 / (1 - k * 2.0 ** -53) * 1.01
    with np.errstate(invalid="ignore", over="ignore"):
        centre = ma @ mb
        aa, ab = np.abs(ma), np.abs(mb)
        rad = up_cheap((aa @ rb + ra @ (ab + rb) + gamma * (aa @ ab)) * (1.0 + 1e-12) + 1e-300)
        return clean((down_cheap(centre - rad), up_cheap(centre + rad)))


def matmul_up(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Upper bound of the product of two non-negative matrices of upper bounds (exact zeros kept)."""
    acc = None
    for t in range(a.shape[-1]):
        term = mul_up_nonneg(a[..., :, t, None], b[..., None, t, :])
        acc = term if acc is None else add_up_nonneg(acc, term)
    return acc


def widen(a, half: np.ndarray):
    """a + [-half, half] (outward)."""
    return add_cheap(a, (-half, half))


def sum_up(x: np.ndarray, axis: int) -> np.ndarray:
    """Upper bound of the sum of non-negative upper bounds along ``axis`` (exact zeros kept)."""
    x = np.moveaxis(x, axis, 0)
    acc = x[0]
    for term in x[1:]:
        acc = add_up_nonneg(acc, term)
    return acc


def _div_up(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Upper bound of a / b for a >= 0, b > 0 (0 stays 0: 0 / b is exact)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return np.where(a == 0, 0.0, up_cheap(a / b))


def neumann_upper(a: np.ndarray, v: np.ndarray, terms: int = 8) -> np.ndarray:
    """X >= sum_{m>=0} a^m elementwise (a >= 0 (N, n, n), weights v > 0 (N, n)); +inf where not shown.

    With T = a^K (K = terms) and lam >= max_b (T v)_b / v_b, lam < 1: T^m v <= lam^m v, so
    (T^m)_bi <= lam^m v_b / v_i and sum_{m>=2} T^m <= (T^2 v)_j / (v_i (1 - lam)); then
    sum_m a^m = (sum_{m<K} a^m)(I + T + sum_{m>=2} T^m).  Fixed v makes X non-decreasing in a.
    """
    eye = eye_like(a)
    s, p = eye, eye
    for _ in range(terms - 1):
        p = matmul_up(p, a)
        s = add_up_nonneg(s, p)
    t = matmul_up(p, a)
    lam = np.max(_div_up(matmul_up(t, v[..., None])[..., 0], v), axis=-1)
    t2v = matmul_up(t, matmul_up(t, v[..., None]))[..., 0]
    tail = _div_up(_div_up(t2v[..., :, None], v[..., None, :]), down_cheap(1.0 - lam)[..., None, None])
    x = matmul_up(s, add_up_nonneg(add_up_nonneg(eye, t), tail))
    ok = (lam < 1.0) & np.isfinite(lam)
    return np.where(ok[..., None, None], x, _POS)

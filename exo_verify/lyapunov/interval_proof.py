"""Rigorous proof that V > 0 and worst-case V-dot < 0 (interval branch and bound).

``prove(controller, gains, delta, terms, coeffs)`` proves, for exactly the given rational
coefficients, that the candidate ``V = sum_i c_i T_i`` (terms of
:mod:`exo_verify.lyapunov.terms`) satisfies

    V >= v_min > 0   and   max_{|df/dt| <= delta} dV/dt <= vdot_max < 0

on the whole homogeneous section max(|e1/D|^(1/3), |x2/D|^(1/2), |e3/D|) = 1, D = delta (the
unit cube when delta = 1; see :func:`section`), of the closed-loop error system (23) (DIC,
x2 = e2) or (14) (3-STA, written in (e1, psi, e3), x2 = psi of eq. 11).  Both systems are
homogeneous of degree -1 with weights (3, 2, 1) and V is checked to be homogeneous of a degree
m > 0, so the bounds on the section extend to the whole state space by dilation: V is positive definite and, by homogeneity, dV/dt <= -kappa V^((m-1)/m) with
kappa > 0, which gives finite-time stability (the usual homogeneous Lyapunov argument).

Method (independent code path: this module uses only ``terms.py`` and ``intervals.py``;
it does not import the LP search nor ``controllers.py``):

1. The vector field is written here, in monomial form, with exact rational coefficients
   (gains and delta are floats, taken as the exact binary numbers they are):
   DIC  de1 = e2, de2 = -k1 [e1]^(1/3) - k2 [e2]^(1/2) + e3, de3 = -k3 s + df/dt, s = sign(e1);
   3-STA de1 = psi - k2 [e1]^(2/3), dpsi = -k1 [psi]^(1/2) + e3 + (2/3) k2 |e1|^(-1/3) de1,
   de3 = -k3 s + df/dt, s = sign(psi).   ([x]^p = sign(x)|x|^p.)
2. V and dV/dt = grad V . f are expanded symbolically into sums of monomials
   c * prod_j |e_j|^(q_j) sign(e_j)^(p_j) * s^(p_s) with exact Fraction coefficients;
   like monomials are merged.  Every monomial with a negative power must have an exactly
   zero coefficient (3-STA: the |e1|^(-1/3) terms), otherwise the proof fails with
   "singular term ... not cancelled".  The cancellation is checked with k2 as its exact binary
   value, so coefficient relations such as w12 = 2 k2 w2 must be formed with Fraction(k2).
   V-dot is affine in df/dt, so the worst case is
   max(P+, P-) with P+- = nominal V-dot +- delta * dV/de3, both regular.
3. In x = (sign(e1)|e1|^(1/3), sign(x2)|x2|^(1/2), e3) every monomial is a polynomial in
   u = |x| with integer powers (other exponents are reported as unsupported).  The cube's
   six faces are boxes in x; boxes never straddle a coordinate plane.  On a box every
   sign(x_j) multiplying a positive power of |x_j| takes the box's side value; a sign of
   zero power (the switching sign s, and sign(x_j)|x_j|^0 from a non-smooth V) takes its
   one-sided value when the box is off the plane x_j = 0 and BOTH values +-1 when the box
   touches it (this covers the Filippov set-valued field and the Clarke gradient, since the
   expression is affine in each such sign).
4. Each polynomial is enclosed on a box by the intersection of its natural interval
   extension and its mean-value form, with outward rounding (see ``intervals.py`` for the
   error bound).  Branch and bound: a box is proven when lower(V) > 0 and upper(max P+-) < 0;
   otherwise its widest side is halved.  The proof fails at once when a box centre, evaluated
   as a degenerate interval, rigorously has V <= 0 or worst-case V-dot >= 0 (that centre is a
   counterexample), when a box narrower than ``min_width`` stays undecided, or when the time
   or box budget is exhausted ("budget exhausted").

Conservatism: interval overestimation, which branch and bound removes; and on a coordinate
plane every combination of the zero-power signs is required.  When grad V is continuous across
the switching surface (C^1 candidates) the two switching-sign values there are just the limits
of the one-sided conditions, so nothing is lost; for a candidate whose gradient itself jumps on
the switching surface the mixed combinations make the test stricter than necessary (sound, but
such candidates may fail to be proven).  What the verdict rests on is stated in ``reason``.

Soundness of the reduction: V-dot is the regular expression above wherever V is differentiable
(all e with e1, x2, e3 != 0 after the exact cancellation); the coordinate planes are crossed
transversally or belong to the Filippov set, where the both-values rule applies; V is
continuous and homogeneous, so V(e(t)) is absolutely continuous along solutions and decreases.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from itertools import product
from typing import Mapping, Sequence

import numpy as np

from ..errors import InputError
from . import intervals as iv
from .terms import COORDINATES, WEIGHTS, Term

CONTROLLERS = ("dic", "3sta")
#: index of the coordinate whose sign switches the integral state (e1 for DIC, psi for 3-STA)
SWITCHING_INDEX = {"dic": 0, "3sta": 1}

ZERO = Fraction(0)


@dataclass
class ProofResult:
    """Outcome of :func:`prove` (fields as in the project's interface contract).

    proven: bool; v_min: proven lower bound of V on the cube; vdot_max: proven upper bound of the
    worst-case V-dot on the cube (both NaN when the proof stopped before bounding);
    margin = min(v_min, -vdot_max) (> 0 iff proven); n_boxes: boxes examined; seconds: wall time;
    reason: what the verdict rests on, or why it failed; failing_box: None or 3 [lo, hi] pairs in
    the controller's coordinates (DIC: e1, e2, e3; 3-STA: e1, psi, e3).
    """

    proven: bool
    v_min: float
    vdot_max: float
    margin: float
    n_boxes: int
    seconds: float
    reason: str
    failing_box: list | None = None


class _NotProvable(Exception):
    """A structural reason why the candidate cannot be proven (becomes ProofResult.reason)."""


# --------------------------------------------------------------------------------------------
# Exact monomial algebra.  A polynomial is a dict key -> Fraction with
# key = (q1, q2, q3, p1, p2, p3, ps): powers q_j of |e_j| (Fractions), parities p_j of sign(e_j)
# and parity ps of the switching sign s.
# --------------------------------------------------------------------------------------------

def _mono(coef, q=(0, 0, 0), p=(0, 0, 0), ps=0) -> dict:
    key = tuple(Fraction(x) for x in q) + tuple(int(x) % 2 for x in p) + (int(ps) % 2,)
    c = Fraction(coef)
    return {key: c} if c != 0 else {}


def _add(*polys) -> dict:
    out: dict = {}
    for poly in polys:
        for key, c in poly.items():
            out[key] = out.get(key, ZERO) + c
    return {k: c for k, c in out.items() if c != 0}


def _scale(poly, c) -> dict:
    c = Fraction(c)
    return {k: v * c for k, v in poly.items()} if c != 0 else {}


def _mul(a, b) -> dict:
    out: dict = {}
    for ka, ca in a.items():
        for kb, cb in b.items():
            key = (ka[0] + kb[0], ka[1] + kb[1], ka[2] + kb[2],
                   (ka[3] + kb[3]) % 2, (ka[4] + kb[4]) % 2, (ka[5] + kb[5]) % 2,
                   (ka[6] + kb[6]) % 2)
            out[key] = out.get(key, ZERO) + ca * cb
    return {k: c for k, c in out.items() if c != 0}


def _diff(poly, j: int, coords) -> dict:
    """Partial derivative with respect to e_j (valid wherever e_j != 0)."""
    out: dict = {}
    for key, c in poly.items():
        q = key[j]
        if q == 0:
            if key[3 + j]:
                raise _NotProvable(f"V is discontinuous: it contains sign({coords[j]}) with power 0")
            continue
        new = list(key)
        new[j] = q - 1
        new[3 + j] = 1 - key[3 + j]
        new = tuple(new)
        out[new] = out.get(new, ZERO) + c * q
    return {k: v for k, v in out.items() if v != 0}


def _label(key, coords) -> str:
    parts = []
    for j, name in enumerate(coords):
        q, p = key[j], key[3 + j]
        if p:
            parts.append(f"sgn({name})")
        if q != 0:
            parts.append(f"|{name}|" if q == 1 else f"|{name}|^({q})")
    if key[6]:
        parts.append("s")
    return "*".join(parts) or "1"


def _exact(x, name: str) -> Fraction:
    if isinstance(x, bool) or not isinstance(x, (int, float, Fraction)):
        raise InputError(f"{name} must be a number, got {x!r}")
    if isinstance(x, float) and not math.isfinite(x):
        raise InputError(f"{name} must be finite, got {x!r}")
    return Fraction(x)


def closed_loop_field(controller: str, gains: Mapping) -> list:
    """The nominal closed-loop error field (df/dt = 0) as 3 exact monomial polynomials.

    Coordinates: DIC (e1, e2, e3), eq. (23); 3-STA (e1, psi, e3), eq. (14) with psi of eq. (11).
    The switching sign s (sign(e1) for DIC, sign(psi) for 3-STA) is the separate factor with
    parity ``ps``; the disturbance enters as + df/dt in the third component (not included).
    """
    k1, k2, k3 = (_exact(gains[k], f"gain {k}") for k in ("k1", "k2", "k3"))
    third = Fraction(1, 3)
    if controller == "dic":
        f1 = _mono(1, (0, 1, 0), (0, 1, 0))
        f2 = _add(_mono(-k1, (third, 0, 0), (1, 0, 0)),
                  _mono(-k2, (0, Fraction(1, 2), 0), (0, 1, 0)),
                  _mono(1, (0, 0, 1), (0, 0, 1)))
    elif controller == "3sta":
        f1 = _add(_mono(1, (0, 1, 0), (0, 1, 0)), _mono(-k2, (2 * third, 0, 0), (1, 0, 0)))
        f2 = _add(_mono(-k1, (0, Fraction(1, 2), 0), (0, 1, 0)),
                  _mono(1, (0, 0, 1), (0, 0, 1)),
                  _mul(_mono(Fraction(2, 3) * k2, (-third, 0, 0)), f1))
    else:
        raise InputError(f"unknown controller '{controller}' for the interval proof: choose dic or 3sta")
    f3 = _mono(-k3, ps=1)
    return [f1, f2, f3]


def lyapunov_polynomial(terms: Sequence[Term], coeffs: Sequence[Fraction]) -> dict:
    """V = sum c_i T_i as an exact monomial polynomial."""
    parts = []
    for t, c in zip(terms, coeffs):
        parts.append(_mono(c, t.powers, tuple(1 if k == "sgn" else 0 for k in t.kinds)))
    return _add(*parts)


def evaluate_point(poly: dict, e: Sequence[float], s: float | None = None) -> float:
    """Float value of a monomial polynomial at e (for tests; s defaults to the switching sign)."""
    total = 0.0
    for key, c in poly.items():
        v = float(c)
        for j in range(3):
            if key[3 + j]:
                v *= math.copysign(1.0, e[j]) if e[j] != 0 else 0.0
            if key[j] != 0:
                v *= abs(e[j]) ** float(key[j])
        if key[6]:
            v *= s
        total += v
    return total


# --------------------------------------------------------------------------------------------
# Derivation of V, nominal V-dot and dV/de3, and their form in x = signed roots.
# --------------------------------------------------------------------------------------------

@dataclass
class _Derived:
    coords: tuple
    sw: int
    V: list        # x-monomials: (A, par, ps, coef)
    nominal: list
    g: list        # dV/de3
    delta: Fraction
    n_cancelled: int
    degree: Fraction


def _to_x(poly: dict, coords, what: str) -> list:
    out = []
    for key, c in poly.items():
        A = []
        for j in range(3):
            a = key[j] * WEIGHTS[j]
            if a.denominator != 1:
                raise _NotProvable(f"{what}: monomial {_label(key, coords)} has a power of |{coords[j]}| "
                                   f"that is not a multiple of 1/{WEIGHTS[j]} (not supported by this prover)")
            A.append(int(a))
        out.append((tuple(A), key[3:6], key[6], c))
    return out


def _derive(controller, gains, delta, terms, coeffs) -> _Derived:
    coords = COORDINATES[controller]
    active = [(t, c) for t, c in zip(terms, coeffs) if c != 0]
    if not active:
        raise _NotProvable("all coefficients are zero")
    degrees = {t.degree for t, _ in active}
    if len(degrees) != 1:
        raise _NotProvable("V is not homogeneous: its terms have degrees "
                           + ", ".join(str(d) for d in sorted(degrees)))
    degree = degrees.pop()
    if degree <= 0:
        raise _NotProvable(f"V has homogeneous degree {degree} <= 0")
    V = lyapunov_polynomial([t for t, _ in active], [c for _, c in active])
    for key in V:
        for j in range(3):
            if key[3 + j] and key[j] == 0:
                raise _NotProvable(f"V is discontinuous: term {_label(key, coords)} has sign({coords[j]}) "
                                   f"with power 0")
    field = closed_loop_field(controller, gains)
    grads = [_diff(V, j, coords) for j in range(3)]
    pieces = [_mul(grads[j], field[j]) for j in range(3)]
    raw = {}
    for piece in pieces:           # count cancellations: keys with negative powers before merging
        for key in piece:
            raw[key] = True
    nominal = _add(*pieces)
    g = grads[2]
    for name, poly in (("V-dot", nominal), ("dV/de3", g)):
        for key, c in poly.items():
            if any(key[j] < 0 for j in range(3)):
                raise _NotProvable(f"singular term {c}*{_label(key, coords)} of {name} not cancelled "
                                   f"(unbounded near {coords[0]} = 0)")
    n_cancelled = sum(1 for key in raw if any(key[j] < 0 for j in range(3)))
    return _Derived(coords, SWITCHING_INDEX[controller], _to_x(V, coords, "V"),
                    _to_x(nominal, coords, "V-dot"), _to_x(g, coords, "dV/de3"),
                    Fraction(delta), n_cancelled, degree)


def _fold(xpoly: list, s, t, sigma, scale=Fraction(1), into=None) -> dict:
    """Fix the signs: dict A -> exact coefficient of prod u_j^A_j (u = |x|)."""
    out = {} if into is None else into
    for A, par, ps, c in xpoly:
        sign = 1
        for j in range(3):
            if par[j]:
                sign *= s[j] if A[j] > 0 else t[j]
        if ps:
            sign *= sigma
        out[A] = out.get(A, ZERO) + c * sign * scale
    return out


class _IntervalPoly:
    """A real polynomial in u in [0, inf)^3 with outward-rounded interval evaluation."""

    def __init__(self, coeffs: dict):
        items = [(A, c) for A, c in coeffs.items() if c != 0]
        self.exact = dict(items)
        self.A = [A for A, _ in items]
        self.c = [iv.fraction_interval(c) for _, c in items]
        self.maxpow = [max((A[j] for A in self.A), default=0) for j in range(3)]
        self._deriv = {}

    def derivative(self, j: int) -> "_IntervalPoly":
        if j not in self._deriv:
            d = {}
            for A, c in self.exact.items():
                if A[j] > 0:
                    B = list(A)
                    B[j] -= 1
                    d[tuple(B)] = d.get(tuple(B), ZERO) + c * A[j]
            self._deriv[j] = _IntervalPoly(d)
        return self._deriv[j]

    def natural(self, lo, hi):
        """Natural interval extension on boxes lo, hi (N x 3, 0 <= lo <= hi)."""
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

    def enclose(self, lo, hi):
        """Natural extension intersected with the mean-value form about the box centre."""
        nat = self.natural(lo, hi)
        if not self.A:
            return nat
        width = hi - lo
        mid = np.clip(lo + 0.5 * width, lo, hi)
        mv = self.natural(mid, mid)
        for j in range(3):
            if not np.any(width[:, j] > 0):
                continue
            dj = self.derivative(j)
            if not dj.A:
                continue
            d = dj.natural(lo, hi)
            w = (iv.down(lo[:, j] - mid[:, j]), iv.up(hi[:, j] - mid[:, j]))
            mv = iv.add(mv, iv.mul(d, w))
        return np.maximum(nat[0], mv[0]), np.minimum(nat[1], mv[1])


class _Evaluator:
    """Bounds of V and of the worst-case V-dot on batches of boxes with fixed side signs."""

    def __init__(self, d: _Derived):
        self.d = d
        self.zero_sign = [any(par[j] and A[j] == 0 for A, par, _, _ in d.nominal + d.g) for j in range(3)]
        self.has_sigma = any(ps for _, _, ps, _ in d.nominal)
        self._cache = {}

    def _poly(self, kind, s, t, sigma, pm=1):
        key = (kind, s, t, sigma, pm)
        if key not in self._cache:
            if kind == "V":
                coeffs = _fold(self.d.V, s, s, 1)
            else:
                coeffs = _fold(self.d.nominal, s, t, sigma)
                _fold(self.d.g, s, t, sigma, scale=pm * self.d.delta, into=coeffs)
            self._cache[key] = _IntervalPoly(coeffs)
        return self._cache[key]

    def combos(self, s, touch):
        """All (t, sigma) sign assignments a box with side signs s and contact flags must satisfy."""
        opts = [((-1, 1) if (touch[j] and self.zero_sign[j]) else (s[j],)) for j in range(3)]
        sw = self.d.sw
        sig = (-1, 1) if (touch[sw] and self.has_sigma) else (s[sw],)
        return [(t, sg) for t in product(*opts) for sg in sig]

    def bounds(self, lo, hi, signs):
        """(lower bound of V, upper bound of worst V-dot) for boxes in u with side signs (N x 3)."""
        n = lo.shape[0]
        vlo = np.empty(n)
        wup = np.empty(n)
        touch = lo == 0.0
        code = ((signs > 0).astype(np.int64) * np.array([1, 2, 4])).sum(1) \
            + (touch.astype(np.int64) * np.array([8, 16, 32])).sum(1)
        for c in np.unique(code):
            idx = np.nonzero(code == c)[0]
            s = tuple(int(x) for x in signs[idx[0]])
            tch = tuple(bool(x) for x in touch[idx[0]])
            l, h = lo[idx], hi[idx]
            vlo[idx] = self._poly("V", s, s, 1).enclose(l, h)[0]
            best = np.full(idx.size, -np.inf)
            for t, sg in self.combos(s, tch):
                for pm in (1, -1):
                    best = np.maximum(best, self._poly("W", s, t, sg, pm).enclose(l, h)[1])
            wup[idx] = best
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
            a, b = lo[idx], hi[idx]
            bound = lambda poly: getattr(poly, form)(a, b)  # noqa: E731
            vhi[idx] = bound(self._poly("V", s, s, 1))[1]
            sg = s[self.d.sw]
            wlo[idx] = np.maximum(bound(self._poly("W", s, s, sg, 1))[0], bound(self._poly("W", s, s, sg, -1))[0])
        return vhi, wlo

    def point_values(self, x, signs):
        """Rigorous (upper bound of V, lower bound of worst V-dot) at points x in u (N x 3), off the planes."""
        return self.side_bounds(x, x, signs, "natural")


# --------------------------------------------------------------------------------------------
# Branch and bound.
# --------------------------------------------------------------------------------------------

def _initial_boxes(half: bool = False, section=(1.0, 1.0, 1.0)):
    """The six faces of the section box, each split into its 4 sign orthants: u boxes and side signs.

    ``section = (a, b, c)`` gives the box max(|x1|/a, |x2|/b, |x3|/c) = 1 in x.  In x the dilation of
    the homogeneous system is x -> t x, so every such box meets every dilation orbit exactly once:
    any positive (a, b, c) is a valid section and a proof on it covers the whole state space.

    Face k (|x_k| = 1) with its two signs and the 4 orthants of the other two coordinates gives
    3 * 8 = 24 boxes.  With ``half`` only the faces x_k = +1 are kept (12 boxes): enough when
    V(-e) = V(e), because the fields are odd, so the worst-case V-dot is even as well.
    """
    lo, hi, sg = [], [], []
    for k in range(3):
        for signs in product((1, -1), repeat=3):
            if half and signs[k] < 0:
                continue
            l = [0.0, 0.0, 0.0]
            h = [float(v) for v in section]
            l[k] = h[k]
            lo.append(l)
            hi.append(h)
            sg.append(signs)
    return np.array(lo), np.array(hi), np.array(sg, dtype=np.int64)


def _is_even(terms, coeffs) -> bool:
    """True when every active term is even under e -> -e (an even number of signed factors)."""
    return all(sum(1 for p, k in zip(t.powers, t.kinds) if k == "sgn" and p > 0) % 2 == 0
               for t, c in zip(terms, coeffs) if c != 0)


def _to_e_box(lo, hi, signs) -> list:
    box = []
    for j in range(3):
        r = WEIGHTS[j]
        a, b = float(lo[j]) ** r, float(hi[j]) ** r
        box.append([a, b] if signs[j] > 0 else [-b, -a])
    return box


def _validate(controller, gains, delta, terms, coeffs):
    if controller not in CONTROLLERS:
        raise InputError(f"unknown controller '{controller}' for the interval proof: choose dic or 3sta")
    if not isinstance(gains, Mapping) or set(gains) != {"k1", "k2", "k3"}:
        raise InputError(f"gains must have exactly the keys k1, k2, k3, got {sorted(gains) if isinstance(gains, Mapping) else gains!r}")
    for k in ("k1", "k2", "k3"):
        if _exact(gains[k], f"gain {k}") <= 0:
            raise InputError(f"gain {k} must be positive, got {gains[k]!r}")
    if _exact(delta, "delta") <= 0:
        raise InputError(f"delta must be positive, got {delta!r}")
    if len(terms) != len(coeffs) or not terms:
        raise InputError(f"need one coefficient per term (got {len(terms)} terms, {len(coeffs)} coefficients)")
    for i, t in enumerate(terms):
        if not isinstance(t, Term):
            raise InputError(f"term {i + 1} is not a Term")
    out = []
    for i, c in enumerate(coeffs):
        if isinstance(c, bool) or not isinstance(c, (int, Fraction, float)):
            raise InputError(f"coefficient {i + 1} must be an exact rational, got {c!r}")
        out.append(_exact(c, f"coefficient {i + 1}"))
    return out


def section(delta: float) -> tuple:
    """The section box of the proof for ``delta``: x half-widths (Delta^(1/3), Delta^(1/2), Delta).

    It is the image of the homogeneous unit cube of the problem normalised to Delta = 1 (e = Delta z),
    where the search balances V, so proven margins do not shrink with Delta.  The floats are whatever
    they round to: any positive half-widths give a valid section (see :func:`_initial_boxes`).
    """
    d = float(delta)
    return (d ** (1.0 / 3.0), d ** 0.5, d)


def prove(controller: str, gains: Mapping, delta: float, terms: Sequence[Term], coeffs: Sequence,
          time_limit: float = 30.0, max_boxes: int = 3_000_000, min_width: float = 1e-9,
          batch: int = 20000) -> ProofResult:
    """Prove V > 0 and worst-case V-dot < 0 on the Delta-scaled homogeneous section (:func:`section`).

    controller: "dic" | "3sta"; gains: {"k1","k2","k3"} floats (exact binary values); delta: bound on
    |df/dt| (rad/s^3); terms/coeffs: V = sum coeffs[i] * terms[i], coeffs exact (Fraction or int; floats
    are taken as their exact binary value).  time_limit in seconds, max_boxes boxes examined,
    min_width: smallest box side (in x) that may still be split.  Bad input raises InputError.
    """
    t0 = time.perf_counter()
    coeffs = _validate(controller, gains, delta, terms, coeffs)
    nan = float("nan")

    def result(proven, v, w, n, reason, box=None):
        margin = min(v, -w) if not (math.isnan(v) or math.isnan(w)) else -math.inf
        return ProofResult(bool(proven), float(v), float(w), float(margin), int(n),
                           time.perf_counter() - t0, reason, box)

    try:
        d = _derive(controller, gains, delta, list(terms), coeffs)
    except _NotProvable as exc:
        return result(False, nan, nan, 0, f"not provable: {exc}")
    ev = _Evaluator(d)
    even = _is_even(terms, coeffs)
    sec = section(delta)
    min_width = min_width * min(sec)
    lo, hi, sg = _initial_boxes(half=even, section=sec)
    stack = [(lo, hi, sg)]
    v_min, w_max, n_boxes = math.inf, -math.inf, 0
    while stack:
        lo, hi, sg = stack.pop()
        if lo.shape[0] > batch:
            stack.append((lo[batch:], hi[batch:], sg[batch:]))
            lo, hi, sg = lo[:batch], hi[:batch], sg[:batch]
        vlo, wup = ev.bounds(lo, hi, sg)
        n_boxes += lo.shape[0]
        ok = (vlo > 0) & (wup < 0)
        if ok.any():
            v_min = min(v_min, float(vlo[ok].min()))
            w_max = max(w_max, float(wup[ok].max()))
        bad = np.nonzero(~ok)[0]
        if bad.size == 0:
            continue
        lo, hi, sg, vlo, wup = lo[bad], hi[bad], sg[bad], vlo[bad], wup[bad]
        v_all, w_all = min(v_min, float(vlo.min())), max(w_max, float(wup.max()))
        mid = np.clip(lo + 0.5 * (hi - lo), lo, hi)
        vhi_c, wlo_c = ev.point_values(mid, sg)
        viol = np.nonzero((vhi_c <= 0) | (wlo_c >= 0))[0]
        if viol.size:
            i = viol[np.argmax(wlo_c[viol])]
            e = [b[0] for b in _to_e_box(mid[i], mid[i], sg[i])]
            what = "V <= 0" if vhi_c[i] <= 0 else f"worst-case V-dot >= {wlo_c[i]:.6g}"
            pt = ", ".join(f"{n} = {x:.6g}" for n, x in zip(d.coords, e))
            return result(False, v_all, w_all, n_boxes,
                          f"candidate fails: {what} at {pt} on the cube (rigorous point evaluation; "
                          f"a property of these coefficients, not a verdict on the gains)",
                          _to_e_box(lo[i], hi[i], sg[i]))
        width = hi - lo
        j = np.argmax(width, axis=1)
        rows = np.arange(lo.shape[0])
        wj = width[rows, j]
        if np.any(wj < min_width):
            i = int(np.argmin(wj))
            return result(False, v_all, w_all, n_boxes,
                          f"undecided at resolution {min_width:g}: bounds not strict on a box of width {wj[i]:.3g}",
                          _to_e_box(lo[i], hi[i], sg[i]))
        if n_boxes >= max_boxes or time.perf_counter() - t0 > time_limit:
            i = int(np.argmax(wup))
            pending = sum(s[0].shape[0] for s in stack) + lo.shape[0]
            return result(False, v_all, w_all, n_boxes,
                          f"budget exhausted ({n_boxes} boxes, {time.perf_counter() - t0:.1f} s, "
                          f"{pending} boxes undecided); not proven", _to_e_box(lo[i], hi[i], sg[i]))
        cut = lo[rows, j] + 0.5 * wj
        hi_a = hi.copy()
        hi_a[rows, j] = cut
        lo_b = lo.copy()
        lo_b[rows, j] = cut
        stack.append((np.concatenate([lo, lo_b]), np.concatenate([hi_a, hi]), np.concatenate([sg, sg])))
    sing = (f"; {d.n_cancelled} singular monomial(s) |e1|^(-1/3)... cancelled exactly"
            if d.n_cancelled else "")
    box = "the homogeneous section box with x half-widths " + ", ".join(f"{v:.6g}" for v in sec)
    faces = (f"the faces x_k = +a_k of {box} (the faces x_k = -a_k follow from the "
             "symmetry V(-e) = V(e), f(-e) = -f(e))" if even else f"the six faces of {box}")
    reason = (f"proven by interval branch and bound (float64, outward rounding) on {n_boxes} boxes "
              f"covering {faces}: V >= {v_min:.6g} and worst-case "
              f"V-dot (|df/dt| <= {float(delta):g}) <= {w_max:.6g}; both sign values on the switching "
              f"surface{sing}; V homogeneous of degree {d.degree}")
    return result(True, v_min, w_max, n_boxes, reason)


def enclose_boxes(controller, gains, delta, terms, coeffs, x_lo, x_hi):
    """Rigorous enclosures on boxes given in signed x = (sign(e1)|e1|^(1/3), sign(x2)|x2|^(1/2), e3).

    x_lo, x_hi: arrays (N, 3); no box may contain a point with x_j = 0 in its interior
    (each side is on one side of every coordinate plane).  Returns (v_lo, v_hi, w_lo, w_hi):
    bounds of V and of the worst-case V-dot over |df/dt| <= delta, valid for every point of the
    box that is off the coordinate planes (for boxes touching a plane, w_hi covers both sign
    values there; w_lo is then only the bound for the box's side values).  For tests and
    diagnostics; raises ValueError for structurally unprovable candidates.
    """
    coeffs = _validate(controller, gains, delta, terms, coeffs)
    try:
        d = _derive(controller, gains, delta, list(terms), coeffs)
    except _NotProvable as exc:
        raise ValueError(str(exc)) from None
    x_lo = np.asarray(x_lo, float)
    x_hi = np.asarray(x_hi, float)
    if np.any((x_lo < 0) & (x_hi > 0)):
        raise ValueError("a box straddles a coordinate plane")
    signs = np.where(x_hi > 0, 1, -1).astype(np.int64)
    lo = np.where(signs > 0, x_lo, -x_hi)
    hi = np.where(signs > 0, x_hi, -x_lo)
    ev = _Evaluator(d)
    vlo, wup = ev.bounds(lo, hi, signs)
    vhi, wlo = ev.side_bounds(lo, hi, signs, "enclose")
    return vlo, vhi, wlo, wup

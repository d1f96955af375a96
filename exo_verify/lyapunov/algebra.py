"""Exact algebra of signed-power monomials: the one algebra of V and V-dot.

A :class:`Poly` is a finite sum of monomials

    c * prod_j |x_j|^(q_j) * sign(x_j)^(p_j)

over a fixed tuple of coordinate names, with exact rational coefficients c (``Fraction``),
exact rational powers q_j (possibly negative: 3-STA's |e1|^(-1/3)) and parities p_j in {0, 1}.
``x^n`` for an integer n is the monomial with q = n and p = n mod 2; a sign alone is q = 0,
p = 1.  Key of a monomial: ``(q_0, ..., q_{n-1}, p_0, ..., p_{n-1})``.

This module is used by the error systems (:mod:`.closed_loop`, the closed loops (14) and (23)
as exact monomials), by the singular-term constraints of the LP search and by the interval
prover.  Its operations are exact: sums, products, rational scaling, partial derivatives
(valid off the plane x_j = 0), the signed power spow(y, r) = sign(y)|y|^r of a single
monomial, and composition with polynomial substitutions (:meth:`Poly.compose`).

Python numbers act as constants (floats by their exact binary value), so the control laws of
:mod:`exo_verify.controllers`, written with ``+``, ``*`` and ``spow``, evaluate on ``Poly``
arguments exactly as they do on CasADi symbols.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Dict, Sequence, Tuple

Key = Tuple
ZERO = Fraction(0)


def _fraction(x) -> Fraction:
    if isinstance(x, Fraction):
        return x
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"not an exact number: {x!r}")
    if isinstance(x, float) and not math.isfinite(x):
        raise ValueError(f"not a finite number: {x!r}")
    return Fraction(x)


def _exact_root(c: Fraction, r: Fraction) -> Fraction:
    """c^r for c > 0 when it is rational (else ValueError)."""
    if r.denominator == 1:
        return c ** int(r)
    out = []
    for n in (c.numerator, c.denominator):
        root = round(n ** (1.0 / r.denominator))
        for cand in (root - 1, root, root + 1):
            if cand >= 0 and cand ** r.denominator == n:
                out.append(cand)
                break
        else:
            raise ValueError(f"{c}^({r}) is not rational")
    return Fraction(out[0], out[1]) ** r.numerator


class Poly:
    """Exact sum of signed-power monomials over the coordinates ``names`` (see the module docstring)."""

    __slots__ = ("names", "terms")

    def __init__(self, names: Sequence[str], terms: Dict[Key, Fraction] | None = None):
        self.names = tuple(names)
        self.terms = {k: c for k, c in (terms or {}).items() if c != 0}

    # construction ------------------------------------------------------------------------
    @classmethod
    def constant(cls, names, c) -> "Poly":
        n = len(names)
        return cls(names, {(ZERO,) * n + (0,) * n: _fraction(c)})

    @classmethod
    def monomial(cls, names, c=1, q=None, p=None) -> "Poly":
        """``c * prod |x_j|^q_j sign(x_j)^p_j`` (q, p default to zeros)."""
        n = len(names)
        q = tuple(Fraction(v) for v in (q or (0,) * n))
        p = tuple(int(v) % 2 for v in (p or (0,) * n))
        return cls(names, {q + p: _fraction(c)})

    @classmethod
    def variable(cls, names, name: str) -> "Poly":
        """The coordinate ``name`` itself (q = 1, p = 1)."""
        j = tuple(names).index(name)
        one = [0] * len(names)
        one[j] = 1
        return cls.monomial(names, 1, one, one)

    @property
    def n(self) -> int:
        return len(self.names)

    def _lift(self, other) -> "Poly":
        if isinstance(other, Poly):
            if other.names != self.names:
                raise ValueError(f"coordinates differ: {self.names} and {other.names}")
            return other
        return Poly.constant(self.names, other)

    # arithmetic --------------------------------------------------------------------------
    def __add__(self, other) -> "Poly":
        other = self._lift(other)
        out = dict(self.terms)
        for k, c in other.terms.items():
            out[k] = out.get(k, ZERO) + c
        return Poly(self.names, out)

    __radd__ = __add__

    def __neg__(self) -> "Poly":
        return Poly(self.names, {k: -c for k, c in self.terms.items()})

    def __sub__(self, other) -> "Poly":
        return self + (-self._lift(other))

    def __rsub__(self, other) -> "Poly":
        return self._lift(other) - self

    def __mul__(self, other) -> "Poly":
        if not isinstance(other, Poly):
            c = _fraction(other)
            return Poly(self.names, {k: v * c for k, v in self.terms.items()})
        other = self._lift(other)
        n = self.n
        out: Dict[Key, Fraction] = {}
        for ka, ca in self.terms.items():
            for kb, cb in other.terms.items():
                key = tuple(ka[j] + kb[j] for j in range(n)) + tuple((ka[n + j] + kb[n + j]) % 2 for j in range(n))
                out[key] = out.get(key, ZERO) + ca * cb
        return Poly(self.names, out)

    __rmul__ = __mul__

    def __truediv__(self, other) -> "Poly":
        if isinstance(other, Poly):
            c = other.as_constant()
            if c is None:
                raise ValueError("division by a non-constant Poly")
            other = c
        return self * (1 / _fraction(other))

    def __pow__(self, r) -> "Poly":
        """Integer power of a Poly, or |y|^r of a single monomial (``fabs(y) ** r`` in the laws)."""
        r = Fraction(r)
        if r.denominator == 1 and r >= 0:
            out = Poly.constant(self.names, 1)
            for _ in range(int(r)):
                out = out * self
            return out
        return self.abs_power(r)

    # queries -----------------------------------------------------------------------------
    def as_constant(self):
        """The constant value when the Poly has no non-constant monomial, else None."""
        n = self.n
        if not self.terms:
            return ZERO
        if len(self.terms) == 1:
            (k, c), = self.terms.items()
            if all(q == 0 for q in k[:n]) and all(p == 0 for p in k[n:]):
                return c
        return None

    def single(self):
        """(c, key) of a single-monomial Poly (ValueError otherwise)."""
        if len(self.terms) != 1:
            raise ValueError(f"expected a single monomial, got {len(self.terms)} terms")
        (k, c), = self.terms.items()
        return c, k

    def select(self, j: int, power) -> "Poly":
        """The part whose power of coordinate j equals ``power`` (e.g. the d^0 and d^1 parts)."""
        power = Fraction(power)
        return Poly(self.names, {k: c for k, c in self.terms.items() if k[j] == power})

    def drop(self, j: int) -> "Poly":
        """The same monomials with coordinate j's factor removed (after :meth:`select`)."""
        n = self.n
        out: Dict[Key, Fraction] = {}
        for k, c in self.terms.items():
            key = list(k)
            key[j], key[n + j] = ZERO, 0
            key = tuple(key)
            out[key] = out.get(key, ZERO) + c
        return Poly(self.names, out)

    def at(self, j: int, value) -> "Poly":
        """Coordinate j fixed to the exact number ``value``: each factor |x_j|^q sign(x_j)^p (q a
        non-negative integer) is evaluated exactly; monomials are merged in first-seen order."""
        n = self.n
        v = _fraction(value)
        out: Dict[Key, Fraction] = {}
        for k, c in self.terms.items():
            q, p = k[j], k[n + j]
            if q < 0 or q.denominator != 1:
                raise ValueError(f"cannot evaluate |x|^({q}) exactly")
            if p and q == 0 and v == 0:
                raise ValueError("sign(0) is undefined")
            factor = abs(v) ** int(q) * (-1 if (p and v < 0) else 1)
            key = list(k)
            key[j], key[n + j] = ZERO, 0
            key = tuple(key)
            out[key] = out.get(key, ZERO) + c * factor
        return Poly(self.names, out)

    def label(self, key: Key) -> str:
        """Readable form of one monomial key, e.g. ``sgn(e1)*|e1|^(1/3)``."""
        n = self.n
        parts = []
        for j, name in enumerate(self.names):
            q, p = key[j], key[n + j]
            if p:
                parts.append(f"sgn({name})")
            if q != 0:
                parts.append(f"|{name}|" if q == 1 else f"|{name}|^({q})")
        return "*".join(parts) or "1"

    def __repr__(self) -> str:
        if not self.terms:
            return "0"
        return " + ".join(f"{c}*{self.label(k)}" for k, c in sorted(self.terms.items(), key=str))

    def __eq__(self, other) -> bool:
        return isinstance(other, Poly) and other.names == self.names and other.terms == self.terms

    __hash__ = None

    # calculus and signed powers ----------------------------------------------------------
    def diff(self, j: int) -> "Poly":
        """Partial derivative with respect to coordinate j, valid wherever x_j != 0.

        d/dx |x|^q sign(x)^p = q |x|^(q-1) sign(x)^(p+1); a sign of power 0 has derivative 0
        off the plane (the caller decides whether a jump across x_j = 0 is admissible).
        """
        n = self.n
        out: Dict[Key, Fraction] = {}
        for k, c in self.terms.items():
            q = k[j]
            if q == 0:
                continue
            key = list(k)
            key[j] = q - 1
            key[n + j] = 1 - k[n + j]
            key = tuple(key)
            out[key] = out.get(key, ZERO) + c * q
        return Poly(self.names, out)

    def spow(self, r) -> "Poly":
        """sign(y)|y|^r of a single monomial y = c m (r = 0: sign(y)); c^r must be rational."""
        r = Fraction(r)
        c, k = self.single()
        n = self.n
        sign_c = 1 if c > 0 else -1
        mag = _exact_root(abs(c), r) if r != 0 else Fraction(1)
        return Poly(self.names, {tuple(q * r for q in k[:n]) + k[n:]: sign_c * mag})

    def abs_power(self, r) -> "Poly":
        """|y|^r of a single monomial y (``fabs(y) ** r``)."""
        r = Fraction(r)
        c, k = self.single()
        n = self.n
        return Poly(self.names, {tuple(q * r for q in k[:n]) + (0,) * n: _exact_root(abs(c), r)})

    def sign(self) -> "Poly":
        """sign(y) of a single monomial y."""
        return self.spow(0)

    def fabs(self) -> "Poly":
        return self.abs_power(1)

    def compose(self, subs: Sequence["Poly"]) -> "Poly":
        """Substitute coordinate j by ``subs[j]`` (Polys over one common coordinate tuple).

        A factor |x_j|^q sign(x_j)^p becomes |y|^q sign(y)^p: exact for a single-monomial y,
        and for a sum y only when the factor is a plain integer power x_j^q (p = q mod 2).
        """
        n = self.n
        names = subs[0].names
        out = Poly(names)
        for k, c in self.terms.items():
            term = Poly.constant(names, c)
            for j in range(n):
                q, p = k[j], k[n + j]
                if q == 0 and p == 0:
                    continue
                y = subs[j]
                if q.denominator == 1 and q >= 0 and p == int(q) % 2:
                    term = term * (y ** int(q))
                elif len(y.terms) == 1:
                    factor = y.abs_power(q) if q != 0 else Poly.constant(names, 1)
                    term = term * (factor * y.sign() if p else factor)
                else:
                    raise ValueError(f"cannot substitute a sum into {self.label(k)}")
            out = out + term
        return out

    def evaluate(self, values: Sequence[float]) -> float:
        """Float value at a point (no coordinate with a negative power may be zero)."""
        n = self.n
        total = 0.0
        for k, c in self.terms.items():
            v = float(c)
            for j in range(n):
                x = values[j]
                if k[n + j]:
                    v *= math.copysign(1.0, x) if x != 0 else 0.0
                if k[j] != 0:
                    v *= abs(x) ** float(k[j])
            total += v
        return total


def poly_sum(polys: Sequence[Poly], names: Sequence[str]) -> Poly:
    """Sum of many Polys, merged in first-seen order of their monomials, zeros dropped once at the end."""
    out: Dict[Key, Fraction] = {}
    for poly in polys:
        for k, c in poly.terms.items():
            out[k] = out.get(k, ZERO) + c
    return Poly(names, out)


def is_poly(x) -> bool:
    """True for a :class:`Poly` (the exact algebra), False for CasADi expressions and numbers."""
    return isinstance(x, Poly)

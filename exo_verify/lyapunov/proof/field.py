"""What the interval proof bounds: V, the nominal V-dot and dV/de3 as polynomials in signed roots.

:func:`derive` takes the exact V-dot of :mod:`exo_verify.lyapunov.vdot` (V-dot derived from the
control laws through :mod:`exo_verify.lyapunov.closed_loop`, gains and coefficients exact) and
checks what the proof needs:

* V is homogeneous of one degree m > 0 and continuous (no sign of power 0 in V);
* every monomial of V-dot or dV/de3 with a negative power (3-STA's |e1|^(-1/3)) has an exactly
  zero coefficient after merging, else the candidate is not provable ("singular term ... not
  cancelled");
* in x = (sign(e1)|e1|^(1/3), sign(x2)|x2|^(1/2), e3) every monomial is a polynomial in u = |x|
  with integer powers (a power of |x_j| times weight j must be an integer).

V-dot is affine in d = df/dt, so the worst case over |d| <= Delta is
max(P+, P-) with P+- = nominal V-dot +- Delta dV/de3 (its d^1 part); both are regular.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

from ..algebra import poly_sum
from ..closed_loop import RATE, SIGN, SWITCHING_INDEX, exact_field, exact_names
from ..terms import COORDINATES, WEIGHTS, Term
from ..vdot import lyapunov_poly, singular_keys, vdot_pieces


class NotProvable(Exception):
    """A structural reason why the candidate cannot be proven (becomes ProofResult.reason)."""


@dataclass
class Derived:
    """V, nominal V-dot and dV/de3 in x-monomials ``(A, parities (3), switching parity, coefficient)``."""

    coords: tuple
    sw: int
    V: list
    nominal: list
    g: list
    delta: Fraction
    n_cancelled: int
    degree: Fraction


def monomial_label(key, names) -> str:
    """Readable monomial: the three coordinates, then ``s`` for the switching sign."""
    n = len(names)
    parts = []
    for j in range(3):
        q, p = key[j], key[n + j]
        if p:
            parts.append(f"sgn({names[j]})")
        if q != 0:
            parts.append(f"|{names[j]}|" if q == 1 else f"|{names[j]}|^({q})")
    if key[n + names.index(SIGN)]:
        parts.append("s")
    return "*".join(parts) or "1"


def to_x(poly, what: str) -> list:
    """The monomials of ``poly`` as ``(A, parities (3), switching parity, coefficient)`` in signed roots
    (NotProvable when a power of |x_j| times its weight is not an integer)."""
    names = poly.names
    n, js = len(names), names.index(SIGN)
    out = []
    for key, c in poly.terms.items():
        A = []
        for j in range(3):
            a = key[j] * WEIGHTS[j]
            if a.denominator != 1:
                raise NotProvable(f"{what}: monomial {monomial_label(key, names)} has a power of |{names[j]}| "
                                  f"that is not a multiple of 1/{WEIGHTS[j]} (not supported by this prover)")
            A.append(int(a))
        out.append((tuple(A), key[n:n + 3], key[n + js], c))
    return out


def check_candidate(terms: Sequence[Term], coeffs: Sequence[Fraction]):
    """(active (term, coefficient) pairs, homogeneous degree m > 0), or NotProvable."""
    active = [(t, c) for t, c in zip(terms, coeffs) if c != 0]
    if not active:
        raise NotProvable("all coefficients are zero")
    degrees = {t.degree for t, _ in active}
    if len(degrees) != 1:
        raise NotProvable("V is not homogeneous: its terms have degrees " + ", ".join(str(d) for d in sorted(degrees)))
    degree = degrees.pop()
    if degree <= 0:
        raise NotProvable(f"V has homogeneous degree {degree} <= 0")
    return active, degree


def derive(controller: str, gains, delta, terms: Sequence[Term], coeffs: Sequence[Fraction]) -> Derived:
    """V, nominal V-dot and dV/de3 of the candidate, checked and written in x (see the module docstring)."""
    coords = COORDINATES[controller]
    active, degree = check_candidate(terms, coeffs)
    names = exact_names(controller)
    n = len(names)
    V = lyapunov_poly([t for t, _ in active], [c for _, c in active], names)
    for key in V.terms:
        for j in range(3):
            if key[n + j] and key[j] == 0:
                raise NotProvable(f"V is discontinuous: term {monomial_label(key, names)} has sign({coords[j]}) "
                                  f"with power 0")
    pieces = vdot_pieces(V, exact_field(controller, gains))
    n_cancelled = len({k for piece in pieces for k in singular_keys(piece)})
    vdot = poly_sum(pieces, names)
    jd = names.index(RATE)
    nominal, g = vdot.select(jd, 0), vdot.select(jd, 1).drop(jd)
    for what, poly in (("V-dot", nominal), ("dV/de3", g)):
        for key in singular_keys(poly):
            raise NotProvable(f"singular term {poly.terms[key]}*{monomial_label(key, names)} of {what} not cancelled "
                              f"(unbounded near {coords[0]} = 0)")
    return Derived(coords, SWITCHING_INDEX[controller], to_x(V, "V"), to_x(nominal, "V-dot"),
                   to_x(g, "dV/de3"), Fraction(delta), n_cancelled, degree)

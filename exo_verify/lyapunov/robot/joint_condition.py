"""The robot-level condition of one joint, as polynomials in signed roots (docs/robot_level.md, 3).

    Phi = max_{b in {b-, b+}} N(b) + D |dV/de3| + alpha |dV/dx2|^((m-1)/(m-2)) + eta |u0|^(m-1)

N(b) is the V-dot of the error system with control coefficient b (the exact field of
:mod:`exo_verify.lyapunov.closed_loop` with the symbol b, then b fixed exactly to each vertex);
dV/de3 is the coefficient of d = df/dt; dV/dx2 and u0 come from the same exact algebra (u0 is the
law's own feedback evaluated on exact monomials).  :func:`derive_joint` checks the structure the
proof needs (those of :func:`exo_verify.lyapunov.proof.field.derive`, and that the singular
|e1|^(-1/3) monomials cancel for every b, i.e. in the b^0 and b^1 parts separately) and writes
every polynomial in x = (sign(e1)|e1|^(1/3), sign(x2)|x2|^(1/2), e3).

With b = 1 the vertex polynomial has exactly the monomials, in exactly the order, of the
per-joint proof's nominal V-dot, so the two proofs agree bit for bit (tested).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

from ...controllers import get_law
from ..algebra import Poly, poly_sum
from ..closed_loop import COEFFICIENT, RATE, SWITCHING_INDEX, exact_field, exact_names, physical_errors
from ..proof.field import NotProvable, check_candidate, monomial_label, to_x
from ..terms import COORDINATES, Term
from ..vdot import lyapunov_poly, singular_keys, vdot_pieces


@dataclass
class JointPolynomials:
    """x-monomial lists ``(A, parities, switching parity, coefficient)`` of one joint's condition."""

    coords: tuple
    sw: int
    degree: Fraction
    b_values: tuple  # the exact vertices of b
    V: list
    nominal: list    # one list per b vertex: V-dot at that b, d = 0
    g: list          # dV/de3
    D: list          # dV/dx2
    u0: list         # the law's continuous feedback
    n_cancelled: int


def _u0_poly(controller: str, gains, names) -> Poly:
    z = [Poly.variable(names, n) for n in names[:3]]
    g = {k: Fraction(float(gains[k])) for k in ("k1", "k2", "k3")}
    e1, e2, _ = physical_errors(controller, z, g)
    return get_law(controller).feedback(e1, e2, g)


def _check_singular(poly: Poly, what: str, coords) -> None:
    for key in singular_keys(poly):
        raise NotProvable(f"singular term {poly.terms[key]}*{monomial_label(key, poly.names)} of {what} not "
                          f"cancelled (unbounded near {coords[0]} = 0)")


def derive_joint(controller: str, gains, terms: Sequence[Term], coeffs: Sequence[Fraction],
                 b_values: Sequence[Fraction]) -> JointPolynomials:
    """The polynomials of :class:`JointPolynomials` for V = sum coeffs[i] terms[i] (exact)."""
    coords = COORDINATES[controller]
    active, degree = check_candidate(terms, coeffs)
    if degree < 3:
        raise NotProvable(f"the robot-level condition needs a homogeneous degree m >= 3, V has {degree}")
    names = exact_names(controller, with_b=True)
    n, jd, jb = len(names), names.index(RATE), names.index(COEFFICIENT)
    V = lyapunov_poly([t for t, _ in active], [c for _, c in active], names)
    for key in V.terms:
        for j in range(3):
            if key[n + j] and key[j] == 0:
                raise NotProvable(f"V is discontinuous: term {monomial_label(key, names)} has sign({coords[j]}) "
                                  f"with power 0")
    pieces = vdot_pieces(V, exact_field(controller, gains, with_b=True))
    n_cancelled = len({k for piece in pieces for k in singular_keys(piece)})
    vdot = poly_sum(pieces, names)
    nominal = vdot.select(jd, 0)
    g = vdot.select(jd, 1).drop(jd)
    _check_singular(nominal.select(jb, 0), "V-dot at b = 0", coords)
    _check_singular(nominal.select(jb, 1), "dV-dot/db", coords)
    _check_singular(g, "dV/de3", coords)
    if any(k[jb] != 0 for k in g.terms):
        raise NotProvable("dV/de3 depends on b: the error system is not of the expected form")
    D = V.diff(1)
    _check_singular(D, "dV/dx2", coords)
    b_values = tuple(Fraction(b) for b in b_values)
    # b is fixed piece by piece, before the pieces are merged: the monomials then come in the order
    # of the per-joint proof's nominal V-dot (its interval sums are rounded in that order)
    per_b = [to_x(poly_sum([p.at(jb, b) for p in pieces], names).select(jd, 0), f"V-dot at b = {b}")
             for b in b_values]
    u0 = _u0_poly(controller, gains, names)
    return JointPolynomials(coords, SWITCHING_INDEX[controller], degree, b_values, to_x(V, "V"), per_b,
                            to_x(g, "dV/de3"), to_x(D, "dV/dx2"), to_x(u0, "u0"), n_cancelled)

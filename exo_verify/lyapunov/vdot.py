"""V and V-dot as exact monomials: the one derivation used by the LP search and the proof.

For a candidate ``V = sum_i c_i T_i`` (terms of :mod:`.terms`) and the exact error field of
:mod:`.closed_loop` (coordinates z1, z2, z3, then the switching sign s and the rate d = df/dt,
optionally the control coefficient b):

    V-dot = sum_j dV/dz_j * z_j'

expanded into monomials with exact rational coefficients.  V-dot is affine in d (and in b):
its d^0 part is the nominal V-dot, its d^1 part is dV/dz3.

* :func:`term_poly`, :func:`lyapunov_poly`: a term / the candidate as a :class:`~.algebra.Poly`;
* :func:`vdot_pieces`, :func:`vdot_poly`: the products dV/dz_j * z_j' and their sum;
* :func:`term_vdots`: V-dot of every term on its own (V-dot is linear in the coefficients),
  which gives the singular-term constraints of the search (:mod:`.search.constraints`);
* :func:`singular_keys`: monomials with a negative power of a coordinate (3-STA's
  |e1|^(-1/3)), unbounded near the switching surface: they must cancel exactly.
"""

from __future__ import annotations

from typing import List, Sequence

from .algebra import Poly, poly_sum
from .closed_loop import exact_field, exact_names
from .terms import Term


def term_poly(term: Term, names: Sequence[str], coefficient=1) -> Poly:
    """``coefficient * T`` over ``names`` (the term's three coordinates come first)."""
    n = len(names)
    q = list(term.powers) + [0] * (n - 3)
    p = [1 if k == "sgn" else 0 for k in term.kinds] + [0] * (n - 3)
    return Poly.monomial(names, coefficient, q, p)


def lyapunov_poly(terms: Sequence[Term], coeffs: Sequence, names: Sequence[str]) -> Poly:
    """V = sum coeffs[i] terms[i] as one exact Poly."""
    return poly_sum([term_poly(t, names, c) for t, c in zip(terms, coeffs)], names)


def vdot_pieces(V: Poly, field: Sequence[Poly]) -> List[Poly]:
    """[dV/dz_j * z_j' for j = 1, 2, 3] (before merging)."""
    return [V.diff(j) * field[j] for j in range(3)]


def vdot_poly(V: Poly, field: Sequence[Poly]) -> Poly:
    """V-dot = sum_j dV/dz_j z_j' (exact, merged)."""
    return poly_sum(vdot_pieces(V, field), V.names)


def term_vdots(controller: str, terms: Sequence[Term], gains) -> List[Poly]:
    """V-dot of each term along the exact field of ``gains`` (one Poly per term)."""
    names = exact_names(controller)
    field = exact_field(controller, gains)
    return [vdot_poly(term_poly(t, names), field) for t in terms]


def singular_keys(poly: Poly) -> list:
    """Monomial keys of ``poly`` with a negative power of one of the three error coordinates."""
    return [k for k in poly.terms if any(k[j] < 0 for j in range(3))]

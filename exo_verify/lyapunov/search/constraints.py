"""Exact linear constraints on the Lyapunov coefficients from the singular monomials of V-dot.

V-dot of ``V = sum_i w_i T_i`` is linear in w (:func:`exo_verify.lyapunov.vdot.term_vdots`, the
same exact algebra the proof uses).  For 3-STA some monomials carry |e1|^(-1/3): they are
unbounded near e1 = 0 on the compact homogeneous set, so sampling cannot control them, and the
interval proof needs them gone.  Each such monomial gives the exact equality row . w = 0; the
search then works in the exact null space of these rows (:func:`nullspace`).  DIC has none.
"""

from __future__ import annotations

from fractions import Fraction as Fr
from typing import List

from ..vdot import singular_keys, term_vdots

#: controllers whose exact error field is affine in (k1, k2, k3) jointly (docs/map.md)
AFFINE_IN_GAINS = ("dic",)

_NONE_SINGULAR: dict = {}


def never_singular(controller: str, terms) -> bool:
    """True when no term's V-dot has a singular monomial at any gains.

    For a field affine in the gains, V-dot(k) = P0 + k1 (P1 - P0) + k2 (P2 - P0) + k3 (P3 - P0)
    with P0 the V-dot at k = 0 and P1..P3 at the unit gains, monomial by monomial (exact).  A
    monomial with a non-zero coefficient at some k has one in P0..P3; so if none of those four has a
    singular monomial, no k has.  Computed once per (controller, terms)."""
    if controller not in AFFINE_IN_GAINS:
        return False
    key = (controller, tuple(terms))
    if key not in _NONE_SINGULAR:
        units = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
        _NONE_SINGULAR[key] = not any(singular_keys(p) for u in units
                                      for p in term_vdots(controller, terms, dict(zip(("k1", "k2", "k3"), u))))
    return _NONE_SINGULAR[key]


def singular_constraints(controller: str, terms, gains):
    """(rows, keys): for every singular monomial of V-dot, its coefficient per term (exact rows,
    ``row . w == 0`` is required) and the monomial's key."""
    if never_singular(controller, terms):
        return [], []
    vdots = term_vdots(controller, terms, gains)
    keys: list = []
    for poly in vdots:
        keys += [k for k in singular_keys(poly) if k not in keys]
    rows = [[poly.terms.get(k, Fr(0)) for poly in vdots] for k in keys]
    return rows, keys


def nullspace(rows, n: int) -> List[List[Fr]]:
    """Exact basis (list of n-vectors) of {w : row . w = 0 for every row} (Gauss-Jordan)."""
    m = [list(r) for r in rows]
    pivots, r = [], 0
    for c in range(n):
        piv = next((i for i in range(r, len(m)) if m[i][c] != 0), None)
        if piv is None:
            continue
        m[r], m[piv] = m[piv], m[r]
        inv = 1 / m[r][c]
        m[r] = [v * inv for v in m[r]]
        for i in range(len(m)):
            if i != r and m[i][c] != 0:
                f = m[i][c]
                m[i] = [a - f * b for a, b in zip(m[i], m[r])]
        pivots.append(c)
        r += 1
        if r == len(m):
            break
    free = [c for c in range(n) if c not in pivots]
    basis = []
    for fcol in free:
        v = [Fr(0)] * n
        v[fcol] = Fr(1)
        for i, pc in enumerate(pivots):
            v[pc] = -m[i][fcol]
        basis.append(v)
    return basis


def satisfied(rows, coeffs) -> bool:
    """True when every row vanishes exactly on the (exact) coefficients."""
    return all(sum((r[i] * coeffs[i] for i in range(len(coeffs))), Fr(0)) == 0 for r in rows)

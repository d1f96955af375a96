"""Exact monomial expansion of V-dot, for the structural (singular-term) constraints.

V-dot of ``V = sum_i w_i T_i`` is a sum of monomials
``c(w) * [z1]^q1 [z2]^q2 [z3]^q3 * s^a * d^b`` with exact rational powers q, kinds as in
:mod:`.terms`, and coefficients c linear in w with exact rational values (the gains are
taken as exact binary floats).  For 3-STA some monomials carry ``|e1|^(-1/3)``: they are
unbounded near e1 = 0 on the compact homogeneous set, so sampling cannot control them.
:func:`singular_constraints` returns them as exact linear constraints on w:

* every singular monomial must have coefficient exactly 0 (default: the interval proof of
  :mod:`.interval_proof` bounds V-dot on boxes and needs the singular part gone);
* optionally (``allow_sign=True``) a singular monomial whose remaining factors are all
  non-negative (abs kinds, no s, no d) may keep a coefficient <= 0 (it only helps).

Both are sufficient conditions.  The field monomials written here are checked against the
CasADi field built from :mod:`exo_verify.controllers` in ``tests/test_lyapunov_monomials.py``.
"""

from __future__ import annotations

from collections import defaultdict
from fractions import Fraction as Fr
from typing import Dict, List, Tuple

_A, _S = "abs", "sgn"

# a monomial key: ((q1, kind1), (q2, kind2), (q3, kind3), s_power, d_power)
Key = Tuple


def _mul_factor(f, g):
    (p, k), (q, l) = f, g
    return (p + q, _A if k == l else _S)


def _mul(key_a: Key, key_b: Key) -> Key:
    fa, fb = key_a[:3], key_b[:3]
    return tuple(_mul_factor(fa[j], fb[j]) for j in range(3)) + (key_a[3] + key_b[3], key_a[4] + key_b[4])


def _mono(q1=0, k1=_A, q2=0, k2=_A, q3=0, k3=_A, s=0, d=0) -> Key:
    return ((Fr(q1), k1), (Fr(q2), k2), (Fr(q3), k3), s, d)


def field_monomials(controller: str, gains: Dict[str, Fr]) -> List[Dict[Key, Fr]]:
    """Each component of the error field as {monomial: exact coefficient}."""
    k1, k2, k3 = (Fr(gains[n]) for n in ("k1", "k2", "k3"))
    if controller == "dic":
        return [{_mono(q2=1, k2=_S): Fr(1)},
                {_mono(q1=Fr(1, 3), k1=_S): -k1, _mono(q2=Fr(1, 2), k2=_S): -k2, _mono(q3=1, k3=_S): Fr(1)},
                {_mono(s=1): -k3, _mono(d=1): Fr(1)}]
    if controller == "3sta":
        return [{_mono(q2=1, k2=_S): Fr(1), _mono(q1=Fr(2, 3), k1=_S): -k2},
                {_mono(q2=Fr(1, 2), k2=_S): -k1, _mono(q3=1, k3=_S): Fr(1),
                 _mono(q1=Fr(-1, 3), k1=_A, q2=1, k2=_S): Fr(2, 3) * k2,
                 _mono(q1=Fr(1, 3), k1=_S): -Fr(2, 3) * k2 * k2},
                {_mono(s=1): -k3, _mono(d=1): Fr(1)}]
    raise ValueError(f"no error field for controller {controller!r}")


def _partial(term, j) -> Tuple[Fr, Key]:
    """d/dz_j of a term: (factor, monomial) or (0, None)."""
    p, k = term.powers[j], term.kinds[j]
    if p == 0:
        return Fr(0), None
    factors = [(term.powers[i], term.kinds[i]) for i in range(3)]
    factors[j] = (p - 1, _S if k == _A else _A)
    return p, tuple(factors) + (0, 0)


def vdot_monomials(controller: str, terms, gains) -> Dict[Key, Dict[int, Fr]]:
    """V-dot as {monomial: {term index: exact coefficient}} (linear in w)."""
    field = field_monomials(controller, gains)
    out: Dict[Key, Dict[int, Fr]] = defaultdict(lambda: defaultdict(Fr))
    for i, term in enumerate(terms):
        for j in range(3):
            c, key = _partial(term, j)
            if c == 0:
                continue
            for fkey, fc in field[j].items():
                out[_mul(key, fkey)][i] += c * fc
    return {k: {i: c for i, c in v.items() if c != 0} for k, v in out.items() if any(v.values())}


def is_nonnegative(key: Key) -> bool:
    """True when the monomial is >= 0 for every state (all abs kinds, no s or d factor)."""
    return all(kind == _A for _, kind in key[:3]) and key[3] == 0 and key[4] == 0


def singular_constraints(controller: str, terms, gains, allow_sign: bool = False):
    """Exact constraints on w from the singular monomials (negative power of |e1|).

    By default every singular coefficient must vanish exactly (what the interval proof
    requires); ``allow_sign=True`` lets non-negative monomials keep a coefficient <= 0.

    Returns (eq_rows, le_rows, keys_eq, keys_le): lists of rows (list of Fractions, one per
    term) with ``row . w == 0`` resp. ``row . w <= 0``, and the monomials they belong to.
    """
    eq, le, keq, kle = [], [], [], []
    for key, coeffs in vdot_monomials(controller, terms, gains).items():
        if any(q < 0 for q, _ in key[:3]):
            row = [coeffs.get(i, Fr(0)) for i in range(len(terms))]
            if allow_sign and is_nonnegative(key):
                le.append(row)
                kle.append(key)
            else:
                eq.append(row)
                keq.append(key)
    return eq, le, keq, kle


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


def evaluate_monomial(key: Key, z, s: float, d: float) -> float:
    """Numeric value of one monomial at z (floats, no coordinate zero)."""
    val = (s ** key[3]) * (d ** key[4])
    for j in range(3):
        q, kind = key[j]
        x = z[j]
        val *= abs(x) ** float(q) * (1.0 if kind == _A else (1.0 if x > 0 else -1.0))
    return val

"""A candidate family prepared for one gain set: exact structure and fast evaluation.

For fixed gains, V and V-dot are linear in the Lyapunov coefficients w.  The family holds

* the terms of :mod:`exo_verify.lyapunov.candidates`;
* an exact basis of the coefficients for which every singular monomial of V-dot vanishes
  (:mod:`.constraints`): w = basis @ y, y free;
* a compiled CasADi function of the per-term values, nominal rates and d f/dt coefficients at
  sample points (V-dot derived by CasADi from the error system, gains as inputs);
* the section ``scale``: points of the unit cube are mapped to x = scale * point (any such
  box meets every dilation orbit once).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction as Fr
from functools import lru_cache

import casadi as ca
import numpy as np

from ...compile_cache import call_numpy
from .. import candidates
from .constraints import nullspace, singular_constraints


@dataclass
class Family:
    """A candidate family prepared for one controller and one gain set."""

    controller: str
    name: str
    terms: list
    basis: np.ndarray            # (n_terms, n_free): w = basis @ y
    basis_exact: list            # the same as lists of Fractions
    eq_exact: list               # exact rows of the singular constraints, row . w == 0
    rates: ca.Function
    scale: np.ndarray = field(default_factory=lambda: np.ones(3))   # x = scale * (unit-cube point)


_RATES = {}


def rates_function(controller: str, family: str, terms) -> ca.Function:
    """Cached :func:`candidates.term_rates_function`, mapped over many points."""
    key = (controller, family, tuple(terms))
    if key not in _RATES:
        _RATES[key] = candidates.term_rates_function(controller, terms)
    return _RATES[key]


@lru_cache(maxsize=None)
def _family_terms(controller: str, family: str) -> tuple:
    """The terms of a named family (immutable Terms), built once per process."""
    return tuple(candidates.family_terms(controller, family))


def prepare_family(controller: str, family: str, gains: dict, terms=None) -> Family:
    """Exact singular constraints and the free-coefficient basis for ``gains``."""
    named = terms is None
    terms = list(_family_terms(controller, family) if named else terms)
    g = {k: Fr(float(gains[k])) for k in ("k1", "k2", "k3")}
    eq, _ = singular_constraints(controller, terms, g)
    basis = nullspace(eq, len(terms))
    B = np.array([[float(v) for v in b] for b in basis]).T.reshape(len(terms), len(basis))
    rates = _named_rates(controller, family) if named else rates_function(controller, family, terms)
    return Family(controller, family, terms, B, basis, eq, rates, initial_scale(controller, gains))


@lru_cache(maxsize=None)
def _named_rates(controller: str, family: str) -> ca.Function:
    """:func:`rates_function` of a named family's own terms (without hashing the terms each time)."""
    return rates_function(controller, family, _family_terms(controller, family))


def initial_scale(controller: str, gains: dict) -> np.ndarray:
    """Anisotropic section of the dilation orbits: x = scale * (point of the unit cube).

    Any set max(|x_j| / scale_j) = 1 meets every dilation orbit once, so it is as valid as
    the unit cube; balancing the coordinates by the gains keeps the LP margins of one order.
    DIC: e3 balances k1 [e1]^(1/3), e2 balances k1 via k2 [e2]^(1/2).  3-STA: psi balances
    k2 [e1]^(2/3) and e3 balances k1 [psi]^(1/2).
    """
    k1, k2 = float(gains["k1"]), float(gains["k2"])
    if controller == "dic":
        return np.array([1.0, max(k1 / k2, 1.0), k1])
    return np.array([1.0, k2 ** 0.5, k1 * k2 ** 0.5])


_MAPPED: dict = {}


def mapped(f: ca.Function, n: int) -> ca.Function:
    """``f.map(n)`` with dense outputs, built once per (f, n) in this process (building a map costs
    milliseconds)."""
    key = (id(f), n)
    hit = _MAPPED.get(key)
    if hit is None or hit[0] is not f:      # the stored reference keeps id(f) unique
        if len(_MAPPED) > 512:
            _MAPPED.clear()
        hit = _MAPPED[key] = (f, dense(f).map(n))
    return hit[1]


def dense(f: ca.Function) -> ca.Function:
    """``f`` with every output densified (structural zeros stored), so a buffer sees full arrays."""
    if all(f.sparsity_out(i).is_dense() for i in range(f.n_out())):
        return f
    ins = f.sx_in()
    return ca.Function(f.name() + "_dense", ins, [ca.densify(o) for o in f.call(ins)],
                       f.name_in(), f.name_out())


RATES_CHUNK = 256   # points per mapped call: building a map grows faster than linearly in its size


def evaluate_rates(fam: Family, X: np.ndarray, k, s: float = 1.0):
    """Per-term (T, Tdot, G), each (P, n_terms), at unit-cube points X (P, 3) (x = scale*X).

    Evaluated in chunks of at most :data:`RATES_CHUNK` points of the mapped Function on NumPy
    arrays (:func:`exo_verify.compile_cache.call_numpy`, no conversion of CasADi types).
    """
    P = X.shape[0]
    if P == 0:
        return tuple(np.zeros((len(fam.terms), 0)).T for _ in range(3))
    x = X * fam.scale
    kk = np.asarray(k, float).reshape(3, 1)
    parts = [call_numpy(mapped(fam.rates, b - a), x[a:b].T, np.tile(kk, (1, b - a)), np.full((1, b - a), float(s)))
             for a, b in ((a, min(P, a + RATES_CHUNK)) for a in range(0, P, RATES_CHUNK))]
    # (P, n) views of (n, P) C-ordered arrays, the layout a converted CasADi matrix has, so that
    # products with these arrays take the same BLAS path (bit for bit) as before the buffers
    return tuple(np.ascontiguousarray(np.hstack([p[i] for p in parts])).T for i in range(3))


def margins(fam: Family, X: np.ndarray, k, delta: float, w: np.ndarray):
    """V(x) and worst-case V-dot W(x) = w.Tdot + delta*|w.G| at the points X (P, 3)."""
    T, Td, G = evaluate_rates(fam, X, k)
    return T @ w, Td @ w + delta * np.abs(G @ w)


"""V and its derivative along the error system, per orthant, as exact polynomials (SymPy).

In the orthant with signs sigma, z_j = sigma_j x_j^(w_j) with x_j = |z_j|^(1/w_j) >= 0.  A term
[z1]^p1 [z2]^p2 [z3]^p3 of V is prod_j c_j x_j^(w_j p_j) with c_j = sigma_j for a "sgn" factor and
1 for an "abs" factor.  Along the field (:mod:`.laws`), by the chain rule

    dV/dt = sum_j (dV/dx_j) z_j' / (dz_j/dx_j),   dz_j/dx_j = sigma_j w_j x_j^(w_j - 1).

After exact expansion dV/dt must be a polynomial in x (non-negative integer powers: the terms
with 1/x1 from 3-STA's |e1|^(-1/3) must cancel), affine in the switching sign s and in d; V must
be a polynomial in x as well.  Anything else is reported, never rounded away.
"""

from __future__ import annotations

from fractions import Fraction
from itertools import product

import sympy as sp

from .laws import WEIGHTS, orthant_field

X = sp.symbols("x1 x2 x3", positive=True)
S, D = sp.symbols("s d", real=True)


class NotCheckable(ValueError):
    """The candidate is outside what the checker verifies (the message says why)."""


def rational(value) -> sp.Rational:
    """A float, int or Fraction as the exact SymPy rational it denotes."""
    f = Fraction(value)
    return sp.Rational(f.numerator, f.denominator)


def _factor(sigma_j, x_j, weight, power: Fraction, kind: str, name: str):
    if power == 0:
        if kind == "sgn":
            raise NotCheckable(f"V has sign({name}) with power 0: V is discontinuous")
        return sp.Integer(1)
    magnitude = x_j ** (weight * rational(power))
    return sigma_j * magnitude if kind == "sgn" else magnitude


def lyapunov_expr(terms, coeffs, sigma, names):
    """V in the orthant ``sigma``; ``terms`` as (powers (3 Fractions), kinds (3 of "abs"/"sgn"))."""
    V = sp.Integer(0)
    for (powers, kinds), c in zip(terms, coeffs):
        t = rational(c)
        for j in range(3):
            t = t * _factor(sigma[j], X[j], WEIGHTS[j], Fraction(powers[j]), kinds[j], names[j])
        V += t
    return sp.expand(V)


def _as_poly(expr, what: str, extra=()) -> dict:
    """Exact monomials {(a1, a2, a3, *extra powers): Fraction}; NotCheckable on a non-polynomial."""
    out = {}
    gens = (*X, *extra)
    for mono, c in sp.expand(expr).as_coefficients_dict().items():
        coeff = rational(1) * c
        powers = dict.fromkeys(gens, 0)
        for base, exp in (mono.as_powers_dict().items() if mono != 1 else ()):
            if base not in powers:
                if base.is_number:
                    coeff *= base ** exp
                    continue
                raise NotCheckable(f"{what}: factor {base} is not a coordinate")
            powers[base] = exp
        if not coeff.is_Rational:
            raise NotCheckable(f"{what}: coefficient {coeff} is not rational")
        key = []
        for g in gens:
            e = powers[g]
            if not (e.is_Integer if hasattr(e, "is_Integer") else isinstance(e, int)) or e < 0:
                raise NotCheckable(f"{what}: monomial {mono} has the power {e} of {g}, not a non-negative "
                                   f"integer (a singular term that does not cancel, or a power the "
                                   f"checker does not support)")
            key.append(int(e))
        key = tuple(key)
        value = Fraction(int(coeff.p), int(coeff.q))
        out[key] = out.get(key, Fraction(0)) + value
    return {k: v for k, v in out.items() if v != 0}


def orthant_polys(controller: str, gains, terms, coeffs, sigma, names) -> tuple:
    """(V, V-dot) of the orthant ``sigma``: V as {(a1, a2, a3): c}, V-dot as {(a1, a2, a3, ps, pd): c}
    (ps, pd the powers 0/1 of the switching sign s and of d)."""
    V = lyapunov_expr(terms, coeffs, sigma, names)
    field = orthant_field(controller, {k: rational(v) for k, v in gains.items()}, sigma, X, S, D)
    vdot = sp.Integer(0)
    for j in range(3):
        dz_dx = sigma[j] * WEIGHTS[j] * X[j] ** (WEIGHTS[j] - 1)
        vdot += sp.diff(V, X[j]) * field[j] / dz_dx
    V_poly = _as_poly(V, "V")
    W_poly = _as_poly(vdot, "V-dot", (S, D))
    for key in W_poly:
        if key[3] > 1 or key[4] > 1 or (key[3] and key[4]):
            raise NotCheckable("V-dot is not affine in the switching sign and the disturbance rate")
    return V_poly, W_poly


def all_orthants():
    return list(product((1, -1), repeat=3))


def restrict(W: dict, s, d) -> dict:
    """V-dot with the switching sign s and the disturbance rate d fixed: {(a1, a2, a3): c}."""
    out = {}
    for (a1, a2, a3, ps, pd), c in W.items():
        v = c * (s if ps else 1) * (d if pd else 1)
        out[(a1, a2, a3)] = out.get((a1, a2, a3), Fraction(0)) + v
    return {k: v for k, v in out.items() if v != 0}

"""Lyapunov candidate families and their CasADi V / V-dot builders.

A candidate is ``V = sum_i w_i T_i`` with the terms of :mod:`.terms`.  Families:

* ``paper``: the printed candidates, read as (garbled |.| vs sign(.)|.| resolved so that
  V is even, V(-z) = V(z), like the system, and so that the printed V-dot (16)/(25)
  follows from it; see ``tests/test_lyapunov_paper_vdot.py``):

  - DIC (24): ``w1|e1|^(4/3) + w2 e2^2 + w3 e3^4 + w13 e1 e3 - w23 e2 sgn(e3)|e3|^2``
  - 3-STA (15): ``w1|e1|^(4/3) - w12 sgn(e1)|e1|^(2/3) psi + w2 psi^2
    + w13 sgn(e1)|e1|^(2/3) sgn(e3)|e3|^2 - w23 psi sgn(e3)|e3|^2 + w3 e3^4``

  The LP coefficient of a term printed with a minus sign is ``-w`` (see PAPER_NAMES).
* ``gfM`` (M = 4, ..., 8): every admissible even term of homogeneous degree M with weights
  (3, 2, 1).  A factor ``[x]^p`` is admitted when V stays C^1 in that coordinate:
  ``p = 0`` (abs), ``p = 1`` (sgn kind only: x itself), ``p > 1`` (both kinds).  3-STA
  also admits ``[e1]^(2/3)`` (both kinds), whose singular derivative is needed to cancel
  the singular part of d psi/dt (verification-math notes); the singular V-dot monomials
  are then constrained exactly (:mod:`.search.constraints`).
  Term counts (DIC / 3-STA): gf4 6 / 9, gf5 10 / 15, gf6 15 / 23, gf7 24 / 36, gf8 36 / 52; the LP
  of the higher degrees is kept well conditioned by normalising each term's column
  (:func:`.search.lp.column_scales`).  ``gf7``/``gf8`` certify DIC joints (Table 1) that no
  family up to gf6 does.
  Only even terms (an even number of sgn factors) are used: the closed loop is odd, so if V certifies so does
  (V(z) + V(-z))/2 - nothing is lost.
"""

from __future__ import annotations

from fractions import Fraction as Fr
from typing import List

import casadi as ca

from ..defaults import FAMILY_ORDER
from .closed_loop import field_expr
from .terms import WEIGHTS, Term

FAMILIES = ("paper", "gf4", "gf5", "gf6", "gf7", "gf8")


def families_for(option: str) -> List[str]:
    """The families ``--family`` names: one, or all of :data:`~exo_verify.defaults.FAMILY_ORDER` for auto."""
    if option == "auto":
        return list(FAMILY_ORDER)
    if option not in FAMILIES:
        raise ValueError(f"unknown family {option!r}")
    return [option]


_A, _S = "abs", "sgn"


def _t(p1, k1, p2, k2, p3, k3) -> Term:
    return Term((Fr(p1), Fr(p2), Fr(p3)), (k1, k2, k3))


#: printed coefficient names; a leading '-' means the LP coefficient is minus that w.
PAPER_NAMES = {
    "dic": ["w1", "w2", "w3", "w13", "-w23"],
    "3sta": ["w1", "-w12", "w2", "w13", "-w23", "w3"],
}


def paper_terms(controller: str) -> List[Term]:
    """Terms of the paper's candidate, (24) for DIC, (15) for 3-STA, in PAPER_NAMES order."""
    if controller == "dic":
        return [_t("4/3", _A, 0, _A, 0, _A), _t(0, _A, 2, _A, 0, _A), _t(0, _A, 0, _A, 4, _A),
                _t(1, _S, 0, _A, 1, _S), _t(0, _A, 1, _S, 2, _S)]
    if controller == "3sta":
        return [_t("4/3", _A, 0, _A, 0, _A), _t("2/3", _S, 1, _S, 0, _A), _t(0, _A, 2, _A, 0, _A),
                _t("2/3", _S, 0, _A, 2, _S), _t(0, _A, 1, _S, 2, _S), _t(0, _A, 0, _A, 4, _A)]
    raise ValueError(f"no Lyapunov candidate for controller {controller!r}")


def _factor_options(controller: str, coord: int, p: Fr) -> list:
    if p == 0:
        return [_A]
    if controller == "3sta" and coord == 0 and p == Fr(2, 3):
        return [_A, _S]
    if p < 1:
        return []
    if p == 1:
        return [_S]
    return [_A, _S]


def generalized_terms(controller: str, degree: int) -> List[Term]:
    """All admissible even terms of homogeneous degree ``degree`` (see module docstring)."""
    out = []
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            c = degree - a - b
            powers = (Fr(a, WEIGHTS[0]), Fr(b, WEIGHTS[1]), Fr(c, WEIGHTS[2]))
            opts = [_factor_options(controller, i, p) for i, p in enumerate(powers)]
            for k1 in opts[0]:
                for k2 in opts[1]:
                    for k3 in opts[2]:
                        kinds = (k1, k2, k3)
                        if sum(k == _S for k in kinds) % 2 == 0:
                            out.append(Term(powers, kinds))
    return out


def family_terms(controller: str, family: str) -> List[Term]:
    """Terms of ``family`` (``paper``, ``gf4`` ... ``gf8``) for ``controller``."""
    if family == "paper":
        return paper_terms(controller)
    if family in FAMILIES:
        return generalized_terms(controller, int(family[2:]))
    raise ValueError(f"unknown candidate family {family!r}")


def factor_expr(x, p: Fr, kind: str):
    """CasADi expression of ``[x]^p`` (``|x|^p`` or ``sign(x)|x|^p``).

    Integer powers of matching parity are written as polynomials, so derivatives are exact
    at x = 0 (e.g. d/dx of the sgn-kind power 1 is 1, not sign(x)^2).
    """
    if p == 0:
        return 1 if kind == _A else ca.sign(x)
    if p.denominator == 1 and (int(p) % 2 == 0) == (kind == _A):
        return x ** int(p)
    if kind == _A:
        return ca.fabs(x) ** float(p)
    return ca.sign(x) * ca.fabs(x) ** float(p)


def term_expr(term: Term, z):
    """CasADi expression of one term at coordinates z (3 entries)."""
    out = 1
    for j in range(3):
        out = out * factor_expr(z[j], term.powers[j], term.kinds[j])
    return out


def terms_expr(terms, z):
    """Column (n) of the term values at z."""
    return ca.vertcat(*[term_expr(t, z) for t in terms])


def lyapunov_function(controller: str, terms) -> ca.Function:
    """``V(z[3], w[n]) -> V``: the candidate in the verifier's coordinates of ``controller``."""
    z, w = ca.SX.sym("z", 3), ca.SX.sym("w", len(terms))
    return ca.Function("V", [z, w], [ca.dot(w, terms_expr(terms, z))], ["z", "w"], ["V"])


def _derived(controller, terms, z, k, s, d):
    T = terms_expr(terms, z)
    J = ca.jacobian(T, z)                         # (n, 3): gradient of every term
    f = field_expr(controller, z, k, s, d)
    return T, ca.mtimes(J, f), J


def vdot_function(controller: str, terms) -> ca.Function:
    """``Vdot(z[3], w[n], k[3], s, d) -> Vdot``: derived symbolically, dV/dz . field(z)."""
    z, w, k = ca.SX.sym("z", 3), ca.SX.sym("w", len(terms)), ca.SX.sym("k", 3)
    s, d = ca.SX.sym("s"), ca.SX.sym("d")
    _, Tdot, _ = _derived(controller, terms, z, k, s, d)
    return ca.Function("Vdot", [z, w, k, s, d], [ca.dot(w, Tdot)], ["z", "w", "k", "s", "d"], ["Vdot"])


def x_to_z(controller: str, x):
    """Verifier coordinates z from the sampling coordinates
    x = (sgn(e1)|e1|^(1/3), sgn(z2)|z2|^(1/2), e3): z = (x1^3, x2|x2|, x3)."""
    return ca.vertcat(x[0] ** 3, x[1] * ca.fabs(x[1]), x[2])


def term_rates_function(controller: str, terms) -> ca.Function:
    """``rates(x[3], k[3], s) -> (T[n], Tdot[n], G[n])`` at sampling coordinates x.

    ``T`` are the term values, ``Tdot`` their nominal time derivatives (d f/dt = 0) along
    the field with sign value s, ``G = d T / d(df/dt)`` (the coefficient of d f/dt, equal to
    dT/de3).  Worst case of V-dot over |df/dt| <= Delta: ``w.Tdot + Delta*|w.G|`` (exact).
    """
    x, k, s = ca.SX.sym("x", 3), ca.SX.sym("k", 3), ca.SX.sym("s")
    z = ca.SX.sym("z", 3)
    d = ca.SX.sym("d")
    T, Tdot_d, _ = _derived(controller, terms, z, k, s, d)
    G = ca.jacobian(Tdot_d, d)
    Tdot = ca.substitute(Tdot_d, d, 0)
    zx = x_to_z(controller, x)
    outs = [ca.substitute(e, z, zx) for e in (T, Tdot, G)]
    return ca.Function("term_rates", [x, k, s], outs, ["x", "k", "s"], ["T", "Tdot", "G"])

"""Readable closed forms of M, C and G (``exo-verify model --latex``).

The paper never printed its model.  This module derives the Lagrange equations of
:mod:`.lagrange` once more, in SymPy, with the robot file's nominal parameters as
numbers, as polynomials in ``s_i = sin q_i``, ``c_i = cos q_i`` and ``dq_i``:

* joint offsets and twists that are multiples of pi/2 are made exact (so
  ``sin(q + pi/2)`` becomes ``c``); other angles enter through their numeric sin/cos;
* derivatives with respect to q_i use ``ds_i/dq_i = c_i``, ``dc_i/dq_i = -s_i``;
* every polynomial is reduced modulo ``s_i^2 + c_i^2 = 1`` (no power of s_i above one),
  which makes the forms canonical and short;
* terms with |coefficient| below ``tol`` are dropped and coefficients are shown with
  ``digits`` significant digits.

The rounded forms are for reading; all computations use the exact CasADi functions of
:mod:`.model`.  :func:`sympy_model` (unrounded) is checked against them in the tests.
"""

from __future__ import annotations

import math

import sympy as sp

from ..errors import InputError
from . import parameters
from .kinematics import dh_frame


def _angle(value: float):
    """sin/cos of an angle, exact when it is a multiple of pi/2."""
    k = value / (math.pi / 2)
    if abs(k - round(k)) < 1e-8:
        return sp.sin(sp.pi / 2 * int(round(k))), sp.cos(sp.pi / 2 * int(round(k)))
    return sp.Float(math.sin(value)), sp.Float(math.cos(value))


class _Ring:
    """Polynomials in (s_1..s_n, c_1..c_n, dq_1..dq_n) reduced modulo s_i^2 + c_i^2 - 1."""

    def __init__(self, n: int):
        self.n = n
        self.s = sp.symbols(f"s1:{n + 1}")
        self.c = sp.symbols(f"c1:{n + 1}")
        self.dq = sp.symbols(f"dq1:{n + 1}")
        self.gens = (*self.s, *self.c, *self.dq)

    def poly(self, expr) -> sp.Poly:
        return self.reduce(sp.Poly(sp.expand(expr), *self.gens, domain="RR"))

    def reduce(self, p: sp.Poly) -> sp.Poly:
        terms = dict(p.as_dict())
        n = self.n
        while True:
            high = [m for m in terms if any(m[i] >= 2 for i in range(n))]
            if not high:
                break
            for m in high:
                coeff = terms.pop(m)
                i = next(i for i in range(n) if m[i] >= 2)
                base = list(m)
                base[i] -= 2
                other = list(base)
                other[n + i] += 2
                for mono, sign in ((tuple(base), 1), (tuple(other), -1)):
                    terms[mono] = terms.get(mono, 0) + sign * coeff
        return sp.Poly.from_dict(terms, *self.gens, domain="RR") if terms else sp.Poly(0, *self.gens, domain="RR")

    def dq_diff(self, p: sp.Poly, i: int) -> sp.Poly:
        """d/dq_i of a polynomial in s, c (chain rule)."""
        return self.reduce(p.diff(self.s[i]) * sp.Poly(self.c[i], *self.gens, domain="RR")
                           - p.diff(self.c[i]) * sp.Poly(self.s[i], *self.gens, domain="RR"))


def _dh(ring: _Ring, i: int, link):
    so, co = _angle(link.offset)
    st = ring.s[i] * co + ring.c[i] * so   # sin(q + offset)
    ct = ring.c[i] * co - ring.s[i] * so   # cos(q + offset)
    sa, ca_ = _angle(link.alpha)
    R, p = dh_frame(ct, st, ca_, sa, link.a, link.d)
    return sp.Matrix(R), sp.Matrix(p)


def sympy_model(robot):
    """Unrounded polynomial forms: (M, C, G) as nested lists of sympy.Poly, and the ring."""
    if not robot.is_plain_dh:
        raise InputError(f"{robot.source}: the LaTeX form supports standard DH robot files only (this one is "
                         f"{robot.convention}{' with a base frame' if robot.base is not None else ''})")
    n = robot.n
    ring = _Ring(n)
    p = parameters.nominal(robot)
    g = sp.Matrix(robot.gravity)
    R, o, w = sp.eye(3), sp.zeros(3, 1), sp.zeros(3, 1)
    T, P = 0, 0
    for i, link in enumerate(robot.links):
        axis = R[:, 2]
        Ri, pi = _dh(ring, i, link)
        o = (o + R * pi).applyfunc(sp.expand)
        R = (R * Ri).applyfunc(sp.expand)
        w = w + axis * ring.dq[i]
        m, c, inertia = parameters.unpack(p, i)
        pc = [ring.poly(e) for e in (o + R * sp.Matrix(c))]
        v = sp.zeros(3, 1)
        for k in range(3):
            v[k] = sum((ring.dq_diff(pc[k], j) * sp.Poly(ring.dq[j], *ring.gens, domain="RR")).as_expr()
                       for j in range(i + 1))
        T += sp.Rational(1, 2) * m * (v.T * v)[0] + sp.Rational(1, 2) * (w.T * R * sp.Matrix(inertia) * R.T * w)[0]
        P += -m * sum(g[k] * pc[k].as_expr() for k in range(3))
    Tp = ring.poly(T)
    M = [[ring.reduce(Tp.diff(ring.dq[i]).diff(ring.dq[j])) for j in range(n)] for i in range(n)]
    dM = [[[ring.dq_diff(M[i][j], k) for k in range(n)] for j in range(n)] for i in range(n)]
    dqp = [sp.Poly(ring.dq[k], *ring.gens, domain="RR") for k in range(n)]
    C = [[ring.reduce(sum(((dM[i][j][k] + dM[i][k][j] - dM[j][k][i]) * dqp[k] for k in range(n)),
                          sp.Poly(0, *ring.gens, domain="RR")) * sp.Rational(1, 2))
          for j in range(n)] for i in range(n)]
    Pp = ring.poly(P)
    G = [ring.dq_diff(Pp, i) for i in range(n)]
    return M, C, G, ring


def _display(poly: sp.Poly, ring: _Ring, digits: int, tol: float) -> str:
    terms = []
    for mono, coeff in sorted(poly.as_dict().items(), key=lambda t: -abs(float(t[1]))):
        if abs(float(coeff)) < tol:
            continue
        rest = sp.Mul(*[g**e for g, e in zip(ring.gens, mono)])
        terms.append(sp.Float(float(coeff), digits) * rest)
    expr = sp.Add(*terms, evaluate=False) if terms else sp.Integer(0)
    names = {**{s: sp.Symbol(f"s_{i + 1}") for i, s in enumerate(ring.s)},
             **{c: sp.Symbol(f"c_{i + 1}") for i, c in enumerate(ring.c)},
             **{d: sp.Symbol(f"\\dot{{q}}_{i + 1}") for i, d in enumerate(ring.dq)}}
    return sp.latex(expr.xreplace(names), order="none")


def latex_entries(robot, digits: int = 4, tol: float = 1e-10) -> str:
    """LaTeX lines ``M_{ij} = ...`` (upper triangle), ``C_{ij} = ...``, ``G_i = ...``."""
    M, C, G, ring = sympy_model(robot)
    n = robot.n
    lines = [f"% {robot.name}: nominal model (robot file {robot.source})",
             "% s_i = \\sin q_i, c_i = \\cos q_i; q in rad; M in kg m^2, C in kg m^2/s, G in N m",
             f"% coefficients shown with {digits} significant digits, |coefficient| < {tol:g} omitted"]
    lines += [f"M_{{{i + 1}{j + 1}}} = {_display(M[i][j], ring, digits, tol)}" for i in range(n) for j in range(i, n)]
    lines += [f"C_{{{i + 1}{j + 1}}} = {_display(C[i][j], ring, digits, tol)}" for i in range(n) for j in range(n)]
    lines += [f"G_{{{i + 1}}} = {_display(G[i], ring, digits, tol)}" for i in range(n)]
    return "\n".join(lines)


def evaluate(poly: sp.Poly, ring: _Ring, q, dq=None) -> float:
    """Numeric value of a polynomial form at joint angles q (rad) and rates dq (rad/s)."""
    dq = [0.0] * ring.n if dq is None else dq
    point = [math.sin(x) for x in q] + [math.cos(x) for x in q] + list(dq)
    return float(poly.eval(dict(zip(ring.gens, point)))) if not poly.is_zero else 0.0

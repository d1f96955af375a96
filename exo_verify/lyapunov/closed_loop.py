"""The closed-loop error systems (14) (3-STA) and (23) (DIC), written once for every algebra.

Per joint, with e3 = L + f and the law of :mod:`exo_verify.controllers` (never retyped here):

    e1' = e2,   e2' = b u0(e1, e2) + e3,   e3' = -b k3 s + d

u0 = ``law.feedback``, s the value of sign(switching) (sign(e1) for DIC, sign(psi) for 3-STA)
and d = d f/dt, the disturbance rate.  b is the control coefficient of an uncertain plant
(b = 1, the paper's case, unless given).  This is :func:`physical_field`.

The verifier works in coordinates z where the switching variable is a coordinate:
DIC z = (e1, e2, e3); 3-STA z = (e1, psi, e3) with psi = ``law.switching(e1, e2)`` of eq. 11
(affine in e2, inverted exactly by :func:`physical_errors`), so

    psi' = dpsi/de2 e2' + dpsi/de1 e1'        (:func:`verifier_field`).

Both functions are written once and evaluate on CasADi symbols (the sampled LP search, the
adversarial simulation) and on the exact monomials of :mod:`.algebra` (the singular-term
constraints and the interval proof): :func:`exact_field` and :func:`field_function` are the two
instantiations.  Units: e1 rad, e2 and psi rad/s, e3 rad/s^2, d rad/s^3, time s.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Optional

import casadi as ca

from ..controllers import get_law
from .algebra import Poly, is_poly
from .terms import COORDINATES

CONTROLLERS = ("dic", "3sta")
#: index of the verifier coordinate whose sign switches the integral state
SWITCHING_INDEX = {"dic": 0, "3sta": 1}
#: names of the extra symbols of the exact field: the switching sign value and d f/dt
SIGN, RATE, COEFFICIENT = "s", "d", "b"


def _gains(k) -> dict:
    if isinstance(k, Mapping):
        return {"k1": k["k1"], "k2": k["k2"], "k3": k["k3"]}
    return {"k1": k[0], "k2": k[1], "k3": k[2]}


def _partials(fn, e1, e2):
    """(d fn/d e1, d fn/d e2) at (e1, e2), for exact monomials or CasADi expressions."""
    if is_poly(e1):
        names = ("a1", "a2")
        f = fn(Poly.variable(names, "a1"), Poly.variable(names, "a2"))
        return tuple(f.diff(i).compose([e1, e2]) for i in (0, 1))
    a1, a2 = ca.SX.sym("a1"), ca.SX.sym("a2")
    a = ca.vertcat(a1, a2)
    J = ca.substitute(ca.jacobian(fn(a1, a2), a), a, ca.vertcat(e1, e2))
    return J[0], J[1]


def physical_errors(controller: str, z, k):
    """(e1, e2, e3) from the verifier's coordinates z (for 3-STA z = (e1, psi, e3))."""
    if controller == "dic":
        return z[0], z[1], z[2]
    law, g = get_law(controller), _gains(k)
    e1, x2, e3 = z[0], z[1], z[2]
    # psi = switching(e1, e2) is affine in e2 with a constant slope: invert it exactly
    slope = _partials(lambda a1, a2: law.switching(a1, a2, g), e1, 0 * e1)[1]
    e2 = (x2 - law.switching(e1, 0 * e1, g)) / slope
    return e1, e2, e3


def physical_field(controller: str, e, k, s, d, b=None) -> list:
    """[e1', e2', e3'] of the error system in (e1, e2, e3); ``s`` the switching sign value."""
    law, g = get_law(controller), _gains(k)
    e1, e2, e3 = e[0], e[1], e[2]
    u0 = law.feedback(e1, e2, g)
    e2dot = (u0 if b is None else b * u0) + e3          # u + f = u0 + L + f = u0 + e3
    e3dot = law.integral_rate(e1, e2, g, sign_value=s if b is None else b * s) + d
    return [e2, e2dot, e3dot]


def verifier_field(controller: str, z, k, s, d, b=None) -> list:
    """[z1', z2', z3'] in the verifier's coordinates (see the module docstring)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"no error system for controller {controller!r}")
    e = physical_errors(controller, z, k)
    f = physical_field(controller, e, k, s, d, b)
    if controller == "dic":
        return f
    law, g = get_law(controller), _gains(k)
    j1, j2 = _partials(lambda a1, a2: law.switching(a1, a2, g), e[0], e[1])
    # the same sum in both algebras; the order of its two parts is kept as each algebra had it
    # before the error systems were merged, so results stay bit-identical (CasADi's derivatives
    # and the interval sums of the proof are rounded in the order the terms come)
    rate = (j2 * f[1] + j1 * f[0]) if is_poly(e[0]) else (j1 * f[0] + j2 * f[1])
    return [f[0], rate, f[2]]


def exact_names(controller: str, with_b: bool = False) -> tuple:
    """Coordinates of the exact field: the verifier's three, then s, d (and b)."""
    return (*COORDINATES[controller], SIGN, RATE) + ((COEFFICIENT,) if with_b else ())


def exact_field(controller: str, gains: Mapping, with_b: bool = False) -> list:
    """The field as three exact :class:`~.algebra.Poly` over :func:`exact_names`.

    Gains are taken as the exact binary values of their floats; ``s`` enters as a sign of
    power 0 (its values are chosen by the caller), ``d`` and ``b`` as plain variables.
    """
    names = exact_names(controller, with_b)
    z = [Poly.variable(names, n) for n in names[:3]]
    s = Poly.monomial(names, 1, p=[1 if n == SIGN else 0 for n in names])
    d = Poly.variable(names, RATE)
    b = Poly.variable(names, COEFFICIENT) if with_b else None
    g = {key: Fraction(float(gains[key])) for key in ("k1", "k2", "k3")}
    return verifier_field(controller, z, g, s, d, b)


def field_expr(controller: str, z, k, s, d, b=None):
    """The field as a CasADi column (3) at symbols z, gains k, sign value s, rate d."""
    return ca.vertcat(*verifier_field(controller, z, k, s, d, b))


def field_function(controller: str) -> ca.Function:
    """casadi.Function ``field(z[3], k[3], s, d) -> zdot[3]`` of the error system."""
    if controller not in CONTROLLERS:
        raise ValueError(f"no error field for controller {controller!r}")
    z, k = ca.SX.sym("z", 3), ca.SX.sym("k", 3)
    s, d = ca.SX.sym("s"), ca.SX.sym("d")
    return ca.Function("field_" + controller, [z, k, s, d], [field_expr(controller, z, k, s, d)],
                       ["z", "k", "s", "d"], ["zdot"])


@dataclass(frozen=True)
class ErrorSystem:
    """One joint's closed-loop error system: the first stage of verification.

    Attributes
    ----------
    controller : "dic" or "3sta"
    gains : dict            k1, k2, k3 as floats (their exact binary values are used)
    delta : float           bound on |d f/dt| (rad/s^3)
    coordinates : tuple     the verifier's coordinate names
    switching_index : int   which coordinate's sign switches the integral state
    b_range : (b-, b+) or None   bounds of the control coefficient b (None: b = 1)
    """

    controller: str
    gains: dict
    delta: float
    coordinates: tuple
    switching_index: int
    b_range: Optional[tuple] = None

    def exact(self) -> list:
        """The field as exact monomials (:func:`exact_field`)."""
        return exact_field(self.controller, self.gains, with_b=self.b_range is not None)


def error_system(controller: str, gains: Mapping, delta: float, b_range: Optional[tuple] = None) -> ErrorSystem:
    """The error system of one joint (see :class:`ErrorSystem`)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"no error system for controller {controller!r}")
    g = {key: float(gains[key]) for key in ("k1", "k2", "k3")}
    return ErrorSystem(controller, g, float(delta), COORDINATES[controller], SWITCHING_INDEX[controller],
                       None if b_range is None else (float(b_range[0]), float(b_range[1])))

"""Closed-loop error fields (14) (3-STA) and (23) (DIC), built from the control laws.

The laws come from :mod:`exo_verify.controllers` (the single source of truth); nothing
here retypes them.  Per joint, with ``e3 = L + f`` and ``|d f/dt| <= Delta``:

* DIC (23), coordinates (e1, e2, e3):
  ``e1' = e2``, ``e2' = u0(e1, e2) + e3``, ``e3' = -k3 s + d``
  with ``u0 = law.feedback``, ``-k3 s = law.integral_rate(..., sign_value=s)``.
* 3-STA (14), coordinates (e1, psi, e3) with ``psi = law.switching(e1, e2)`` (eq. 11):
  ``e1' = e2``, ``psi' = dpsi/de1 * e2 + dpsi/de2 * e2'`` (CasADi derivative of the
  law's own switching function), ``e3' = -k3 s + d``.

``s`` stands for sign(e1) (DIC) or sign(psi) (3-STA): the verifier passes the
one-sided value on each side of the switching surface (and both values on it), and
``d`` stands for d f/dt.  Units: e1 rad, e2 and psi rad/s, e3 rad/s^2, time s.
"""

from __future__ import annotations

import casadi as ca

from ..controllers import get_law
from .terms import COORDINATES

CONTROLLERS = ("dic", "3sta")


def _gains(k):
    return {"k1": k[0], "k2": k[1], "k3": k[2]}


def physical_errors(controller: str, z, k):
    """(e1, e2, e3) from the verifier's coordinates z (for 3-STA z = (e1, psi, e3))."""
    if controller == "dic":
        return z[0], z[1], z[2]
    law = get_law(controller)
    g = _gains(k)
    e1, psi, e3 = z[0], z[1], z[2]
    # psi = switching(e1, e2) is affine in e2 with a constant slope: invert it exactly.
    e2s = ca.SX.sym("e2s")
    slope = ca.jacobian(law.switching(e1, e2s, g), e2s)
    slope = ca.substitute(slope, e2s, 0)
    e2 = (psi - law.switching(e1, 0 * e1, g)) / slope
    return e1, e2, e3


def field_expr(controller: str, z, k, s, d):
    """Right-hand side (3 SX entries) of the error system in the verifier's coordinates.

    Parameters: z (SX 3), k (SX or numbers, 3: k1, k2, k3), s (sign value), d (d f/dt).
    """
    law = get_law(controller)
    g = _gains(k)
    e1, e2, e3 = physical_errors(controller, z, k)
    e2dot = law.feedback(e1, e2, g) + e3          # u + f = u0 + L + f = u0 + e3
    e3dot = law.integral_rate(e1, e2, g, sign_value=s) + d
    if controller == "dic":
        return ca.vertcat(e2, e2dot, e3dot)
    a1, a2 = ca.SX.sym("a1"), ca.SX.sym("a2")
    sw = law.switching(a1, a2, g)
    dpsi = ca.substitute(ca.jacobian(sw, ca.vertcat(a1, a2)), ca.vertcat(a1, a2), ca.vertcat(e1, e2))
    psidot = dpsi[0] * e2 + dpsi[1] * e2dot
    return ca.vertcat(e2, psidot, e3dot)


def error_field(controller: str) -> ca.Function:
    """casadi.Function ``field(z[3], k[3], s, d) -> zdot[3]`` of the error system."""
    if controller not in CONTROLLERS:
        raise ValueError(f"no error field for controller {controller!r}")
    z, k = ca.SX.sym("z", 3), ca.SX.sym("k", 3)
    s, d = ca.SX.sym("s"), ca.SX.sym("d")
    return ca.Function("field_" + controller, [z, k, s, d], [field_expr(controller, z, k, s, d)],
                       ["z", "k", "s", "d"], ["zdot"])


def coordinates(controller: str) -> tuple:
    """Names of the verifier's coordinates for ``controller``."""
    return COORDINATES[controller]

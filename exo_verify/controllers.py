"""The controller laws, written once.

This module is the single source of truth for the control laws of the paper.  The
Lyapunov verifier (``exo_verify.lyapunov``) builds the closed-loop error systems
(14) and (23) from these functions, and the simulator (``exo_verify.simulate``)
evaluates the very same functions at the sample instants.

All functions are generic in the numeric type: they work on CasADi ``SX``/``MX``
symbols, on ``DM`` and on Python floats, because they use only CasADi's elementwise
operations.  Gains are passed as a mapping ``{name: value}`` (one joint, scalars) or
with vector values (all joints at once, elementwise).

Notation: ``spow(x, r)`` is the paper's ``|x|^r sign(x)`` (written with floor/ceil
brackets in the paper); ``spow(x, 0)`` is ``sign(x)``.

Laws (per joint, e1 = q - q_d, e2 = dq - dq_d, u is the acceleration command of
eq. 8, the torque is tau = M_nom(q) u, eq. 7):

* 3-STA (eq. 11-12):  psi = e2 + k2 spow(e1, 2/3),
  u = -k1 spow(psi, 1/2) + L,   dL/dt = -k3 sign(psi).
* DIC (eq. 21):       u = -k1 spow(e1, 1/3) - k2 spow(e2, 1/2) + L,
  dL/dt = -k3 sign(e1).
* NTSMC (paper's ref. [12]; the paper does not print the law, this is the standard
  nonsingular terminal sliding-mode law):  s = e1 + rho spow(e2, Omega2) with
  1 < Omega2 < 2, reaching law ds/dt = -|e2|^(Omega2-1) (k1 s + k2 spow(s, Omega1)),
  which gives u = -(spow(e2, 2 - Omega2) + k1 s + k2 spow(s, Omega1)) / (rho Omega2).
  It has no integral state (dL/dt = 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Callable, Mapping

import casadi as ca


def spow(x, r):
    """``|x|^r * sign(x)`` (``sign(x)`` for ``r == 0``), elementwise.

    ``x`` is a CasADi expression or number, or any object with its own exact ``spow``
    (the monomials of :mod:`exo_verify.lyapunov.algebra`); ``r`` a number, a Fraction or a
    CasADi symbol (NTSMC's exponents are gains).
    """
    if hasattr(x, "spow"):
        return x.spow(r)
    if isinstance(r, Fraction):
        r = float(r)
    if isinstance(r, (int, float)) and r == 0:
        return ca.sign(x)
    return ca.sign(x) * ca.fabs(x) ** r


@dataclass(frozen=True)
class Law:
    """A per-joint control law ``u = feedback(e1, e2) + L``, ``dL/dt = -k3 sign(s)``.

    Attributes
    ----------
    name : str
        Identifier used in gains files and on the command line (``3sta``, ``dic``, ``ntsmc``).
    gain_names : tuple of str
        Keys a gains file must hold for this law, in order.
    has_integral : bool
        True when the law has the discontinuous integral state L (3-STA, DIC).
    """

    name: str
    gain_names: tuple
    has_integral: bool
    _switching: Callable
    _feedback: Callable

    def switching(self, e1, e2, k: Mapping):
        """The argument s of the discontinuous sign in dL/dt (psi for 3-STA, e1 for DIC)."""
        return self._switching(e1, e2, k)

    def feedback(self, e1, e2, k: Mapping):
        """The continuous state-feedback part u0(e1, e2) of u = u0 + L, in rad/s^2."""
        return self._feedback(e1, e2, k)

    def integral_rate(self, e1, e2, k: Mapping, sign_value=None):
        """dL/dt = -k3 * sign(s), in rad/s^3.

        ``sign_value`` replaces sign(s) when given: the verifier passes the one-sided
        value (+1 or -1) on each side of the switching surface, or a symbol ranging over
        [-1, 1] on a Filippov sliding set.
        """
        if not self.has_integral:
            return 0 * e1
        sgn = ca.sign(self.switching(e1, e2, k)) if sign_value is None else sign_value
        return -k["k3"] * sgn

    def control(self, e1, e2, L, k: Mapping):
        """(u, dL/dt) for the tracking errors e1 [rad], e2 [rad/s] and integral state L."""
        return self.feedback(e1, e2, k) + L, self.integral_rate(e1, e2, k)


def _sta_switching(e1, e2, k):
    return e2 + k["k2"] * spow(e1, Fraction(2, 3))


def _sta_feedback(e1, e2, k):
    return -k["k1"] * spow(_sta_switching(e1, e2, k), Fraction(1, 2))


def _dic_feedback(e1, e2, k):
    return -k["k1"] * spow(e1, Fraction(1, 3)) - k["k2"] * spow(e2, Fraction(1, 2))


def _ntsmc_surface(e1, e2, k):
    return e1 + k["rho"] * spow(e2, k["omega2"])


def _ntsmc_feedback(e1, e2, k):
    s = _ntsmc_surface(e1, e2, k)
    reach = k["k1"] * s + k["k2"] * spow(s, k["omega1"])
    return -(spow(e2, 2.0 - k["omega2"]) + reach) / (k["rho"] * k["omega2"])


LAWS = {
    "3sta": Law("3sta", ("k1", "k2", "k3"), True, _sta_switching, _sta_feedback),
    "dic": Law("dic", ("k1", "k2", "k3"), True, lambda e1, e2, k: e1, _dic_feedback),
    "ntsmc": Law("ntsmc", ("rho", "k1", "k2", "omega1", "omega2"), False,
                 _ntsmc_surface, _ntsmc_feedback),
}

def get_law(name: str) -> Law:
    """The :class:`Law` called ``name`` (``3sta``, ``dic`` or ``ntsmc``)."""
    from .errors import InputError

    try:
        return LAWS[name]
    except KeyError:
        raise InputError(f"unknown controller '{name}': choose one of {', '.join(LAWS)}") from None


"""The torque each controller applies, and its description: decided in one place.

At every sample the controller gives u (:mod:`exo_verify.controllers`); with the measured
q, dq (:mod:`.loop`) the torque held over the sample period is

* 3-STA and DIC: eq. 7, tau = M_nom(q) u; with ``compensation``
  tau = M_nom(q) u + C_nom(q, dq) dq + G_nom(q);
* NTSMC (ref. [12]): a model-based law, derived for de2/dt = u on the nominal model, so its
  torque is always the computed torque tau = M_nom(q) (ddq_d + u) + C_nom(q, dq) dq + G_nom(q)
  (the paper does not print it; this is the standard derivation); ``compensation`` changes nothing.

:func:`torque_law` returns both the CasADi expression (used by :func:`.step.step_function`) and
the text printed in every report's loop line (:meth:`.loop.LoopOptions.describe`), so the two
cannot differ.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca

CONTROLLER_LABEL = {"3sta": "3-STA", "dic": "DIC", "ntsmc": "NTSMC"}


@dataclass(frozen=True)
class TorqueLaw:
    """The torque of one controller.

    Attributes
    ----------
    text : str
        The law as printed in reports.
    build : callable
        ``build(M_nom, u, ddq_d, h_nom, comp) -> tau``: M_nom (n x n) the nominal inertia at the
        measured q, u the controller output, ddq_d the desired acceleration, h_nom = C_nom dq + G_nom
        at the measured state, comp the compensation flag of the rollout's cfg input (0 or 1).
    """

    text: str
    build: Callable


def model_based(controller: str) -> bool:
    """True for NTSMC: its law is derived for de2/dt = u on the nominal model (computed torque, always)."""
    return controller == "ntsmc"


def torque_law(controller: str, compensation: bool) -> TorqueLaw:
    """The :class:`TorqueLaw` of ``controller`` (``compensation``: the loop's option)."""
    if model_based(controller):
        return TorqueLaw("computed torque tau = M_nom(q) (ddq_d + u) + C_nom(q, dq) dq + G_nom(q)"
                         + (" (always; --compensation changes nothing)" if compensation else ""),
                         lambda M_nom, u, ddq_d, h_nom, comp: ca.mtimes(M_nom, u + ddq_d) + h_nom)
    text = ("tau = M_nom(q) u + C_nom(q, dq) dq + G_nom(q) (eq. 7 plus nominal compensation)" if compensation
            else "tau = M_nom(q) u (eq. 7)")
    return TorqueLaw(text, lambda M_nom, u, ddq_d, h_nom, comp: ca.mtimes(M_nom, u) + comp * h_nom)


def describe_torque(controllers, compensation: bool) -> str:
    """The torque of each controller in ``controllers`` (a name or a sequence of names), one phrase.

    Controllers with the same law are named together: "torque of 3-STA and DIC: tau = M_nom(q) u
    (eq. 7); torque of NTSMC: computed torque ...".
    """
    names = [controllers] if isinstance(controllers, str) else list(dict.fromkeys(controllers))
    groups: dict = {}
    for c in names:
        groups.setdefault(torque_law(c, compensation).text, []).append(CONTROLLER_LABEL.get(c, c))
    return "; ".join(f"torque of {' and '.join(labels)}: {text}" for text, labels in groups.items())

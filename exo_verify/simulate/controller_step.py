"""The controller's sample step as one CasADi Function: the simulator's and the firmware's.

:func:`controller_step_function` builds steps 2 to 4 of the sampled loop (:mod:`.loop`) from the
measured state: the errors e1 = q - q_d, e2 = dq - dq_d, the law (u, dL/dt) = law.control(e1, e2, L,
gains) of :mod:`exo_verify.controllers`, the torque of :mod:`.torque` (tau = M_nom(q) u for 3-STA and
DIC, eq. 7, + comp (C_nom dq + G_nom); NTSMC the computed torque), the saturation |tau_j| <= tau_max_j
and the integral update L_next = L + h dL/dt.  :func:`.step.step_function` calls this Function on its
measured state, and :mod:`.controller_c` generates the C controller from the same Function with the
gains, the compensation flag and the torque limit fixed: one expression, two users.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..controllers import get_law
from .torque import torque_law

STEP_INPUTS = ("q", "dq", "q_d", "dq_d", "ddq_d", "L", "gains", "comp", "tau_max")
STEP_OUTPUTS = ("tau", "L_next")


def controller_step_function(model, controller: str, h: float, compensation: bool = False,
                             sym=ca.SX) -> ca.Function:
    """``controller_step(q, dq, q_d, dq_d, ddq_d, L, gains, comp, tau_max) -> (tau, L_next)``.

    q, dq the measured joint positions (rad) and velocities (rad/s), q_d, dq_d, ddq_d the desired
    trajectory at the sample time, L the integral state (rad/s^2; unused by NTSMC), gains stacked in
    the order of the law's ``gain_names`` (n values each, see :func:`.loop.gain_vector`), comp the
    compensation flag (0 or 1), tau_max the torque limits (N m, n; inf = none), h the sample period
    (s).  ``compensation`` only chooses the torque law's text (:func:`.torque.torque_law`).  ``sym``:
    ``casadi.SX`` (the compiled rollouts and the generated C) or ``casadi.MX`` (the loop with a
    SUNDIALS integrator, whose graph is MX).
    """
    n = model.n
    law = get_law(controller)
    q, dq, q_d, dq_d, ddq_d, L = (sym.sym(s, n) for s in STEP_INPUTS[:6])
    g = sym.sym("gains", n * len(law.gain_names))
    comp = sym.sym("comp")
    lim = sym.sym("tau_max", n)
    k = {name: g[i * n:(i + 1) * n] for i, name in enumerate(law.gain_names)}
    u, dL = law.control(q - q_d, dq - dq_d, L, k)
    M_nom = model.M(q)
    h_nom = model.inverse_dynamics(q, dq, ca.DM.zeros(n))
    tau = torque_law(controller, compensation).build(M_nom, u, ddq_d, h_nom, comp)
    tau = ca.fmin(ca.fmax(tau, -lim), lim)
    return ca.Function("controller_step", [q, dq, q_d, dq_d, ddq_d, L, g, comp, lim], [tau, L + h * dL],
                       list(STEP_INPUTS), list(STEP_OUTPUTS))


def fixed_step_function(step: ca.Function, name: str, gains, comp: float, tau_max) -> ca.Function:
    """``step`` with gains, comp and tau_max fixed: ``name(q, dq, q_d, dq_d, ddq_d, L) -> (tau, L_next)``.

    The constants are substituted into the same SX expression (the firmware's step).
    """
    ins = [ca.SX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(6)]
    outs = step.call(ins + [ca.DM(np.asarray(gains, float)), ca.DM(float(comp)), ca.DM(np.asarray(tau_max, float))])
    return ca.Function(name, ins, outs, list(STEP_INPUTS[:6]), list(STEP_OUTPUTS))

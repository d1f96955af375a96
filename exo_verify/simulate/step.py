"""One sample period of the closed loop as a CasADi Function (steps 1-5 of :mod:`.loop`).

:func:`step_function` builds ``step(x, t, p, gains, cfg, noise) -> (x_next, tau)``: measurement,
the controller step (:func:`.controller_step.controller_step_function`, the verifier's laws, never
retyped), and the plant with the true parameters p integrated over one sample with the torque
held.  :func:`metrics_step_function` wraps it with the running metrics of the Monte Carlo.

For the code-generated ``rk4`` loop the forward dynamics (``model.parametric.forward_dynamics``,
called 4 x substeps times per sample by RK4) and the controller step are kept as *calls* in the
step's expression graph (CasADi's ``never_inline``): the generated C then holds one copy of each
and calls it, instead of one flat function with every RK4 stage inlined (four times the code of
the forward dynamics, which no longer fits the instruction cache: about 1.3 x slower per step).
The operations, their order and so their floating-point results are the same either way
(``inline=True`` builds the flat expression; the tests compare the two).  CasADi keeps the calls
through the integrator's ``expand()`` from 3.7 on; with CasADi 3.6 the step is the flat one.
"""

from __future__ import annotations

import casadi as ca

from ..controllers import get_law
from .controller_step import controller_step_function
from .disturbance import disturbance_expr


def called(f: ca.Function, name: str) -> ca.Function:
    """``f`` (an SX Function) as a Function that SX expressions call instead of inlining."""
    ins = f.sx_in()
    return ca.Function(name, ins, f.call(ins), f.name_in(), f.name_out(), {"never_inline": True, "cse": True})


def plant_ode(model, n: int, inline: bool = True) -> dict:
    """The plant's ODE for ``casadi.integrator``: x = [q; dq] (2n), parameters [tau (n); t_k; p; dist],
    local time s in [0, h] (s).  ddq = FD(q, dq, tau - dist F_ext(t_k + s, q, dq), p) (rad/s^2),
    FD the model's parametric forward dynamics (inlined, or called when ``inline`` is False)."""
    n_p = len(model.p_nominal)
    xp = ca.SX.sym("xp", 2 * n)
    par = ca.SX.sym("par", n + 2 + n_p)
    s = ca.SX.sym("s")
    q, dq = xp[:n], xp[n:]
    tau, tk, p, dist = par[:n], par[n], par[n + 1:n + 1 + n_p], par[n + 1 + n_p]
    f_ext = dist * disturbance_expr(tk + s, q, dq)
    fd = model.parametric.forward_dynamics
    fd = fd if inline else called(fd, "plant_forward_dynamics")
    ddq = fd(q, dq, tau - f_ext, p)
    return {"x": xp, "p": par, "t": s, "ode": ca.vertcat(dq, ddq)}


def plant_integrator(model, n: int, options, inline: bool = True) -> ca.Function:
    """The plant over one sample [0, h]: ``rk4`` expanded to SX, or a SUNDIALS integrator (MX)."""
    if options.integrator == "rk4":
        dae = plant_ode(model, n, inline)
        integ = ca.integrator("plant", "rk", dae, 0.0, options.h,
                              {"number_of_finite_elements": int(options.substeps), "simplify": True})
        return integ.expand()
    dae = plant_ode(model, n)
    opts = {"abstol": options.tol, "reltol": options.tol}
    if options.integrator == "cvodes":
        opts["max_num_steps"] = 100000
    return ca.integrator("plant", options.integrator, dae, 0.0, options.h, opts)


def step_function(model, scenario, controller: str, options, inline: bool = False,
                  name: str = "step") -> ca.Function:
    """One sample period: ``step(x, t, p, gains, cfg, noise) -> (x_next, tau)``.

    x = [q; dq; L] (3n: rad, rad/s, rad/s^2), t the sample time (s), p the true parameters (n_p),
    gains stacked (see :func:`.loop.gain_vector`), cfg (see :func:`.loop.config_vector`),
    noise = [n_q; n_dq] (2n: rad, rad/s); x_next the state at t + h, tau (n, N m) the torque held.
    ``options`` a :class:`.loop.LoopOptions`.  With ``rk4`` the forward dynamics and the controller
    step are calls unless ``inline`` (same results; see the module docstring).  SUNDIALS
    integrators give an MX Function.
    """
    n = model.n
    law = get_law(controller)
    n_p = len(model.p_nominal)
    sym = ca.SX if options.integrator == "rk4" else ca.MX
    inline = inline or sym is ca.MX
    x = sym.sym("x", 3 * n)
    t = sym.sym("t")
    p = sym.sym("p", n_p)
    g = sym.sym("gains", n * len(law.gain_names))
    cfg = sym.sym("cfg", 3 + n)
    noise = sym.sym("noise", 2 * n)
    q, dq, L = x[:n], x[n:2 * n], x[2 * n:]
    comp, dist, res, lim = cfg[0], cfg[1], cfg[2], cfg[3:]
    q_meas = ca.if_else(res > 0, ca.floor(q / res + 0.5) * res, q) + noise[:n]
    dq_meas = dq + noise[n:]
    q_d, dq_d, ddq_d = scenario.desired(t)
    control = controller_step_function(model, controller, options.h, options.compensation, sym)
    control = control if inline else called(control, "controller_step_call")
    tau, L_next = control(q_meas, dq_meas, q_d, dq_d, ddq_d, L, g, comp, lim)
    integ = plant_integrator(model, n, options, inline)
    xf = integ(x0=ca.vertcat(q, dq), p=ca.vertcat(tau, t, p, dist))["xf"]
    x_next = ca.vertcat(xf, L_next)
    return ca.Function(name, [x, t, p, g, cfg, noise], [x_next, tau],
                       ["x", "t", "p", "gains", "cfg", "noise"], ["x_next", "tau"])


def metrics_step_function(model, scenario, controller: str, options, inline: bool = False,
                          name: str = "mstep") -> ca.Function:
    """One sample with running metrics: ``mstep(xa, t, p, gains, cfg, noise, band) -> xa_next``.

    xa = [x (3n); sum_e2 (n, rad^2); max_tau (n, N m); t_out (n, s)]: with e = q - q_d(t) at the
    sample, sum_e2 += e^2, max_tau = max(max_tau, |tau|), t_out = t where |e| > band (rad), else
    unchanged (the definitions of :mod:`.metrics`).  Other inputs as :func:`step_function`'s (SX).
    """
    n = model.n
    step = step_function(model, scenario, controller, options, inline)
    xa = ca.SX.sym("xa", 6 * n)
    t = ca.SX.sym("t")
    ins = [ca.SX.sym(step.name_in(i), step.sparsity_in(i)) for i in (2, 3, 4, 5)]
    band = ca.SX.sym("band")
    x, s2, mx, tl = xa[:3 * n], xa[3 * n:4 * n], xa[4 * n:5 * n], xa[5 * n:]
    x_next, tau = step(x, t, *ins)
    e = x[:n] - scenario.desired(t)[0]
    xa_next = ca.vertcat(x_next, s2 + e ** 2, ca.fmax(mx, ca.fabs(tau)),
                         ca.if_else(ca.logic_not(ca.fabs(e) <= band), t, tl))
    return ca.Function(name, [xa, t, *ins, band], [xa_next],
                       ["xa", "t", "p", "gains", "cfg", "noise", "band"], ["xa_next"])

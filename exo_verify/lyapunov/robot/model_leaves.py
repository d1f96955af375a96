"""The leaves of :mod:`.model_bounds`: CasADi expressions built from the model's own Functions.

With q = q_d + e1, dq = dq_d + e2 (the trajectory values q_d, dq_d, ddq_d, dddq_d and the
disturbance time t_dist are inputs), the time derivative along the trajectory is the chain rule
D = d/dq_d . dq_d + d/ddq_d . ddq_d + d/dddq_d . dddq_d (+ d/dt_dist when the disturbance shares
the time).  The directions of the Taylor forms are v = 0 (time), 1..n (e1), n+1..2n (e2); the
Hessian of a leaf X in them has the entries H_00 = D^2 X, H_0w = d(D X)/de_w and
H_vw = d^2 X/de_v de_w (D and d/de commute: e and the trajectory values are independent inputs),
listed for the pairs v <= w in row-major order (:class:`.taylor_forms.Layout`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...simulate.disturbance import disturbance_expr
from ...simulate.scenarios import Scenario
from ...symbolic_model import parameters


def parameter_expr(robot, u):
    """p(u) of ``parameters.perturbed`` with the factors u (3n, SX) as symbols: per link
    m (1 + r_m u_m), com (1 + r_c u_c), inertia (1 + r_I u_I), the same float operations."""
    p0 = np.asarray(parameters.nominal(robot)).reshape(robot.n, parameters.PER_LINK)
    rel = np.column_stack([robot.uncertainty[k] for k in ("mass", "com", "inertia")])
    entries = []
    for i in range(robot.n):
        factor = [1.0 + rel[i, c] * u[3 * i + c] for c in range(3)]
        entries += [p0[i, 0] * factor[0]] + [p0[i, k] * factor[1] for k in (1, 2, 3)]
        entries += [p0[i, k] * factor[2] for k in range(4, 10)]
    return ca.vertcat(*entries)


def plant(model, disturbance: bool, velocity=None) -> tuple:
    """Symbols (q, dq, td, u) and (M(p(u)), M_nom, h(p(u)), h_nom, F) at them; with ``velocity`` (an
    SX symbol), h, h_nom and F are taken at that velocity instead of dq (M does not depend on it)."""
    n, par = model.n, model.parametric
    q, dq, td, u = (ca.SX.sym(name, k) for name, k in (("q", n), ("dq", n), ("td", 1), ("u", 3 * n)))
    v = dq if velocity is None else velocity
    p_u, p0, zero = parameter_expr(model.robot, u), ca.DM(model.p_nominal), ca.DM.zeros(n)
    F = disturbance_expr(td, q, v) if disturbance else ca.SX.zeros(n)
    return (q, dq, td, u), (par.M(q, p_u), par.M(q, p0), par.inverse_dynamics(q, v, zero, p_u),
                            par.inverse_dynamics(q, v, zero, p0), F)


def _u_blocks(x, u):
    """[dX/du_0, ..., dX/du_K-1] side by side (n x K n) for a square X."""
    jac = ca.jacobian(ca.vec(x), u)
    return ca.horzcat(*[ca.reshape(jac[:, k], x.shape[0], x.shape[1]) for k in range(u.shape[0])])


def _u_blocks_wide(x, u):
    """[dX/du_0, ..., dX/du_K-1] side by side for a wide X (n x K n): n x K (K n)."""
    return ca.horzcat(*[ca.reshape(ca.jacobian(ca.vec(x), u[k]), x.shape[0], x.shape[1]) for k in range(u.shape[0])])


def trajectory_function(scenario: Scenario) -> ca.Function:
    """Dense SX Function t -> (q_d, dq_d, ddq_d, dddq_d), each (n, 1), from the scenario."""
    t = ca.SX.sym("t")
    return ca.Function("trajectory", [t], [ca.densify(v) for v in (*scenario.desired(t), scenario.jerk(t))])


def speed_function(model, scenario: Scenario) -> ca.Function:
    """Float Function t -> max_ij |(M_nom^-1 dM_nom/dt)_ij| along the desired trajectory: how fast
    the preconditioned mass matrix turns (it sets the slice widths of the initial partition)."""
    t = ca.SX.sym("t")
    q_d = scenario.desired(t)[0]
    mn = model.parametric.M(q_d, ca.DM(model.p_nominal))
    g = ca.solve(mn, ca.reshape(ca.jacobian(ca.vec(mn), t), model.n, model.n))
    return ca.Function("speed", [t], [ca.mmax(ca.fabs(g))])


def _hessian(x, rate, e):
    """(r c) x P: the Hessian entries of vec(x) in (time, e) for the pairs v <= w (module docstring)."""
    xv = ca.vec(x)
    rx, je = rate(xv), ca.jacobian(xv, e)
    cols = [rate(rx), ca.jacobian(rx, e)] + [ca.jacobian(je[:, i], e[i:]) for i in range(e.shape[0])]
    return ca.horzcat(*cols)


def _velocity_inner(model, c: float, disturbance: bool) -> tuple:
    """Functions (q, dq, td, v, a) -> (g^, g^') and (q, dq, td, v, a, u) -> (dh^/du, dh^'/du) with
    h, h_nom, F taken at the desired velocity v: g^ = (1 - c) h_nom(q, v) + F(t, q, v) and its
    derivative along q' = dq, v' = a (= ddq_d), t' = 1 (docs/robot_level.md, section 9)."""
    n = model.n
    v, a = ca.SX.sym("v", n), ca.SX.sym("a", n)
    (q, dq, td, u), (_, _, h, hn, F) = plant(model, disturbance, v)

    def rate(x):
        return ca.jtimes(x, q, dq) + ca.jtimes(x, v, a)

    nominal = [(1 - c) * hn + F, (1 - c) * rate(hn) + ca.jacobian(F, td) + rate(F)]
    uncertain = [ca.jacobian(h, u), ca.jacobian(rate(h), u)]
    return (ca.Function("velocity_inner", [q, dq, td, v, a], nominal),
            ca.Function("velocity_uncertain_inner", [q, dq, td, v, a, u], uncertain))


def leaf_functions(model, compensation: bool, disturbance: bool, shared: bool, velocity_in_e2: bool = False) -> dict:
    """SX Functions of the trajectory values (q_d, dq_d, ddq_d, dddq_d), t_dist, e1, e2 [, u]:

    ``nominal``: M_nom, M_nom' (= dM_nom/dq dq), g = (1 - c) h_nom + F, g_s = (1 - c) h_nom' +
    dF/dt_dist + dF/dq dq, g_v = (1 - c) dh_nom/ddq + dF/ddq; ``jacobian``: their [D X, dX/de1,
    dX/de2] ((r c) x (1 + 2n)); ``hessian``: their Hessians ((r c) x P); ``uncertain`` (+ u): the
    u-Jacobians [dM'/du_k], dh/du, dh'/du, [d(dh/ddq)/du_k]; ``uncertain_rate``: their D; ``mass``
    (+ u): [dM/du_k] (n x K n) and its D; ``mass_second``: D^2 [dM/du_k]; ``mass_hessian``:
    [d^2 M/du_k du_l] (n x K K n); ``mass_shift`` (+ u): M(p(u)) - M_nom and its D;
    ``mass_shift_second``: its D^2 (:mod:`.mass_ratio`).  With ``velocity_in_e2`` g, g_s, dh/du and dh'/du are those of
    :func:`_velocity_inner` (at the desired velocity; g_s then holds the whole derivative of g^),
    while g_v and d(dh/ddq)/du stay at the true velocity (they bound the e2 equation's coefficient)."""
    n, c = model.n, float(compensation)
    (q, dq, td, u), (M, Mn, h, hn, F) = plant(model, disturbance)
    nominal = [Mn, ca.jtimes(Mn, q, dq), (1 - c) * hn + F,
               (1 - c) * ca.jtimes(hn, q, dq) + ca.jacobian(F, td) + ca.jtimes(F, q, dq),
               (1 - c) * ca.jacobian(hn, dq) + ca.jacobian(F, dq)]
    uncertain = [_u_blocks(ca.jtimes(M, q, dq), u), ca.jacobian(h, u),
                 ca.jacobian(ca.jtimes(h, q, dq), u), _u_blocks(ca.jacobian(h, dq), u)]
    qd, dqd, ddqd, jd, e1, e2 = (ca.SX.sym(name, n) for name in ("q_d", "dq_d", "ddq_d", "dddq_d", "e1", "e2"))
    t_d = ca.SX.sym("t_dist")
    args = (qd + e1, dqd + e2, t_d)
    z = ca.vertcat(qd, dqd, ddqd, t_d)
    v = ca.vertcat(dqd, ddqd, jd, ca.DM(1.0 if shared else 0.0))

    def rate(x):
        return ca.jtimes(x, z, v)

    nom = list(ca.Function("nominal_inner", [q, dq, td], nominal)(*args))
    unc = list(ca.Function("uncertain_inner", [q, dq, td, u], uncertain)(*args, u))
    if velocity_in_e2:
        vel_nom, vel_unc = _velocity_inner(model, c, disturbance)
        nom[2:4] = vel_nom(*args, dqd, ddqd)
        unc[1:3] = vel_unc(*args, dqd, ddqd, u)
    jm = ca.Function("mass_inner", [q, u], [_u_blocks(M, u)])(args[0], u)
    shift = ca.Function("shift_inner", [q, u], [M - Mn])(args[0], u)
    ins, opts, e = [qd, dqd, ddqd, jd, t_d, e1, e2], {"cse": True}, ca.vertcat(e1, e2)

    def fn(name, extra, outs):
        return ca.Function(name, ins + extra, [ca.densify(x) for x in outs], opts)

    jac = [ca.horzcat(ca.vec(rate(x)), ca.jacobian(ca.vec(x), e)) for x in nom]
    return {"nominal": fn("nominal_leaves", [], nom), "jacobian": fn("nominal_jacobian", [], jac),
            "hessian": fn("nominal_hessian", [], [_hessian(x, rate, e) for x in nom]),
            "uncertain": fn("uncertain_leaves", [u], unc),
            "uncertain_rate": fn("uncertain_rate", [u], [rate(x) for x in unc]),
            "mass": fn("mass_u_jacobian", [u], [jm, rate(jm)]),
            "mass_second": fn("mass_u_second", [u], [rate(rate(jm))]),
            "mass_hessian": fn("mass_u_hessian", [u], [_u_blocks_wide(jm, u)]),
            "mass_shift": fn("mass_shift", [u], [shift, rate(shift)]),
            "mass_shift_second": fn("mass_shift_second", [u], [rate(rate(shift))])}


def sample_function(model, scenario: Scenario, compensation: bool, disturbance: bool, shared: bool,
                    velocity_in_e2: bool = False) -> ca.Function:
    """Float Function (t, t_dist, e1, e2, e3, u0, u) -> (B, delta_rest) from the printed formulas
    (solve, not formula (D)): the independent float path of the sampled maxima.  With
    ``velocity_in_e2`` e3 takes a at the desired velocity, and a third output is M^-1 dg/d(dq) at the
    true state (the coefficient whose magnitude bounds the e2 equation's velocity term)."""
    n, c = model.n, float(compensation)
    (q, dq, td, u), (M, Mn, h, hn, F) = plant(model, disturbance)
    W, u0 = ca.SX.sym("W", n), ca.SX.sym("u0", n)
    B = ca.solve(M, Mn)
    vel, acc = ca.SX.sym("v", n), ca.SX.sym("a", n)
    if velocity_in_e2:
        (q2, _, td2, u2), (_, _, h2, hn2, F2) = plant(model, disturbance, vel)
        g = ca.Function("at_velocity", [q2, td2, vel, u2], [h2 + F2 - c * hn2])(q, td, vel, u)
    else:
        g = h + F - c * hn
    L = ca.solve(Mn, M @ W + g)
    ddq = B @ u0 + W

    def rate(x):
        out = ca.jtimes(x, q, dq) + ca.jacobian(x, td)
        return out + (ca.jtimes(x, vel, acc) if velocity_in_e2 else ca.jtimes(x, dq, ddq))

    outs = [B, ca.solve(M, ca.jtimes(Mn, q, dq) @ L - ca.jtimes(M, q, dq) @ W - rate(g))]
    if velocity_in_e2:
        outs.append(ca.solve(M, ca.jacobian(h + F - c * hn, dq)))
    inner = ca.Function("printed", [q, dq, td, u, W, u0, vel, acc], outs)
    t, t_d, e1, e2, e3 = ca.SX.sym("t"), ca.SX.sym("t_dist"), ca.SX.sym("e1", n), ca.SX.sym("e2", n), ca.SX.sym("e3", n)
    q_d, dq_d, ddq_d = scenario.desired(t)
    res = inner(q_d + e1, dq_d + e2, t if shared else t_d, u, e3 + ddq_d, u0, dq_d, ddq_d)
    return ca.Function("printed_bounds", [t, t_d, e1, e2, e3, u0, u], [res[0], res[1] - scenario.jerk(t), *res[2:]])

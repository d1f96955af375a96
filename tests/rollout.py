"""Helpers of the robot-level derivative tests: the plant's symbols, random states near the desired
trajectory, and the derivative of a quantity along the motion by finite differences of an RK4 rollout
(the independent check of the derivative formulas of the robot-level error systems)."""

from types import SimpleNamespace

import casadi as ca
import numpy as np

from exo_verify.lyapunov.robot import model_leaves as ml


def plant_symbols(model):
    """Symbols t, q, dq, L, u0, u (n joints, 3 n factors) and the plant's M(p(u)), M_nom, p(u), p_nom."""
    n = model.n
    t, q, dq, L, u0 = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("L", n), ca.SX.sym("u0", n)
    u = ca.SX.sym("u", 3 * n)
    par, p0 = model.parametric, ca.DM(model.p_nominal)
    p = ml.parameter_expr(model.robot, u)
    return SimpleNamespace(t=t, q=q, dq=dq, L=L, u0=u0, u=u, par=par, p0=p0, p=p, zero=ca.DM.zeros(n),
                           M=par.M(q, p), Mn=par.M(q, p0))


def rk4(f, t, x, step):
    """One classical Runge-Kutta step of x' = f(t, x)."""
    k1 = f(t, x)
    k2 = f(t + step / 2, x + step / 2 * k1)
    k3 = f(t + step / 2, x + step / 2 * k2)
    k4 = f(t + step, x + step * k3)
    return x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def central_rate(quantity, acceleration, t0, x0, n, step=1e-4):
    """(quantity(t0 + h, x(t0 + h)) - quantity(t0 - h, x(t0 - h))) / 2h along q'' = acceleration(t, q, dq)
    from x0 = (q, dq) (n joints each); quantity and acceleration take (t, q, dq) and return arrays."""
    def f(t, x):
        return np.concatenate([x[n:], np.asarray(acceleration(t, x[:n], x[n:])).ravel()])

    ends = [(t0 + step, rk4(f, t0, x0, step)), (t0 - step, rk4(f, t0, x0, -step))]
    values = [np.asarray(quantity(t, x[:n], x[n:])).ravel() for t, x in ends]
    return (values[0] - values[1]) / (2 * step)


def random_states(scenario, seed, count=20):
    """``count`` tuples (t, e1, e2, L, u0, u, args) of random states near the desired trajectory of a
    5-joint scenario, args = (t, q_d + e1, dq_d + e2, L, u0, u) for Functions of (t, q, dq, L, u0, u)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        t = rng.uniform(0, 2 * np.pi)
        q_d, dq_d, _ = (np.asarray(v).ravel() for v in scenario.desired(t))
        e1, e2 = rng.uniform(-0.1, 0.1, 5), rng.uniform(-0.3, 0.3, 5)
        L, u0, u = rng.uniform(-20, 20, 5), rng.uniform(-10, 10, 5), rng.uniform(-1, 1, 15)
        yield t, e1, e2, L, u0, u, (t, q_d + e1, dq_d + e2, L, u0, u)

"""The Delta this robot produces: a bound on |d/dt| of the lumped perturbation of eq. 9.

Definition (what is computed).  With the torque of eq. 7, tau = M_nom(q) u (optionally
+ C_nom dq + G_nom), the true plant (eq. 1-2, parameters p, F_ext of eq. 31) gives

    ddq = M(q; p)^-1 (tau - C(q, dq; p) dq - G(q; p) - F_ext(t, q, dq)),

so eq. 8 holds with f = ddq - u (this is f of eq. 6 with zeta of eq. 4), and the error
system of eq. 9 is e2' = u + phi with the lumped perturbation

    phi_j = f_j - ddq_d_j           (gravity, Coriolis, coupling, model error, disturbance,
                                      desired acceleration).

Along the scenario's desired trajectory (e1 = e2 = 0, the sliding set, where the
integral state L must equal -phi), ddq = ddq_d and u equals the equivalent control

    u_eq(t; p) = M_nom(q_d)^-1 [M(q_d; p) ddq_d + C(q_d, dq_d; p) dq_d + G(q_d; p)
                                + F_ext(t, q_d, dq_d) - c (C_nom dq_d + G_nom)]

(c = 1 with nominal compensation, else 0), so phi = -u_eq and

    Delta_j = max over t in the 1 kHz sample grid and over the plants of |d u_eq_j / dt|,

d/dt taken exactly by CasADi's algorithmic differentiation along (q_d, dq_d, ddq_d,
dddq_d)(t).  The plants are the nominal one and ``n_plants`` drawn uniformly from the
robot file's uncertainty block (eq. 2).  Unit: rad/s^3.

What it does not cover (stated in the basis string): the transient from q(0) to the
trajectory (where the errors, and through the model error the control, enter phi),
the sample-and-hold of the torque, and plants outside the sampled set.  It is an
estimate from samples, not a proven bound.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..defaults import SAMPLE_PERIOD
from .disturbance import disturbance_expr
from .scenarios import DEFAULT_DURATION, get_scenario


def perturbation_rate_function(model, scenario, compensation: bool = False,
                               disturbance: bool = True) -> ca.Function:
    """``dphi(t, p) -> (phi, dphi_dt)``: phi = -u_eq and its time derivative (n, 1) on the desired trajectory."""
    n, n_p = model.n, len(model.p_nominal)
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", n_p)
    q, dq, ddq = scenario.desired(t)
    par = model.parametric
    tau = par.inverse_dynamics(q, dq, ddq, p)
    if disturbance:
        tau = tau + disturbance_expr(t, q, dq)
    if compensation:
        tau = tau - model.inverse_dynamics(q, dq, ca.DM.zeros(n))
    phi = -ca.solve(model.M(q), tau)
    dphi = ca.jacobian(phi, t)
    return ca.Function("perturbation_rate", [t, p], [phi, dphi], ["t", "p"], ["phi", "dphi_dt"])


def _scan_function(rate: ca.Function, n_t: int) -> ca.Function:
    """``scan(t, p) -> max_k |dphi/dt(t_k, p)|`` per joint, t of shape (1, n_t)."""
    t = ca.MX.sym("t", 1, n_t)
    p = ca.MX.sym("p", rate.size1_in(1))
    _, d = rate.map(n_t)(t, ca.repmat(p, 1, n_t))
    worst = ca.vertcat(*[ca.mmax(ca.fabs(d[j, :])) for j in range(d.shape[0])])
    return ca.Function(f"delta_scan_{n_t}", [t, p], [worst], ["t", "p"], ["delta"])


def estimate_delta(model=None, scenario="tracking", n_plants: int = 100, duration: float = DEFAULT_DURATION,
                   seed: int = 0, h: float = SAMPLE_PERIOD, compensation: bool = False, disturbance: bool = True,
                   progress=None) -> tuple:
    """Estimate Delta_j (rad/s^3) per joint, worst over sampled plants (see the module docstring).

    Parameters
    ----------
    model : Model, optional (default: the shipped 5-DOF exoskeleton)
    scenario : str or Scenario
    n_plants : int   plants drawn from the uncertainty set (plus the nominal plant)
    duration : float s of the desired trajectory scanned, at the sample period ``h``
    seed : int       seed of the plant sampling
    compensation, disturbance : bool   the loop's options (default: eq. 7 torque, eq. 31 on)

    Returns
    -------
    deltas : ndarray (n_joints,)
    basis : str      one line: what the estimate rests on
    """
    from ..compile_cache import compile_functions
    from ..symbolic_model import build_model

    model = build_model() if model is None else model
    sc = get_scenario(scenario, model.n) if isinstance(scenario, str) else scenario
    n_t = int(round(duration / h)) + 1
    t_grid = (np.arange(n_t) * h).reshape(1, -1)
    t0 = time.perf_counter()
    scan = _scan_function(perturbation_rate_function(model, sc, compensation, disturbance), n_t)
    scan = compile_functions([scan], name=f"delta_{sc.name.replace('-', '_')}_{int(compensation)}"
                             f"{int(disturbance)}")[scan.name()]
    plants = model.p_nominal.reshape(1, -1)
    if n_plants > 0:
        plants = np.vstack([plants, model.sample_parameters(np.random.default_rng(seed), int(n_plants))])
    worst = np.zeros(model.n)
    chunk = 16
    for i in range(0, len(plants), chunk):
        block = plants[i:i + chunk].T
        res = np.asarray(scan.map(block.shape[1], "thread", 2)(t_grid, block))
        worst = np.maximum(worst, res.max(axis=1))
        if progress is not None:
            progress(min(i + chunk, len(plants)), len(plants))
    basis = (f"max |d phi/dt| on the desired trajectory of '{sc.name}' on {model.robot.label} "
             f"(e = 0, phi = -u_eq of eq. 9), "
             f"{duration:g} s at {1 / h:g} Hz, over the nominal plant and {n_plants} plants sampled from the "
             f"uncertainty set (seed {seed}); torque {'M_nom u + C_nom dq + G_nom' if compensation else 'M_nom u'}, "
             f"disturbance eq. 31 {'on' if disturbance else 'off'}; excludes the transient and the torque hold; "
             f"an estimate from samples, not a proven bound ({time.perf_counter() - t0:.1f} s)")
    return worst, basis


def estimated_on(model, scenario: str = "tracking") -> dict:
    """The robot and scenario an estimate of Delta rests on, for a JSON report."""
    robot = model.robot
    return {"robot": robot.name, "robot_file": None if robot.is_shipped else robot.source,
            "shipped": robot.is_shipped, "scenario": scenario}

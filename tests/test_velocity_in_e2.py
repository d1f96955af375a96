"""The formulation with the velocity terms in the e2 equation (docs/robot_level.md, section 9):
its e3 and delta identities against an independent derivation, finite differences along a
rollout, and the rigorous bounds (delta, the velocity coefficient G) against samples."""

import casadi as ca
import numpy as np
import pytest
from rollout import central_rate, plant_symbols, random_states

from exo_verify.lyapunov.robot import model_leaves as ml
from exo_verify.lyapunov.robot.model_bounds import ModelRegion, model_bounds
from exo_verify.simulate.disturbance import disturbance_expr
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import build_model

pytestmark = pytest.mark.xdist_group("velocity_in_e2")

REGION = ModelRegion.uniform(5, 1e-3, 1e-2, 1.0, 10.0)


@pytest.fixture(scope="module")
def model():
    return build_model()


def _functions(model, scenario, compensation: bool):
    """Functions of (t, q, dq, L, u0, u), written here from the plant alone: e3 = B L + a(q, dq_d, t)
    - ddq_d, its derivative along the motion with L' = 0, e2' - (B u0 + e3), the velocity
    coefficient M^-1 dg/d(dq) and ddq."""
    c = float(compensation)
    s = plant_symbols(model)
    t, q, dq, L, u0, u, par, p0, zero, p, M, Mn = (s.t, s.q, s.dq, s.L, s.u0, s.u, s.par, s.p0, s.zero, s.p, s.M,
                                                   s.Mn)
    q_d, dq_d, ddq_d = scenario.desired(t)

    def g_at(v):   # h + F - c h_nom at velocity v
        return (par.inverse_dynamics(q, v, zero, p) + disturbance_expr(t, q, v)
                - c * par.inverse_dynamics(q, v, zero, p0))

    B = ca.solve(M, Mn)
    ddq = B @ (u0 + L) - ca.solve(M, g_at(dq))
    e3 = B @ L - ca.solve(M, g_at(dq_d)) - ddq_d
    rate = ca.jacobian(e3, t) + ca.jtimes(e3, q, dq) + ca.jtimes(e3, dq, ddq)
    rest = (ddq - ddq_d) - (B @ u0 + e3)
    coeff = ca.solve(M, ca.jacobian(g_at(dq), dq))
    args = [t, q, dq, L, u0, u]
    return {k: ca.Function(k, args, [v]) for k, v in
            (("e3", e3), ("rate", rate), ("rest", rest), ("coeff", coeff), ("ddq", ddq))}


@pytest.mark.slow
@pytest.mark.parametrize("compensation", [False, True])
def test_delta_and_velocity_term_against_an_independent_derivation(model, compensation):
    sc = get_scenario("tracking")
    f = _functions(model, sc, compensation)
    printed = ml.sample_function(model, sc, compensation, True, True, velocity_in_e2=True)
    for t, e1, e2, L, u0, u, args in random_states(sc, 21):
        e3 = np.asarray(f["e3"](*args)).ravel()
        rate = np.asarray(f["rate"](*args)).ravel()
        _, delta, coeff = printed(t, t, e1, e2, e3, u0, u)
        scale = 1.0 + np.max(np.abs(rate))
        assert np.max(np.abs(np.asarray(delta).ravel() - rate)) <= 1e-9 * scale
        # the e2 equation's rest is the velocity term a(q, dq) - a(q, dq_d): no u0, no L in it
        rest = np.asarray(f["rest"](*args)).ravel()
        rest_other = np.asarray(f["rest"](*args[:3], 2 * L, -u0, u)).ravel()
        assert np.max(np.abs(rest - rest_other)) <= 1e-9 * (1 + np.max(np.abs(rest)))
        coeff = np.asarray(coeff)
        assert np.max(np.abs(coeff - np.asarray(f["coeff"](*args)))) <= 1e-9 * (1 + np.max(np.abs(coeff)))


def test_e3_rate_against_finite_differences_along_a_rollout(model):
    sc = get_scenario("tracking")
    f = _functions(model, sc, False)
    rng = np.random.default_rng(22)
    L, u0, u = rng.uniform(-5, 5, 5), rng.uniform(-3, 3, 5), rng.uniform(-1, 1, 15)
    t0 = 0.7
    q_d, dq_d, _ = (np.asarray(v).ravel() for v in sc.desired(t0))
    x0 = np.concatenate([q_d - 0.01, dq_d + 0.03])

    fd = central_rate(lambda t, q, dq: f["e3"](t, q, dq, L, u0, u), lambda t, q, dq: f["ddq"](t, q, dq, L, u0, u),
                      t0, x0, 5)
    rate = np.asarray(f["rate"](t0, x0[:5], x0[5:], L, u0, u)).ravel()
    assert np.max(np.abs(fd - rate)) <= 1e-5 * (1 + np.max(np.abs(rate)))


@pytest.mark.slow
@pytest.mark.parametrize("scale", [0.1])
def test_bounds_contain_the_samples_and_do_not_grow_with_the_feedback(model, scale):
    r = model_bounds(model, "tracking", REGION, uncertainty_scale=scale, budget=64, n_samples=400,
                     velocity_in_e2=True)
    assert r.established and r.velocity is not None
    assert np.all(r.sampled_delta_rest <= r.delta_rest)
    assert np.all(r.sampled_velocity <= r.velocity + 1e-12)
    assert "desired velocity" in r.basis
    # the feedback u0 enters the e2 equation only: a hundred times more of it changes no delta bound
    wide = ModelRegion(REGION.e1_max, REGION.e2_max, REGION.e3_max, tuple(100 * v for v in REGION.u0_max))
    r2 = model_bounds(model, "tracking", wide, uncertainty_scale=scale, budget=64, n_samples=0,
                      velocity_in_e2=True)
    np.testing.assert_allclose(r2.delta_rest, r.delta_rest, rtol=1e-12)

"""Model bounds of the robot-level error system: the delta identity, bounds against samples,
exactness without uncertainty, monotonicity in the region, unusable input."""

import casadi as ca
import numpy as np
import pytest
from rollout import central_rate, plant_symbols, random_states

from exo_verify.errors import InputError
from exo_verify.lyapunov.robot import model_leaves as ml
from exo_verify.lyapunov.robot.model_bounds import ModelBounds, ModelRegion, model_bounds
from exo_verify.simulate.disturbance import disturbance_expr
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import build_model

SMALL = ModelRegion.uniform(5, 1e-3, 1e-2, 10.0, 10.0)
BUDGET = 128


@pytest.fixture(scope="module")
def model():
    return build_model()


def _e3_rate_functions(model, scenario, compensation: bool):
    """(e3, its derivative along the motion with L' = 0, formula (D)) as Functions of
    (t, q, dq, L, u0, u), written here independently of the package's expressions."""
    c = float(compensation)
    s = plant_symbols(model)
    t, q, dq, L, u0, u, par, p0, zero, p, M, Mn = (s.t, s.q, s.dq, s.L, s.u0, s.u, s.par, s.p0, s.zero, s.p, s.M,
                                                   s.Mn)
    h, hn = par.inverse_dynamics(q, dq, zero, p), par.inverse_dynamics(q, dq, zero, p0)
    F = disturbance_expr(t, q, dq)
    q_d, dq_d, ddq_d = scenario.desired(t)
    B = ca.solve(M, Mn)
    a = ca.solve(M, c * hn - h - F)
    e3 = B @ L + a - ddq_d
    ddq = B @ (u0 + L) + a
    rate = ca.jacobian(e3, t) + ca.jtimes(e3, q, dq) + ca.jtimes(e3, dq, ddq)
    # formula (D): K = M_nom' E - Delta M', g = h + F - c h_nom
    Mnd, Md = ca.jtimes(Mn, q, dq), ca.jtimes(M, q, dq)
    E = ca.solve(Mn, M - Mn)
    K = Mnd @ E - (Md - Mnd)
    g = h + F - c * hn
    g_s, g_v = ca.jacobian(g, t) + ca.jtimes(g, q, dq), ca.jacobian(g, dq)
    W = e3 + ddq_d
    formula_d = ca.solve(M, (K - g_v) @ W - g_v @ B @ u0 + Mnd @ ca.solve(Mn, g) - g_s) - scenario.jerk(t)
    args = [t, q, dq, L, u0, u]
    return (ca.Function("e3", args, [e3]), ca.Function("rate", args, [rate]), ca.Function("D", args, [formula_d]),
            ca.Function("ddq", args, [ddq]))


@pytest.mark.parametrize("compensation", [False, True])
def test_delta_rest_identity_against_the_derivative_of_e3(model, compensation):
    sc = get_scenario("tracking")
    e3_f, rate_f, d_f, _ = _e3_rate_functions(model, sc, compensation)
    printed = ml.sample_function(model, sc, compensation, True, True)
    for t, e1, e2, _, u0, u, args in random_states(sc, 11):
        e3 = np.asarray(e3_f(*args)).ravel()
        rate = np.asarray(rate_f(*args)).ravel()
        b, delta = printed(t, t, e1, e2, e3, u0, u)
        scale = 1.0 + np.max(np.abs(rate))
        assert np.max(np.abs(np.asarray(delta).ravel() - rate)) <= 1e-9 * scale
        assert np.max(np.abs(np.asarray(d_f(*args)).ravel() - rate)) <= 1e-9 * scale


def test_delta_rest_against_finite_differences_along_a_rollout(model):
    sc = get_scenario("tracking")
    e3_f, rate_f, _, ddq_f = _e3_rate_functions(model, sc, False)
    rng = np.random.default_rng(12)
    L, u0, u = rng.uniform(-5, 5, 5), rng.uniform(-3, 3, 5), rng.uniform(-1, 1, 15)
    t0 = 1.3
    q_d, dq_d, _ = (np.asarray(v).ravel() for v in sc.desired(t0))
    x0 = np.concatenate([q_d + 0.01, dq_d - 0.02])

    fd = central_rate(lambda t, q, dq: e3_f(t, q, dq, L, u0, u), lambda t, q, dq: ddq_f(t, q, dq, L, u0, u), t0, x0, 5)
    rate = np.asarray(rate_f(t0, x0[:5], x0[5:], L, u0, u)).ravel()
    assert np.max(np.abs(fd - rate)) <= 1e-5 * (1 + np.max(np.abs(rate)))


def _assert_contains_samples(r: ModelBounds):
    """Samples are float evaluations of the printed formulas: they may pass an exact bound only by
    their own rounding error (B = I exactly at scale 0, where the float solve gives 1 +- 1e-16 and
    couplings of 1e-13)."""
    assert r.established and r.n_samples > 0
    tol = 1e-11
    assert np.all(r.b_lo <= r.sampled_b_lo + tol) and np.all(r.sampled_b_hi <= r.b_hi + tol)
    assert np.all(r.sampled_coupling <= r.coupling + tol)
    assert np.all(r.sampled_delta_rest <= r.delta_rest)
    assert np.all(np.diag(r.coupling) == 0)


@pytest.mark.slow
@pytest.mark.parametrize("scale", [0.0, 0.1, 1.0])
def test_bounds_contain_the_sampled_maxima(model, scale):
    r = model_bounds(model, "tracking", SMALL, uncertainty_scale=scale, budget=BUDGET)
    _assert_contains_samples(r)
    assert set(r.seconds) >= {"build", "plan", "leaves", "algebra", "samples", "total"}
    assert "interval" in r.basis and r.n_boxes >= 64
    if scale == 0.0:
        assert np.all(r.coupling == 0.0)
        assert np.all(np.abs(r.b_lo - 1.0) <= 4e-16) and np.all(np.abs(r.b_hi - 1.0) <= 4e-16)
    else:
        assert np.all(r.coupling[~np.eye(5, dtype=bool)] > 0)
        assert np.all(r.b_lo < 1.0) and np.all(r.b_hi > 1.0)


@pytest.mark.slow
def test_bounds_are_monotone_in_the_region(model):
    regions = [ModelRegion.uniform(5, 0.0, 0.0, 0.0, 0.0), SMALL,
               ModelRegion(SMALL.e1_max, SMALL.e2_max, (20.0,) * 5, SMALL.u0_max),
               ModelRegion.uniform(5, 3e-3, 3e-2, 20.0, 15.0)]
    results = [model_bounds(model, "tracking", reg, uncertainty_scale=0.1, budget=BUDGET, n_samples=0)
               for reg in regions]
    for small, big in zip(results, results[1:]):
        assert np.all(big.b_lo <= small.b_lo) and np.all(small.b_hi <= big.b_hi)
        assert np.all(small.coupling <= big.coupling) and np.all(small.delta_rest <= big.delta_rest)
    assert np.all(results[-1].delta_rest > results[0].delta_rest)


def test_piecewise_scenario_with_compensation_contains_the_samples(model):
    r = model_bounds(model, "shoulder-rotation", SMALL, uncertainty_scale=0.1, compensation=True, budget=64,
                     n_samples=1000)
    _assert_contains_samples(r)
    assert "independent" in r.basis


@pytest.mark.parametrize("change, message", [
    (dict(region=ModelRegion.uniform(5, -1e-3, 0.0, 0.0, 0.0)), "e1_max"),
    (dict(region=ModelRegion.uniform(5, 0.0, float("nan"), 0.0, 0.0)), "e2_max"),
    (dict(region=ModelRegion((1.0,) * 4, (0.0,) * 5, (0.0,) * 5, (0.0,) * 5)), "one per joint"),
    (dict(scenario="swimming"), "unknown scenario"),
    (dict(uncertainty_scale=-0.1), "uncertainty_scale"),
    (dict(uncertainty_scale=float("nan")), "uncertainty_scale"),
    (dict(budget=2), "budget"),
])
def test_unusable_input_gives_one_line(model, change, message):
    args = dict(scenario="tracking", region=SMALL, uncertainty_scale=0.1)
    args.update(change)
    with pytest.raises(InputError, match=message) as err:
        model_bounds(model, args.pop("scenario"), args.pop("region"), **args)
    assert "\n" not in str(err.value)

"""The closed loop: integrator accuracy, convergence on the exact model, the Delta estimate."""

import numpy as np
import pytest

from exo_verify.errors import InputError
from exo_verify.gains import load_gains
from exo_verify.simulate.delta import estimate_delta, perturbation_rate_function
from exo_verify.simulate.loop import LoopOptions, simulate
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import build_model

EXAMPLES = {"3sta": "examples/gains/table1_3sta.yaml", "dic": "examples/gains/table1_dic.yaml",
            "ntsmc": "examples/gains/table2_ntsmc.yaml"}


@pytest.fixture(scope="module")
def model():
    return build_model()


def _gains(controller):
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1]
    return load_gains(root / EXAMPLES[controller]).gains


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["3sta", "dic", "ntsmc"])
def test_fixed_step_and_adaptive_integration_agree(model, controller):
    """RK4 (compiled) vs CVODES and IDAS (tol 1e-10) on a perturbed plant with the disturbance, 2 s
    (the transient, where the states move fastest; the full 10 s agree to about 2e-7 as well)."""
    sc = get_scenario("tracking")
    p = model.sample_parameters(np.random.default_rng(1), 1)[0]
    g = _gains(controller)
    a = simulate(model, sc, controller, g, p, duration=2.0)
    for integ in ("cvodes", "idas"):
        b = simulate(model, sc, controller, g, p, duration=2.0, options=LoopOptions(integrator=integ))
        assert np.max(np.abs(a.q - b.q)) < 1e-6
        assert np.max(np.abs(a.dq - b.dq)) < 1e-6
        # torque relative 1e-5: a sign() of the controller can flip one sample apart when the states
        # differ by ~1e-8 near a switching instant (the integral state then differs by k3 h for a sample)
        assert np.max(np.abs(a.tau - b.tau)) < 1e-5 * np.max(np.abs(a.tau))


# NTSMC: the Table 2 gains (k1 = 1, k2 = 0.01) leave errors of ~0.01-0.08 rad on our model at 1 kHz
# (the torque hold alone perturbs the light distal links; NTSMC has no integral action), so the
# convergence check uses stiffer NTSMC gains.
STIFF_NTSMC = {"rho": 0.2, "k1": 50.0, "k2": 20.0, "omega1": 0.75, "omega2": 1.25}


@pytest.mark.parametrize("controller", ["3sta", "dic", "ntsmc"])
def test_exact_model_nominal_compensation_converges(model, controller):
    """Exact model, no disturbance, nominal compensation: |e| < 1e-3 rad over the last 2 s of 20 s."""
    g = STIFF_NTSMC if controller == "ntsmc" else _gains(controller)
    opts = LoopOptions(compensation=True, disturbance=False)
    r = simulate(model, get_scenario("tracking"), controller, g, None, duration=20.0, options=opts)
    tail = np.abs(r.e[r.t >= 18.0])
    assert tail.max() < 1e-3, tail.max(axis=0)
    assert np.abs(r.e[0]).max() > 0.5  # it did start far away


def test_dic_without_compensation_is_worse(model):
    """The option changes the torque: without compensation gravity must be learnt by L."""
    g = _gains("3sta")
    sc = get_scenario("tracking")
    a = simulate(model, sc, "3sta", g, None, duration=3.0, options=LoopOptions(compensation=True, disturbance=False))
    b = simulate(model, sc, "3sta", g, None, duration=3.0, options=LoopOptions(disturbance=False))
    assert not np.allclose(a.tau, b.tau)


def test_torque_limit_is_respected(model):
    r = simulate(model, get_scenario("tracking"), "dic", _gains("dic"), None, duration=1.0,
                 options=LoopOptions(torque_limit=2.0))
    assert np.max(np.abs(r.tau)) <= 2.0 + 1e-12
    assert np.max(np.abs(r.tau)) == pytest.approx(2.0)


def test_bad_options_are_input_errors(model):
    with pytest.raises(InputError):
        simulate(model, get_scenario("tracking"), "dic", _gains("dic"), duration=-1.0)
    with pytest.raises(InputError):
        LoopOptions(integrator="euler").check()
    with pytest.raises(InputError, match="3 values for a robot with 5"):
        simulate(model, get_scenario("tracking"), "dic", {"k1": [1, 2, 3], "k2": 1.0, "k3": 1.0}, duration=0.01)


def test_delta_exact_model_is_the_desired_jerk(model):
    """Nominal plant only, compensation, no disturbance: phi = -ddq_d, so Delta = max |dddq_d| = 1 for eq. 30."""
    d, basis = estimate_delta(model, "tracking", n_plants=0, duration=2 * np.pi, compensation=True,
                              disturbance=False)
    np.testing.assert_allclose(d, 1.0, atol=1e-6)
    assert "tracking" in basis and "not a proven bound" in basis


def test_delta_derivative_matches_finite_differences(model):
    f = perturbation_rate_function(model, get_scenario("reaching"))
    p = model.sample_parameters(np.random.default_rng(3), 1)[0]
    for t in (0.3, 1.7, 4.1):
        h = 1e-6
        fd = (np.asarray(f(t + h, p)[0]) - np.asarray(f(t - h, p)[0])) / (2 * h)
        np.testing.assert_allclose(np.asarray(f(t, p)[1]), fd, rtol=1e-5, atol=1e-5)


def test_delta_grows_with_the_uncertainty(model):
    d0, _ = estimate_delta(model, "shoulder-rotation", n_plants=0, duration=4.0)
    d1, _ = estimate_delta(model, "shoulder-rotation", n_plants=8, duration=4.0)
    assert np.all(d1 >= d0) and d1.shape == (5,)


def test_measurement_options_change_the_run_and_are_reproducible(model):
    sc, g = get_scenario("tracking"), _gains("dic")
    clean = simulate(model, sc, "dic", g, None, duration=0.3)
    opts = LoopOptions(quantisation=1e-3, noise_std=(1e-4, 1e-3), seed=7)
    a = simulate(model, sc, "dic", g, None, duration=0.3, options=opts)
    b = simulate(model, sc, "dic", g, None, duration=0.3, options=opts)
    assert not np.allclose(a.tau, clean.tau)
    np.testing.assert_array_equal(a.tau, b.tau)


def test_monte_carlo_metrics_match_the_time_series_metrics(model):
    """The in-rollout accumulators of the Monte Carlo equal metrics.py on the full series."""
    from exo_verify.gains import gains_from_dict
    from exo_verify.simulate import metrics as mt
    from exo_verify.simulate.experiments import monte_carlo

    gs = gains_from_dict({"controller": "3sta", "gains": {k: v.tolist() for k, v in _gains("3sta").items()}})
    mc = monte_carlo(gs, 3, "reaching", model, duration=0.6, seed=11, band=0.2, progress=False, chunk=2)
    plants = model.sample_parameters(np.random.default_rng(11), 3)
    for i in range(3):
        r = simulate(model, get_scenario("reaching"), "3sta", gs.gains, plants[i], duration=0.6)
        np.testing.assert_allclose(mc.rmse[i], mt.rmse(r.e), rtol=1e-12)
        np.testing.assert_allclose(mc.max_tau[i], mt.max_abs(r.tau), rtol=1e-12)
        np.testing.assert_allclose(mc.settling_time[i], mt.settling_time(r.t, r.e, 0.2), atol=1e-12)

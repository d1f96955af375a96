"""The compiled rk4 rollout (the step generated to C, run by a C loop, :mod:`exo_verify.simulate.rollout_c`)
gives the numbers of the reference graphs: ``mapaccum`` / ``fold`` over the fully inlined step
(the rollout as it was compiled before the C loop), evaluated in CasADi's virtual machine."""

import casadi as ca
import numpy as np
import pytest

from exo_verify.compile_cache import call_numpy
from exo_verify.gains import load_gains
from exo_verify.simulate.loop import (
    LoopOptions,
    compiled_rollout,
    metrics_rollout_function,
    rollout_args,
    rollout_function,
    simulate,
)
from exo_verify.simulate.rollout_c import driver_source
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.simulate.step import step_function

EXAMPLES = {"3sta": "examples/gains/table1_3sta.yaml", "dic": "examples/gains/table1_dic.yaml",
            "ntsmc": "examples/gains/table2_ntsmc.yaml"}
N = 150   # samples: 0.15 s at 1 kHz, the transient (largest errors, the controllers' switching)
#: CasADi keeps never_inline calls through the rk integrator's expand() from 3.7 on; with 3.6 the
#: step comes out flat (the same arithmetic, the larger C that exo_verify.simulate.step describes)
CALLS_KEPT = tuple(int(v) for v in ca.__version__.split(".")[:2]) >= (3, 7)


def _gains(controller):
    import pathlib
    return load_gains(pathlib.Path(__file__).resolve().parents[1] / EXAMPLES[controller]).gains


def _inputs(model, sc, controller, options, n_steps=N, seed=2):
    p = model.sample_parameters(np.random.default_rng(seed), 1)[0]
    a = rollout_args(model, sc, controller, _gains(controller), n_steps, options)
    x0 = np.concatenate([sc.q0, sc.dq0, np.zeros(model.n)])
    return [x0, (np.arange(n_steps) * options.h).reshape(1, -1), p, a["gains"], a["cfg"], a["noise"]]


CASES = [("3sta", "tracking", LoopOptions()),
         ("dic", "reaching", LoopOptions(compensation=True, torque_limit=3.0)),
         ("ntsmc", "tracking", LoopOptions(quantisation=1e-3, noise_std=(1e-4, 1e-3), seed=3)),
         ("3sta", "shoulder-rotation", LoopOptions(substeps=2, disturbance=False, compensation=True))]


@pytest.mark.parametrize("controller,scenario,options", CASES, ids=[f"{c}-{s}" for c, s, _ in CASES])
def test_c_loop_rollout_equals_the_inlined_mapaccum(default_model, controller, scenario, options):
    sc = get_scenario(scenario)
    ins = _inputs(default_model, sc, controller, options)
    f, _ = compiled_rollout(default_model, sc, controller, N, options)
    ref = rollout_function(default_model, sc, controller, N, options, inline=True)
    new = call_numpy(f, *ins)
    old = [np.asarray(v) for v in ref(*ins)]
    for a, b in zip(new, old):
        assert a.shape == b.shape
        assert np.max(np.abs(a - b)) <= 1e-12
    # through CasADi's own call (DM in and out) as well
    for a, b in zip(f(*ins), old):
        assert np.max(np.abs(np.asarray(a) - b)) <= 1e-12


def test_full_10_s_rollout_is_unchanged(default_model):
    """The paper's 10 s run (10,000 samples, 3-STA, a sampled plant, eq. 31 on): the same numbers."""
    sc, options, n_steps = get_scenario("tracking"), LoopOptions(), 10000
    ins = _inputs(default_model, sc, "3sta", options, n_steps, seed=0)
    f, _ = compiled_rollout(default_model, sc, "3sta", n_steps, options)
    old = rollout_function(default_model, sc, "3sta", n_steps, options, inline=True)(*ins)
    for a, b in zip(call_numpy(f, *ins), old):
        assert np.max(np.abs(a - np.asarray(b))) <= 1e-12


def test_c_loop_metrics_equal_the_inlined_fold(default_model):
    controller, options = "dic", LoopOptions(torque_limit=5.0)
    sc = get_scenario("tracking")
    ins = _inputs(default_model, sc, controller, options) + [0.3]
    f, _ = compiled_rollout(default_model, sc, controller, N, options, kind="metrics")
    ref = metrics_rollout_function(default_model, sc, controller, N, options, inline=True)
    for a, b in zip(call_numpy(f, *ins), ref(*ins)):
        assert np.max(np.abs(a - np.asarray(b))) <= 1e-12
    t_out = call_numpy(f, *ins)[3]
    assert np.any(t_out > 0) and np.any(t_out == -1)   # joints that left the band, and one that never did


def test_called_and_inlined_steps_agree(default_model):
    """The step with the forward dynamics and the controller as calls is the same arithmetic."""
    sc, options = get_scenario("tracking"), LoopOptions()
    called, inlined = (step_function(default_model, sc, "3sta", options, inline=i) for i in (False, True))
    if CALLS_KEPT:
        assert called.n_instructions() < inlined.n_instructions() / 3
    x, _, p, g, cfg, noise = _inputs(default_model, sc, "3sta", options)
    x = x.copy()
    for k in range(20):
        a, b = called(x, 1e-3 * k, p, g, cfg, noise[:, k]), inlined(x, 1e-3 * k, p, g, cfg, noise[:, k])
        assert np.array_equal(np.asarray(a[0]), np.asarray(b[0])) and np.array_equal(np.asarray(a[1]), np.asarray(b[1]))
        x = np.asarray(a[0]).ravel()


def test_null_inputs_and_outputs(default_model):
    """A missing noise input means zeros; the states need not be stored (only tau wanted)."""
    sc, options = get_scenario("tracking"), LoopOptions()
    ins = _inputs(default_model, sc, "3sta", options)
    f, _ = compiled_rollout(default_model, sc, "3sta", N, options)
    x, tau = call_numpy(f, *ins)
    x2, tau2 = call_numpy(f, *ins[:5], None)
    assert np.array_equal(x, x2) and np.array_equal(tau, tau2)
    buf, trigger = f.buffer()
    keep = [np.ascontiguousarray(np.asarray(v, float).ravel(order="F")) for v in ins]
    for i, v in enumerate(keep):
        buf.set_arg(i, memoryview(v))
    tau_only = np.empty(tau.size)
    buf.set_res(1, memoryview(tau_only))
    trigger()
    assert np.array_equal(tau_only, tau.ravel(order="F"))


def test_call_numpy_checks_shapes(default_model):
    sc, options = get_scenario("tracking"), LoopOptions()
    ins = _inputs(default_model, sc, "3sta", options)
    f, _ = compiled_rollout(default_model, sc, "3sta", N, options)
    with pytest.raises(ValueError, match="noise needs 10 x 150"):
        call_numpy(f, *ins[:5], ins[5].T)
    with pytest.raises(ValueError, match="p needs"):
        call_numpy(f, ins[0], ins[1], ins[2][:-1], *ins[3:])


def test_driver_source_states_its_signature(default_model):
    step = step_function(default_model, get_scenario("tracking"), "3sta", LoopOptions(), name="demo_step")
    src = driver_source(step, "series", "demo", default_model.n, 7)
    assert "for (k = 0; k < 7; ++k)" in src and "demo_step(sarg, sres, iw, sw, 0)" in src
    with pytest.raises(ValueError, match="unknown rollout kind"):
        driver_source(step, "other", "demo", default_model.n, 7)


def test_simulate_uses_the_c_loop_and_reports_time(default_model):
    r = simulate(default_model, get_scenario("tracking"), "3sta", _gains("3sta"), None, duration=0.05)
    assert r.q.shape == (51, 5) and r.tau.shape == (50, 5) and r.seconds > 0
    assert np.all(np.isfinite(r.q))


def test_monte_carlo_threads_give_the_same_numbers(default_model):
    """Plants run concurrently on a pool of threads (each call has its own buffers): same numbers."""
    from exo_verify.gains import gains_from_dict
    from exo_verify.simulate.mc_chunks import evaluate_plants, prepare

    gs = gains_from_dict({"controller": "dic", "gains": {k: v.tolist() for k, v in _gains("dic").items()}})
    sc = get_scenario("reaching")
    prep = prepare(default_model, sc, "dic", gs.gains, 80, LoopOptions())
    plants = default_model.sample_parameters(np.random.default_rng(5), 5)
    seen = []
    one = evaluate_plants(prep, plants, 0.01, 1)
    two = evaluate_plants(prep, plants, 0.01, 2, seen.append)
    assert seen == [1, 2, 3, 4, 5]
    for a, b in zip(one, two):
        assert a.shape == (5, 5)
        np.testing.assert_array_equal(a, b)

"""Divergence witnesses: search (exo_verify.lyapunov.witness_search) and independent replay."""

import copy
import math

import pytest

from exo_verify.lyapunov import refute, scaling
from exo_verify.lyapunov.independent.witness_replay import replay_witness
from exo_verify.lyapunov.pipeline import verify_joint
from exo_verify.lyapunov.witness_search import Witness, find_witness, smallest_refuted_delta

#: the module fixtures are computed once: every test of this module runs on one xdist worker
pytestmark = pytest.mark.xdist_group("witness")

SMALL = {"k1": 1.0, "k2": 1.0, "k3": 1.1}          # the notes' case: small gains, k3 slightly above Delta


@pytest.fixture(scope="module")
def small_witness():
    w = find_witness("dic", SMALL, 1.0)
    assert w is not None
    return w


def test_known_divergent_case_gives_a_witness_that_replays(small_witness):
    w = small_witness
    assert w.growth >= 10 and w.controller == "dic" and w.delta == 1.0
    d = w.to_dict()
    assert Witness.from_dict(d) == w
    assert w.integrator["method"] == "DOP853" and w.integrator["time"] == "tau with dt = N(e) dtau"
    ok, text = replay_witness(d)
    assert ok, text
    assert "RK45" in text and "N_end/N_0" in w.summary()


def test_fixed_policy_of_the_notes_diverges_too():
    """d = Delta sign(e2) from e = (1, 0, 0): the notes' policy, as a witness dict, replays."""
    d = {"controller": "dic", "gains": SMALL, "delta": 1.0,
         "policy": {"kind": "homogeneous switching feedback", "a": [0.0, 1.0, 0.0]},
         "initial_state": [1.0, 0.0, 0.0], "integrator": {"horizon_tau": 60.0}}
    ok, text = replay_witness(d)
    assert ok, text


def test_stiff_gains_give_no_witness():
    """DIC (1e6, 1e3, 2) at Delta = 1.  Today's ``refute`` (explicit homogeneous Euler, h = 1e-4)
    reports it refuted: "d f/dt = 0 (no disturbance) from e = [1, 0, 0] diverges (N_end/N_0 = inf
    after 50000 steps)" -- a numerical instability of the explicit step, since even d = 0 "diverges".
    The coarse RK4 of the witness search is unstable there too (rate ~249 per tau), but the rate is
    not reproduced with half the step, so nothing is confirmed; an accurate DOP853 run (rtol 1e-10)
    of d = -Delta sign(e2) from (-1, 0, 0) shows N decreasing ~700-fold before the switches
    accumulate (sliding)."""
    g = {"k1": 1e6, "k2": 1e3, "k3": 2.0}
    assert refute("dic", g, 1.0).refuted              # the flaw this module fixes
    assert find_witness("dic", g, 1.0) is None


def test_stable_case_gives_no_witness():
    """Table 1 DIC joint 3 at Delta = 1, proven stable by the interval proof."""
    assert find_witness("dic", {"k1": 28.5, "k2": 20.2, "k3": 25.3}, 1.0) is None


@pytest.mark.parametrize("field,value", [("initial_state", [0.0, 0.0, 0.0]), ("delta", 0.0)])
def test_tampered_witness_fails_replay(small_witness, field, value):
    d = copy.deepcopy(small_witness.to_dict())
    d[field] = value
    ok, text = replay_witness(d)
    assert not ok, text


@pytest.mark.parametrize("edit,name", [
    (lambda d: d.pop("policy"), "policy"),
    (lambda d: d["gains"].update(k2=float("nan")), "gains.k2"),
    (lambda d: d["policy"].update(a=[1.0, 0.0]), "policy.a"),
    (lambda d: d.update(controller="pid"), "controller"),
    (lambda d: d["integrator"].update(horizon_tau=-1.0), "integrator.horizon_tau"),
])
def test_malformed_witness_is_refused(small_witness, edit, name):
    d = copy.deepcopy(small_witness.to_dict())
    edit(d)
    with pytest.raises(ValueError, match=name.replace(".", r"\.")):
        replay_witness(d)


@pytest.mark.slow
def test_refuted_delta_scales_exactly():
    """Gains scaled by the exact law for L * Delta give the refuted Delta times L (within rel_tol)."""
    g, L, tol = {"k1": 2.0, "k2": 1.5, "k3": 2.0}, 3.0, 0.01
    d1, w1, _ = smallest_refuted_delta("dic", g, 0.4, 1.99, rel_tol=tol)
    gL = scaling.scale_gains("dic", g, L)
    dL, wL, _ = smallest_refuted_delta("dic", gL, 0.4 * L, 1.99 * L, rel_tol=tol)
    assert d1 is not None and dL is not None
    assert abs(math.log(dL / (L * d1))) <= math.log(1 + tol)
    assert replay_witness(wL.to_dict())[0]


@pytest.mark.parametrize("controller,gains", [("3sta", {"k1": 5.5, "k2": 1.7, "k3": 10.2}),
                                              ("dic", {"k1": 28.5, "k2": 20.2, "k3": 25.3})])
def test_refuted_delta_is_above_every_proven_delta(controller, gains):
    proven = 1.0
    assert verify_joint(controller, gains, proven, bisect=False, paper=False).verdict == "proven"
    value, witness, basis = smallest_refuted_delta(controller, gains, proven / 10, 0.999 * gains["k3"])
    assert value is None or value >= proven, basis


@pytest.mark.slow
def test_3sta_witness_with_psi_coordinate_replays_and_is_deterministic():
    g = {"k1": 1.0, "k2": 0.5, "k3": 2.0}
    w = find_witness("3sta", g, 1.5)
    assert w is not None and len(w.policy["a"]) == 4
    ok, text = replay_witness(w.to_dict())
    assert ok, text
    assert find_witness("3sta", g, 1.5).to_dict() == w.to_dict()

"""Divergence witnesses: search (exo_verify.lyapunov.witness_search) and independent replay."""

import copy
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from exo_verify.cli.main import main
from exo_verify.lyapunov import refute, scaling
from exo_verify.lyapunov.bracket import Bracket, ProvenEnd
from exo_verify.lyapunov.bracket_certificate import write_bracket_certificate
from exo_verify.lyapunov.independent.switched_ivp import integrate
from exo_verify.lyapunov.independent.witness_replay import COARSE, FINE, replay_cycles, replay_witness
from exo_verify.lyapunov.pipeline import verify_joint
from exo_verify.lyapunov.witness_cycle import find_cycle
from exo_verify.lyapunov.witness_search import Witness, find_witness, policy_dict, smallest_refuted_delta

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
    assert w.lam > 1 and w.cycle["cycles"] >= 3 and w.controller == "dic" and w.delta == 1.0
    d = w.to_dict()
    assert Witness.from_dict(d) == w
    assert w.integrator["method"] == "DOP853" and w.integrator["time"] == "tau with dt = N(e) dtau"
    rep, prob = replay_cycles(d)
    assert prob is None and rep.ok
    # every replayed cycle grows by the recorded lambda (which is moved towards 1 by 1e-3 of lambda - 1)
    assert all(abs(lam - w.lam) <= 2e-3 * (w.lam - 1) for lam in rep.fine.lambdas)
    assert max(rep.return_gaps) <= 1e-3 and "lambda = " in w.summary()
    assert replay_witness(d)[0]


def test_the_tools_own_witness_in_a_bracket_certificate_exits_0(small_witness, tmp_path, capsys):
    """What ``bracket --certificate`` writes for a witness end, read back and replayed by ``exo-verify check``."""
    b = Bracket(ProvenEnd(None, None, "no proof"), small_witness.delta, "witness", "a witness", small_witness)
    path = tmp_path / "bracket.json"
    write_bracket_certificate(path, "dic", [(1, SMALL, b)])
    assert main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "refuted 1.0 (witness): CONFIRMED (witness replayed: " in out and ": diverges)" in out


def test_fixed_policy_of_the_notes_gives_a_cycle_that_replays():
    """d = Delta sign(e2) from e = (1, 0, 0): the notes' policy settles on a cycle that check accepts."""
    p = [0.0, 1.0, 0.0, 0.0, 0.0]
    c = find_cycle("dic", SMALL, 1.0, p, [1.0, 0.0, 0.0])
    assert c.found and c.lam > 1, c.reason
    d = {"controller": "dic", "gains": SMALL, "delta": 1.0, "policy": policy_dict("dic", p), "cycle": c.record()}
    ok, text = replay_witness(d)
    assert ok, text


def _dilated(x, lam):
    return [x[0] * lam ** 3, x[1] * lam ** 2, x[2] * lam]


def _off_cycle(x):
    y = [x[0], x[1], x[2] + 0.05 * (1 if x[2] < 0 else -1)]
    return _dilated(y, 1 / max(abs(y[0]) ** (1 / 3), abs(y[1]) ** 0.5, abs(y[2])))


@pytest.mark.parametrize("edit,needle", [
    (lambda c: c.update(start=_dilated(c["start"], 2.0)), "not on the unit section"),
    (lambda c: c.update(start=_off_cycle(c["start"])), "not on a cycle"),
    (lambda c: c.update({"lambda": 1 + 1.5 * (c["lambda"] - 1)}), "above the replayed"),
    (lambda c: c.update({"lambda": 1.0}), "not above 1"),
    (lambda c: c.update(cycles=2), ">= 3 needed"),
    (lambda c: c.update(period_tau=c["period_tau"] * 0.9), "not on a cycle"),
])
def test_tampered_cycle_is_rejected(small_witness, edit, needle):
    d = copy.deepcopy(small_witness.to_dict())
    edit(d["cycle"])
    ok, text = replay_witness(d)
    assert not ok and needle in text, text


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


@pytest.mark.parametrize("edit,name", [
    (lambda d: d.pop("policy"), "policy"),
    (lambda d: d["gains"].update(k2=float("nan")), "gains.k2"),
    (lambda d: d["policy"].update(a=[1.0, 0.0]), "policy.a"),
    (lambda d: d.update(controller="pid"), "controller"),
    (lambda d: d["cycle"].update(period_tau=-1.0), "cycle.period_tau"),
    (lambda d: d["cycle"].update(cycles=2.5), "cycle.cycles"),
    (lambda d: d["cycle"].pop("lambda"), "cycle.lambda"),
    (lambda d: d["cycle"].update(start=[1.0, 0.0]), "cycle.start"),
])
def test_malformed_witness_is_refused(small_witness, edit, name):
    d = copy.deepcopy(small_witness.to_dict())
    edit(d)
    with pytest.raises(ValueError, match=name.replace(".", r"\.")):
        replay_witness(d)


def test_growth_must_exceed_the_error_bound_by_the_factor(small_witness, monkeypatch):
    """Rule 6 is applied to the replay's own error bound: the same witness fails when the factor asked
    is larger than (lambda - 1) / E_j."""
    import exo_verify.lyapunov.independent.witness_replay as witness_replay

    rep, _ = replay_cycles(small_witness.to_dict())
    factor = 2 * max((lam - 1) / e for lam, e in zip(rep.fine.lambdas, rep.errors))
    assert factor > 2 * witness_replay.ERROR_FACTOR        # the margin the tool's witness has
    monkeypatch.setattr(witness_replay, "ERROR_FACTOR", factor)
    ok, text = replay_witness(small_witness.to_dict())
    assert not ok and "x the error bound" in text, text


#: the issue's forgery: DIC joint 3 of Table 1 "refuted" at Delta = 25 by a constant d = -Delta
#: from (0.8833, 1, -0.0746) over tau 0.082 -- a transient, whatever lambda it claims
JOINT3 = {"k1": 28.5, "k2": 20.2, "k3": 25.3}


def forged_transient(period=0.082, start=(0.8833, 1.0, -0.0746), lam=3.0):
    return {"controller": "dic", "gains": dict(JOINT3), "delta": 25.0, "policy": {"kind": "constant", "sign": -1},
            "cycle": {"start": list(start), "period_tau": period, "lambda": lam, "cycles": 3}}


@pytest.mark.parametrize("kw,needle", [
    ({}, "not a cycle"),                                      # the transient
    ({"period": 1e-5, "lam": 1.0 + 1e-7}, "not a cycle"),     # too short to be a cycle, returns within 1e-3
    ({"period": 0.2, "start": (1.0, 0.0, 0.0)}, "rejected"),  # far from any cycle
])
def test_forged_transient_is_rejected(kw, needle):
    ok, text = replay_witness(forged_transient(**kw))
    assert not ok and needle in text, text


def test_old_witness_format_is_refused_in_one_line(small_witness):
    d = {k: v for k, v in small_witness.to_dict().items() if k != "cycle"}
    d.update(initial_state=[1.0, 0.0, 0.0], growth=30.0)
    d["integrator"]["horizon_tau"] = 60.0
    with pytest.raises(ValueError, match="witness format is old") as err:
        replay_witness(d)
    assert "re-run `exo-verify bracket`" in str(err.value) and "\n" not in str(err.value)


def _bang_bang(a):
    """x1' = x2, x2' = -sign(x1) + a x2: (field, switching function, exact state at time t from (0, 1), s = +1)."""
    def field(x, s):
        return [x[1], -s[0] + a * x[1]]

    def piece(x0, s, t):            # closed form of one smooth piece: x2 = s/a + (x2_0 - s/a) e^(a t)
        c = x0[1] - s / a
        return [x0[0] + s * t / a + c * (math.exp(a * t) - 1) / a, s / a + c * math.exp(a * t)]

    def exact(t):
        x, s, left = [0.0, 1.0], 1.0, t
        while True:
            t0 = 1e-12                    # next zero of x1 in this piece (x1 leaves 0 with x2 != 0)
            ends = [u for u in np.linspace(t0, left, 400) if piece(x, s, u)[0] * s < 0]
            if not ends:
                return piece(x, s, left)
            hi = ends[0]
            root = brentq(lambda u, x=x, s=s: piece(x, s, u)[0], hi - left / 399, hi, xtol=1e-15)
            x, s, left = [0.0, piece(x, s, root)[1]], -s, left - root

    return field, (lambda x: x[0]), exact


@pytest.mark.parametrize("coarse,fine", [(1e-6, 1e-9), (COARSE[0], FINE[0])])
def test_two_tolerances_bound_the_error_on_a_closed_form_case(coarse, fine):
    """The replay's error bound: with located switches, |x(fine) - exact| <= |x(coarse) - x(fine)|, on an
    anti-damped bang-bang oscillator solved in closed form (three switches over the run)."""
    field, switching, exact = _bang_bang(0.3)
    T = 10.0
    runs = [integrate(field, [switching], [0.0, 1.0], [1.0], T, r, r * 1e-2, 100, 10 ** 6) for r in (coarse, fine)]
    assert runs[0][2] == runs[1][2] == [0, 0, 0]
    bound = max(abs(u - v) for u, v in zip(runs[0][0], runs[1][0]))
    err = max(abs(u - v) for u, v in zip(runs[1][0], exact(T)))
    assert err <= bound / 4 and bound < 1e3 * coarse


@pytest.mark.slow
def test_refuted_delta_scales_exactly():
    """Gains scaled by the exact law for L * Delta give the refuted Delta times L (within rel_tol)."""
    g, L, tol = {"k1": 2.0, "k2": 1.5, "k3": 2.0}, 3.0, 0.01
    d1, w1, _ = smallest_refuted_delta("dic", g, 0.4, 1.99, rel_tol=tol)
    gL = scaling.scale_gains("dic", g, L)
    dL, wL, _ = smallest_refuted_delta("dic", gL, 0.4 * L, 1.99 * L, rel_tol=tol)
    assert d1 is not None and dL is not None
    assert abs(math.log(dL / (L * d1))) <= math.log(1 + tol)
    assert replay_witness(w1.to_dict())[0] and replay_witness(wL.to_dict())[0]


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


def _long_run_growth(gains, delta, a, x0, chunk, chunks=300):
    """Growth of log N per unit tau over the second half of ``chunks`` chunks of tau under
    d = delta sign(a . h(e)), DIC, from a transcription of the closed loop of this test's own (switches
    located by the checker's integrator, which uses nothing of the package); the state is dilated back
    to N = 1 after every chunk (exact by homogeneity) and log N accumulated.  A chunk of about one
    cycle keeps the integrator's steps short enough to see every switch (over 4 tau at a time, RK45's
    steps grow until a pair of policy switches falls inside one step and is missed)."""
    horizon = chunk * chunks
    k1, k2, k3 = gains["k1"], gains["k2"], gains["k3"]

    def sp(v, r):
        return math.copysign(abs(v) ** r, v)

    def norm(x):
        return max(abs(x[0]) ** (1 / 3), abs(x[1]) ** 0.5, abs(x[2]))

    def policy(x):
        return a[0] * sp(x[0], 1 / 3) + a[1] * sp(x[1], 0.5) + a[2] * x[2]

    def field(x, signs):
        n = norm(x)
        return [n * x[1], n * (-k1 * sp(x[0], 1 / 3) - k2 * sp(x[1], 0.5) + x[2]),
                n * (-k3 * signs[0] + delta * signs[1])]

    funcs = [lambda x: x[0], policy]
    x = list(x0)
    signs = [1.0 if x[0] >= 0 else -1.0, 1.0 if policy(x) >= 0 else -1.0]
    logn, half = 0.0, None
    for i in range(chunks):
        if i == chunks // 2:
            half = logn
        y, signs, _, _ = integrate(field, funcs, x, signs, chunk, 1e-10, 1e-13, 10_000, 10_000_000)
        lam = norm(y)
        logn += math.log(lam)
        x = [y[0] / lam ** 3, y[1] / lam ** 2, y[2] / lam]
    return (logn - half) / (horizon / 2)


@pytest.mark.slow
def test_a_slow_divergence_is_refuted_within_two_percent_of_the_limit_of_its_policy():
    """DIC Table 1 joint 2: the refuted end lies below 8 (16.82 with a coarse-rate gate of 0.05), its
    witness grows by less than 0.05 per tau, and an independent long-horizon simulation of the same
    policy grows at the refuted end and decays 2 % below it: the bracket is narrowed on the cycle's own
    growth, so the refuted end is within 2 % of where that policy stops diverging."""
    g = {"k1": 23.2, "k2": 3.2, "k3": 24.8}
    value, w, basis = smallest_refuted_delta("dic", g, 5.742, g["k3"])
    assert value is not None and value < 8.0, basis
    assert math.log(w.lam) / w.cycle["period_tau"] < 0.05
    assert replay_witness(w.to_dict())[0]
    a, x0, T = w.policy["a"], w.cycle["start"], w.cycle["period_tau"]
    grows = _long_run_growth(g, value, a, x0, T)
    assert abs(grows - math.log(w.lam) / T) <= 0.2 * math.log(w.lam) / T     # the cycle's own growth
    assert _long_run_growth(g, value / 1.02, a, x0, T) < 0

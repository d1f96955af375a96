"""The robot-level verdict end to end: exo-verify robot, its certificate and exo-verify check.

A two-joint robot (the shipped exoskeleton's elbow and wrist links; the ``two_joint`` fixture of
conftest.py) keeps the default run short; the five-joint ladder runs in the slow tests.
"""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from exo_verify.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "exo_verify" / "data" / "exo5.yaml"


def _run(argv, capsys):
    status = main([str(a) for a in argv])
    out = capsys.readouterr()
    return status, out.out, out.err


def _proven_with_certificate(two_joint, capsys, scale: str, name: str):
    """(JSON report, certificate path) of `exo-verify robot` at ``scale``, asserted proven (its settling time
    within the 10 s asked, and a box of initial errors far inside the region found inside)."""
    robot, gains, d = two_joint
    cert = d / name
    status, out, err = _run(["robot", "--gains", gains, "--robot", robot, "--uncertainty-scale", scale, "--json",
                             "--certificate", cert, "--no-witness", "--settling-time", "10",
                             "--initial-errors", "1e-12", "1e-8"], capsys)
    rep = json.loads(out)
    assert status == 0 and rep["verdict"] == "proven", rep["reason"]
    assert rep["settling_time"] == {"asked": 10.0, "proven": rep["settling_time_bound"], "met": True}
    assert rep["initial_errors"]["inside"] and rep["initial_errors"]["ratio"] < 1e-3   # a box well inside
    return rep, cert


@pytest.mark.slow
def test_exact_model_is_proven_with_region_and_settling_time(two_joint, capsys):
    rep, cert = _proven_with_certificate(two_joint, capsys, "0", "cert0.json")
    # the joint proofs at their rate target (docs/robot_level.md, section 3) give a bound in seconds, not hours
    assert 0 < rep["settling_time_bound"] < 1.0
    for key in ("e1_max", "e2_max", "e3_max"):
        assert len(rep["region"][key]) == 2 and all(v > 0 for v in rep["region"][key])
    for j in rep["joints"]:
        assert j["verdict"] == "proven"
        assert j["b_range"] == [1.0, 1.0] and j["b_bounds"] == [1.0, 1.0]     # exact model: b = 1 exactly
        assert all(v == 0 for v in j["coupling"])                              # and no coupling
        assert j["delta_bound"] >= j["delta_sampled"]
    status, out, err = _run(["check", cert], capsys)
    assert status == 0 and "PROVEN" in out
    assert "] joint 2 of 2: re-proving" in err and "exo-verify check [" in err   # its stages on stderr
    obj = json.loads(cert.read_text())
    obj["robot"]["level"] *= 1e6                    # claims a region the model bounds do not keep
    cert.write_text(json.dumps(obj))
    status, out, err = _run(["check", cert], capsys)
    assert status == 1 and "NOT PROVEN" in out


def _settles_within_T_in_an_independent_loop(robot, gains, rep, scale: float, plants: int = 4):
    """Plants drawn from the block at ``scale``, started on the boundary of the proven region of attraction
    (one coordinate at its bound, L(0) by the certificate's rule on the drawn plant), run by a loop that shares
    no code with the verifier (tests/pinocchio_loop.py: Pinocchio, eq. 31, the DIC law held at 100 kHz, whose
    chatter band lies inside the region): each enters the band within the proven T and stays in the
    invariant box."""
    from pinocchio_loop import Loop

    from exo_verify.gains import load_gains
    from exo_verify.simulate.scenarios import get_scenario
    from exo_verify.symbolic_model import load_robot

    gs, sc = load_gains(gains), get_scenario("tracking", 2)
    T, box, inv = rep["settling_time_bound"], rep["region"], rep["invariant_box"]
    desc, rate = load_robot(str(robot)), 100_000
    t, e = Loop(desc, gs.gains, sc, np.zeros(6), 0.0, rate).run(np.zeros(2), np.zeros(2), np.zeros(2), 0.02)
    band = 10 * np.abs(e[t >= 0.01]).max(axis=0)
    assert np.all(band < 0.1 * np.array(box["e1_max"]))           # the band lies inside the region
    rng = np.random.default_rng(7)
    keys = ("e1_max", "e2_max", "e3_max")
    for _ in range(plants):
        start = [rng.uniform(-1, 1, 2) * np.array(box[k]) for k in keys]
        c, j = rng.integers(3), rng.integers(2)
        start[c][j] = np.sign(start[c][j]) * box[keys[c]][j]
        t, e = Loop(desc, gs.gains, sc, rng.uniform(-1, 1, 6), scale, rate).run(*start, 1.1 * T)
        outside = np.nonzero((np.abs(e) > band).any(axis=1))[0]
        assert outside.size == 0 or t[outside[-1]] <= T, (t[outside[-1]], T)
        assert np.all(np.abs(e) <= np.array(inv["e1_max"]))


@pytest.mark.slow
def test_uncertain_rung_is_proven_settles_within_T_and_its_certificate_survives_only_untampered(two_joint, capsys):
    rep, cert = _proven_with_certificate(two_joint, capsys, "0.1", "cert1.json")
    _settles_within_T_in_an_independent_loop(two_joint[0], two_joint[1], rep, 0.1, plants=3)
    for j in rep["joints"]:
        lo, hi = j["b_bounds"]
        assert j["b_range"][0] <= lo <= j["b_sampled"][0] <= j["b_sampled"][1] <= hi <= j["b_range"][1]
        assert all(c >= s for c, s in zip(j["coupling"], j["coupling_sampled"]))
        assert 0 < j["small_gain_ratio"] <= 1
    original = json.loads(cert.read_text())
    tampered = [("a smaller eps", lambda c: c["robot"]["eps"][0].__setitem__(1, "1/1000000000000")),
                ("a coefficient", lambda c: c["joints"][0]["coefficients"].__setitem__(
                    0, str(2 * __import__("fractions").Fraction(c["joints"][0]["coefficients"][0]))))]
    for what, change in tampered:
        obj = json.loads(json.dumps(original))
        change(obj)
        path = cert.parent / "tampered.json"
        path.write_text(json.dumps(obj))
        status, out, err = _run(["check", path], capsys)
        assert status == 1 and "NOT PROVEN" in out, what


@pytest.mark.slow
def test_a_region_larger_than_the_fixed_point_is_refused(two_joint, capsys):
    robot, gains, d = two_joint
    # and a settling time the proof cannot give, with the proven bound (one it gives: the exact-model test)
    status, out, err = _run(["robot", "--gains", gains, "--robot", robot, "--uncertainty-scale", "0",
                             "--initial-errors", "0.1", "1.0", "--settling-time", "1e-6", "--no-witness"], capsys)
    lines = out.strip().splitlines()
    assert status == 1 and lines[-3].startswith("initial errors") and "refused" in lines[-3]
    assert "refused: the proven bound is" in lines[-2] and "what was asked of it" in lines[-1]


@pytest.mark.parametrize("extra,message", [
    (["--initial-errors", "0", "1"], "empty region"),
    (["--scenario", "marathon"], "unknown scenario"),
    (["--uncertainty-scale", "3"], "must be in [0, 1]"),
    (["--family", "paper"], "degree >= 3"),
    (["--settling-time", "-1"], "positive number of seconds"),
    (["--velocity-terms", "e2", "--region-bracket", "3"], "ask for the bracket with the default formulation"),
])
def test_bad_input_is_one_line_and_exit_2(two_joint, capsys, extra, message):
    robot, gains, d = two_joint
    status, out, err = _run(["robot", "--gains", gains, "--robot", robot, *extra], capsys)
    assert status == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_a_robot_without_uncertainty_block_is_unusable_for_uncertain_rungs(two_joint, capsys):
    robot, gains, d = two_joint
    data = yaml.safe_load(Path(robot).read_text())
    for link in data["links"]:
        link["uncertainty"] = {"mass": 0.0, "com": 0.0, "inertia": 0.0}
    exact = d / "exact.yaml"
    exact.write_text(yaml.safe_dump(data))
    status, out, err = _run(["robot", "--gains", gains, "--robot", exact], capsys)
    assert status == 2 and "no uncertainty block" in err


@pytest.mark.slow
def test_paper_gains_are_not_certified_with_the_failing_condition(capsys):
    """Table 1 DIC: k3 = 2..28 against a perturbation bound of hundreds of rad/s^3."""
    status, out, err = _run(["robot", "--gains", ROOT / "examples" / "gains" / "table1_dic.yaml",
                             "--uncertainty-scale", "0", "--no-witness", "--json"], capsys)
    rep = json.loads(out)
    assert status == 1 and rep["verdict"] == "not certified"
    assert "k3 does not dominate" in rep["reason"]
    assert all("ratio" in j["failing"] for j in rep["joints"] if j["failing"])


@pytest.mark.slow
def test_search_robot_level_writes_only_proven_gains(two_joint, capsys):
    robot, gains, d = two_joint
    from exo_verify.simulate.scenarios import get_scenario
    from exo_verify.symbolic_model import build_model
    from exo_verify.synthesis.robot_search import search_robot_gains

    model = build_model(str(robot))
    res = search_robot_gains(model, "dic", get_scenario("tracking", 2), 0.0, grid=[(8.0, 8.0, 2.0)])
    assert res.gainset is not None and res.report.proven and len(res.peak_torque) == 2
    assert res.candidates[0]["verdict"] == "proven"
    k3 = res.gainset.gains["k3"]
    assert all(k * 1.0 > j.delta_bound for k, j in zip(k3, res.report.joints))   # b = 1: k3 dominates D
    status, out, err = _run(["search", "--controller", "dic", "--robot-level", "--robot", robot,
                             "--uncertainty-scale", "-1"], capsys)
    assert status == 2 and "must be in [0, 1]" in err


@pytest.mark.slow
def test_search_robot_level_with_compensation_and_no_disturbance(two_joint):
    """The flags reach the bounds, the verdict and the peak-torque simulation: without eq. 31 and with
    the nominal compensation the perturbation bound is dddq_d alone, so the gains found are smaller."""
    robot, _, _ = two_joint
    from exo_verify.simulate.scenarios import get_scenario
    from exo_verify.symbolic_model import build_model
    from exo_verify.synthesis.robot_search import search_robot_gains

    model, sc = build_model(str(robot)), get_scenario("tracking", 2)
    plain = search_robot_gains(model, "dic", sc, 0.0, grid=[(8.0, 8.0, 2.0)])
    comp = search_robot_gains(model, "dic", sc, 0.0, True, grid=[(8.0, 8.0, 2.0)], disturbance=False)
    assert comp.report.proven and comp.report.compensation and not comp.report.disturbance
    assert all(a < b for a, b in zip(comp.gainset.gains["k3"], plain.gainset.gains["k3"]))
    assert max(comp.peak_torque) < max(plain.peak_torque)


@pytest.mark.slow
def test_gains_far_above_the_bound_get_the_gain_limited_capacity(two_joint):
    """Without eq. 31 and with compensation the exact model's bound is dddq_d alone, far below what
    the fixture's gains (scaled for the uncompensated loop) carry: the capacity is then k3 b- / 2.1
    rather than 2 x the bound, the proof still covers it, and the region is larger than for gains
    scaled to the bound itself."""
    robot, gains, _ = two_joint
    from exo_verify.gains import load_gains
    from exo_verify.lyapunov.robot.joint_certificates import GAIN_CAP_RATIO
    from exo_verify.lyapunov.robot.verdict import verify_robot
    from exo_verify.simulate.scenarios import get_scenario
    from exo_verify.symbolic_model import build_model
    from exo_verify.synthesis.robot_search import search_robot_gains

    model, sc = build_model(str(robot)), get_scenario("tracking", 2)
    big = load_gains(gains)
    rep = verify_robot(model, big, sc, 0.0, True, witness=False, disturbance=False)
    assert rep.proven, rep.reason
    for k3, j in zip(big.gains["k3"], rep.joints):
        assert j.delta_cap == pytest.approx(k3 * j.b_range[0] / GAIN_CAP_RATIO, rel=1e-12)
        assert j.delta_bound <= j.delta_cap and j.delta_cap > 10 * j.delta_rest
    small = search_robot_gains(model, "dic", sc, 0.0, True, grid=[(8.0, 8.0, 2.0)], disturbance=False)
    assert all(a > b for a, b in zip(rep.initial_box["e1_max"], small.report.initial_box["e1_max"]))


@pytest.mark.slow
def test_velocity_terms_in_e2_are_proven_recorded_and_checked(two_joint, capsys):
    """--velocity-terms e2 (docs/robot_level.md, section 9): proven with the shares it used, recorded as a
    premise with its own rule for L(0), re-derived by check; the premise changed alone is refused."""
    robot, gains, d = two_joint
    cert = d / "cert_e2.json"
    status, out, err = _run(["robot", "--gains", gains, "--robot", robot, "--uncertainty-scale", "0", "--json",
                             "--certificate", cert, "--no-witness", "--velocity-terms", "e2"], capsys)
    rep = json.loads(out)
    assert status == 0 and rep["verdict"] == "proven" and rep["velocity_terms"] == "e2", rep["reason"]
    assert len(rep["velocity_shares"]) == 2 and all(0 < r <= 0.5 for r in rep["velocity_shares"])
    status, out, err = _run(["check", cert], capsys)
    assert status == 0 and "premise velocity terms: kept in the e2 equation" in out
    assert "desired velocity dq_d(0)" in out and "0 rejected" in out
    obj = json.loads(cert.read_text())
    obj["robot"]["velocity_terms"] = "delta"
    changed = d / "cert_e2_changed.json"
    changed.write_text(json.dumps(obj))
    status, out, err = _run(["check", changed], capsys)
    assert status == 2 and "robot.initial_integral_state" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_monte_carlo_evidence_with_compensation_starts_on_the_asked_e3(two_joint):
    """L(0) gives the asked e3(0) under each loop's flags (checked against the inverse dynamics), and
    runs from the boundary of a proven compensated region stay in it, with the measured delta_rest
    below the bounds."""
    robot, gains, _ = two_joint
    from exo_verify.gains import load_gains
    from exo_verify.lyapunov.robot import evidence as ev
    from exo_verify.lyapunov.robot.verdict import verify_robot
    from exo_verify.simulate.disturbance import disturbance_function
    from exo_verify.simulate.scenarios import get_scenario
    from exo_verify.symbolic_model import build_model

    model, sc = build_model(str(robot)), get_scenario("tracking", 2)
    q, dq, ddq = (np.asarray(v).ravel() for v in sc.desired(0.0))
    e3, p = np.array([0.3, -0.2]), model.p_nominal
    comp = ev.initial_integral_state(ev.e3_function(model, sc, True, False), q, dq, p, e3, sc)
    assert np.allclose(comp, ddq + e3, atol=1e-9)
    h = np.asarray(model.inverse_dynamics(q, dq, np.zeros(2))).ravel()
    F = np.asarray(disturbance_function(2)(0.0, q, dq)).ravel()
    plain = ev.initial_integral_state(ev.e3_function(model, sc, False, True), q, dq, p, e3, sc)
    assert np.allclose(plain, ddq + e3 + np.linalg.solve(np.asarray(model.M(q)), h + F), atol=1e-9)
    rep = verify_robot(model, load_gains(gains), sc, 0.0, True, witness=False, disturbance=False)
    assert rep.proven, rep.reason
    out = ev.monte_carlo_evidence(model, load_gains(gains), rep, sc, runs=3)
    assert out.ok and out.stayed.all() and np.all(out.band < 1e-3), out.summary()


def test_the_summary_names_the_rung_where_the_ladder_stopped(two_joint, capsys, monkeypatch):
    """Without --uncertainty-scale the ladder runs 0, 0.1, 1 and stops at the first rung not proven: the
    last line says so instead of giving that verdict to the scale it never tried."""
    import exo_verify.lyapunov.robot.verdict as verdict
    from exo_verify.lyapunov.robot.report import RobotJoint, RobotReport

    def not_certified(model, gs, scenario, scale, *args, **kw):
        return RobotReport("dic", "tracking", float(scale), False, "not certified", "a stand-in failing condition",
                           [RobotJoint(1), RobotJoint(2)])

    monkeypatch.setattr(verdict, "verify_robot", not_certified)
    robot, gains, _ = two_joint
    status, out, err = _run(["robot", "--gains", gains, "--robot", robot, "--no-witness", "--no-progress"], capsys)
    last = out.strip().splitlines()[-1]
    assert status == 1
    assert last == ("robot-level verdict at uncertainty scale 1: not certified (the ladder stopped at scale 0: "
                    "not certified; scale 1 not tried) (exit 1)")


@pytest.mark.slow
def test_auto_tries_gf7_and_gf8_after_the_smaller_families(two_joint, monkeypatch):
    """--family auto goes on to gf7 and gf8 when gf6, gf5 and gf4 prove nothing (gains proven per joint
    with gf8 would otherwise be 'not certified' without a hint), and says which family failed last."""
    import exo_verify.lyapunov.robot.joint_certificates as jc
    from exo_verify.gains import load_gains
    from exo_verify.lyapunov.robot.verdict import verify_robot
    from exo_verify.symbolic_model import build_model

    tried = []

    def nothing_proves(rep, gainset, caps, fam, coupled, budget):
        tried.append(fam)
        return f"family {fam}: stand-in failure"

    monkeypatch.setattr(jc, "_family_certificates", nothing_proves)
    robot, gains, _ = two_joint
    rep = verify_robot(build_model(str(robot)), load_gains(gains), "tracking", 0.0, witness=False)
    assert tried[:5] == ["gf6", "gf5", "gf4", "gf7", "gf8"]
    assert rep.verdict == "not certified" and "last: family gf8" in rep.reason

"""The region bracket of a robot-level verdict: its search (doubling, then bisection in log r, up to the
e1 cap) on a stand-in convergence rule, and end to end on the two-joint robot at the exact-model rung."""

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from exo_verify.lyapunov.robot import region_bracket as rb

BOX = {"e1_max": [1e-6, 2e-6], "e2_max": [1e-4, 1e-4], "e3_max": [1e-2, 1e-2]}


def _search(monkeypatch, limit_e1):
    """region_bracket where a dilated box 'converges' exactly when its largest e1 is <= limit_e1."""
    seen = []

    def converges(model, gainset, rep, scenario, box, runs, seed, band):
        seen.append(box)
        return max(box["e1_max"]) <= limit_e1

    monkeypatch.setattr(rb, "dilation_converges", converges)
    monkeypatch.setattr("exo_verify.lyapunov.robot.evidence._band", lambda *a: None)
    monkeypatch.setattr("exo_verify.lyapunov.robot.evidence.e3_function", lambda *a: None)
    rep = SimpleNamespace(initial_box=BOX, compensation=False, disturbance=True)
    return rb.region_bracket(None, None, rep, None, runs=3), seen


def test_the_bracket_holds_the_convergence_limit_within_its_tolerance(monkeypatch):
    res, seen = _search(monkeypatch, limit_e1=1e-3)
    assert not res.capped and res.first_failure is not None
    largest = max(BOX["e1_max"])
    assert largest * res.factor ** 3 <= 1e-3 < largest * res.first_failure ** 3
    assert res.first_failure / res.factor <= 1 + rb.REL_TOL
    assert res.converging_e1 == pytest.approx([v * res.factor ** 3 for v in BOX["e1_max"]], rel=1e-12)
    assert res.dilations_tried == len(seen) and res.runs == 3
    for box in seen:      # every dilation keeps the box's shape under the weights (3, 2, 1)
        r = (box["e3_max"][0] / BOX["e3_max"][0])
        assert box["e1_max"][1] == pytest.approx(BOX["e1_max"][1] * r ** 3, rel=1e-12)
        assert box["e2_max"][0] == pytest.approx(BOX["e2_max"][0] * r ** 2, rel=1e-12)
    assert json.loads(json.dumps(res.to_json()))["basis"].endswith("not a proof")


def test_a_region_converging_up_to_the_cap_is_reported_as_capped(monkeypatch):
    res, _ = _search(monkeypatch, limit_e1=10.0)
    assert res.capped and res.first_failure is None
    assert max(res.converging_e1) == pytest.approx(rb.E1_CAP, rel=1e-9)
    assert "still converging at the cap" in res.summary() and "evidence, not a proof" in res.summary()


def test_a_region_whose_first_dilation_fails_keeps_the_proven_box(monkeypatch):
    res, _ = _search(monkeypatch, limit_e1=1e-7)
    assert res.factor == 1.0 and res.converging_e1 == BOX["e1_max"]


def test_negative_runs_are_refused(capsys, tmp_path):
    from exo_verify.cli.main import main

    gains = Path(__file__).resolve().parents[1] / "examples" / "gains" / "robot_level_dic.yaml"
    assert main(["robot", "--gains", str(gains), "--region-bracket", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--region-bracket -1" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_robot_reports_the_region_bracket_of_a_proven_rung(two_joint, capsys):
    """`exo-verify robot --region-bracket` on the two-joint robot's exact-model rung: the converging box
    contains the proven one and its end is stated."""
    from exo_verify.cli.main import main

    robot, gains, _ = two_joint
    argv = ["robot", "--gains", str(gains), "--robot", str(robot), "--uncertainty-scale", "0", "--no-witness",
            "--region-bracket", "2", "--no-progress", "--json"]
    assert main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    br = rep["region_bracket"]
    assert br["runs"] == 2 and br["factor"] >= 1 and br["dilations_tried"] >= 1
    assert br["proven_e1"] == pytest.approx(rep["region"]["e1_max"], rel=1e-12)
    assert all(c >= p for c, p in zip(br["converging_e1"], br["proven_e1"]))
    assert br["capped"] == (br["first_failure"] is None)

"""``--robot FILE`` on the main job, ``bracket`` and ``report``: the robot is the one Delta is estimated on,
a gains file of another joint count is refused before any work, and the output names the robot."""

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from exo_verify import lyapunov
from exo_verify.cli.main import main
from exo_verify.lyapunov import bracket as bracket_module
from exo_verify.simulate import delta as delta_module
from exo_verify.simulate import experiments

ROOT = Path(__file__).resolve().parents[1]
TABLE1 = str(ROOT / "examples" / "gains" / "table1_dic.yaml")


@pytest.fixture(scope="module")
def robot2(tmp_path_factory):
    """The elbow and wrist of the shipped robot (as the ``two_joint`` fixture) and its gains, rounded."""
    d = tmp_path_factory.mktemp("robot2")
    data = yaml.safe_load((ROOT / "exo_verify" / "data" / "exo5.yaml").read_text())
    data["links"], data["name"] = data["links"][3:5], "elbow-wrist"
    robot = d / "robot2.yaml"
    robot.write_text(yaml.safe_dump(data))
    gains = d / "gains2.yaml"
    gains.write_text(yaml.safe_dump({"controller": "dic", "gains": {"k1": [179.5, 404.1], "k2": [82.5, 151.6],
                                                                    "k3": [212.6, 718.0]}}))
    return str(robot), str(gains)


@pytest.fixture
def calls(monkeypatch):
    """The verification and the bracket stubbed; records what they and the Delta estimate receive."""
    seen = {}
    estimate = delta_module.estimate_delta

    def verify(gs, deltas, **kwargs):
        seen["verify"] = np.asarray(deltas, float)
        return SimpleNamespace(joints=[], delta_basis=kwargs.get("delta_basis", ""),   # no joint: exit 1
                               exit_status=lambda require: 1, certificate_entries=list)

    def estimated(model=None, scenario="tracking", **kwargs):
        seen["estimate"] = model.robot.name
        return estimate(model, scenario, n_plants=0, duration=0.05)

    def bracket(gs, joints, family, progress=None, asked=None):
        seen["bracket"] = joints
        return []

    monkeypatch.setattr(lyapunov, "verify_gains", verify)
    monkeypatch.setattr(delta_module, "estimate_delta", estimated)
    monkeypatch.setattr(bracket_module, "bracket_gains", bracket)
    return seen


def _run(argv, capsys):
    status = main(argv)
    out = capsys.readouterr()
    return status, out.out, out.err


def test_main_job_estimates_delta_on_the_robot_and_names_it(robot2, calls, capsys):
    robot, gains = robot2
    status, out, _ = _run(["--controller", "dic", "--gains", gains, "--robot", robot, "--delta", "auto", "--json"],
                          capsys)
    rep = json.loads(out)
    assert status == 1 and calls["estimate"] == "elbow-wrist" and calls["verify"].shape == (2,)
    assert rep["delta_estimated_on"] == {"robot": "elbow-wrist", "robot_file": robot, "shipped": False,
                                         "scenario": "tracking"}
    assert f"robot 'elbow-wrist' ({robot})" in rep["delta_source"] and "'tracking'" in rep["delta_source"]
    status, out, _ = _run(["--controller", "dic", "--gains", gains, "--robot", robot, "--delta", "auto"], capsys)
    first = out.splitlines()[0]
    assert status == 1 and f"robot 'elbow-wrist' ({robot})" in first and "'tracking'" in first


def test_main_job_without_auto_names_no_estimate(robot2, calls, capsys):
    robot, gains = robot2
    status, out, _ = _run(["--gains", gains, "--robot", robot, "--delta", "1", "--json"], capsys)
    rep = json.loads(out)
    assert status == 1 and "estimate" not in calls and "delta_estimated_on" not in rep
    assert rep["delta_source"] == "--delta"


def test_main_job_simulates_the_robot(robot2, calls, capsys, monkeypatch):
    robot, gains = robot2

    class _Sim:
        metrics = [{}, {}]

    def simulate(gs, scenario="tracking", model=None, **kwargs):
        calls["simulate"] = model.robot.name
        return _Sim()

    monkeypatch.setattr(experiments, "simulate_gains", simulate)
    status, out, _ = _run(["--gains", gains, "--robot", robot, "--delta", "1", "--simulate", "--json"], capsys)
    assert status == 1 and calls["simulate"] == "elbow-wrist" and json.loads(out)["simulation"] == [{}, {}]


def test_bracket_estimates_delta_on_the_robot_and_names_it(robot2, calls, capsys):
    robot, gains = robot2
    argv = ["bracket", "--controller", "dic", "--gains", gains, "--robot", robot, "--delta", "auto"]
    status, out, _ = _run([*argv, "--json"], capsys)
    rep = json.loads(out)
    assert status == 0 and calls["estimate"] == "elbow-wrist" and calls["bracket"] == [1, 2]
    assert rep["delta_estimated_on"]["robot"] == "elbow-wrist" and rep["delta_estimated_on"]["robot_file"] == robot
    assert f"robot 'elbow-wrist' ({robot})" in rep["delta_source"]
    status, out, _ = _run(argv, capsys)
    assert status == 0 and f"Delta asked from estimated: max |d phi/dt| on the desired trajectory of 'tracking' " \
                           f"on robot 'elbow-wrist' ({robot})" in out


@pytest.mark.parametrize("command", [[], ["bracket"]], ids=["main job", "bracket"])
@pytest.mark.parametrize("delta", ["auto", "1"])
def test_joint_count_mismatch_is_refused_before_any_work(robot2, calls, capsys, command, delta):
    robot, _ = robot2
    status, out, err = _run([*command, "--controller", "dic", "--gains", TABLE1, "--robot", robot, "--delta", delta],
                            capsys)
    assert status == 2 and out == "" and not calls
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0] == (f"exo-verify: error: {TABLE1}: 5 joints in the gains file, but robot "
                                            f"'elbow-wrist' ({robot}) has 2")


@pytest.mark.parametrize("command", [[], ["bracket"]], ids=["main job", "bracket"])
def test_auto_on_the_shipped_robot_refuses_another_joint_count_first(robot2, calls, capsys, command):
    _, gains = robot2
    status, out, err = _run([*command, "--controller", "dic", "--gains", gains, "--delta", "auto"], capsys)
    lines = err.splitlines()
    assert status == 2 and out == "" and not calls and len(lines) == 1
    assert lines[0].startswith(f"exo-verify: error: {gains}: 2 joints in the gains file, but the shipped "
                               f"exoskeleton has 5")


def test_report_compares_with_the_paper_only_on_the_shipped_robot(robot2):
    from exo_verify.symbolic_model import build_model
    from exo_verify.symbolic_model.robot import default_robot_path
    from exo_verify.synthesis.report import check_report, compares_with_paper

    shipped, other = build_model(str(default_robot_path())), build_model(robot2[0])
    assert compares_with_paper(None) and compares_with_paper(shipped) and not compares_with_paper(other)
    assert shipped.robot.label == "the shipped exoskeleton"
    for model in (None, shipped, other):
        check_report("dic", model)   # no joint count to refuse


@pytest.mark.slow
def test_report_on_a_two_joint_robot(robot2, tmp_path, capsys):
    robot, _ = robot2
    out = tmp_path / "rep"
    status = main(["report", "--controller", "dic", "--robot", robot, "--out", str(out), "--no-progress",
                   "--require", "numeric", "--duration", "1", "--family", "gf5"])
    printed = capsys.readouterr().out
    assert status == 0 and f"robot 'elbow-wrist' ({robot})" in printed
    md = (out / "report.md").read_text()
    assert "| 2 (wrist_flexion_extension) | synthesised |" in md and "paper Table 1 |" not in md
    assert "RMSE paper" not in md and "section 4.1" not in md
    assert "compared only on the shipped exoskeleton" in md and f"on robot 'elbow-wrist' ({robot})" in md
    assert not (out / "figures_paper").exists() and (out / "figures_synthesised").is_dir()

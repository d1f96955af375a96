"""Joint names come from the robot description: on a URDF arm the names of its file label the text,
JSON and generated C of every command that lists joints, and the exoskeleton's wording (its name,
the paper's section 4.1) appears only on the shipped robot."""

import json
from types import SimpleNamespace

import pytest
import yaml

from exo_verify import lyapunov
from exo_verify.cli.main import main
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import load_robot

pytest.importorskip("yourdfpy")

NAMES = ["pan_joint", "lift_joint"]
LINK = ('<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>')
JOINT = ('<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
         '<origin xyz="0 0 0.2"/><axis xyz="{axis}"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>')
#: words of the shipped exoskeleton that must not label another robot
EXO_WORDS = ("exoskeleton", "section 4.1", "shoulder", "elbow", "wrist")


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    """A two-joint URDF arm (joints pan_joint, lift_joint) and DIC gains for it."""
    d = tmp_path_factory.mktemp("names")
    body = "".join([LINK.format(name="base", mass=1.0), LINK.format(name="l1", mass=1.0),
                    LINK.format(name="l2", mass=0.5),
                    JOINT.format(name=NAMES[0], parent="base", child="l1", axis="0 0 1"),
                    JOINT.format(name=NAMES[1], parent="l1", child="l2", axis="0 1 0")])
    urdf = d / "mini_arm.urdf"
    urdf.write_text(f'<?xml version="1.0"?><robot name="mini_arm">{body}</robot>')
    gains = d / "gains.yaml"
    gains.write_text(yaml.safe_dump({"controller": "dic", "gains": {"k1": [10.0, 10.0], "k2": [10.0, 10.0],
                                                                    "k3": [20.0, 20.0]}}))
    return str(urdf), str(gains), d


def _run(argv, capsys):
    status = main([str(a) for a in argv])
    out = capsys.readouterr()
    return status, out.out, out.err


def _no_exoskeleton(text: str) -> None:
    found = [w for w in EXO_WORDS if w in text.lower()]
    assert not found, found


def test_the_description_is_the_one_source_of_the_names(arm):
    shipped, other = load_robot(None), load_robot(arm[0])
    assert other.joint_names == other.joint_labels == NAMES
    assert other.joints_json() == [{"joint": 1, "name": "pan_joint"}, {"joint": 2, "name": "lift_joint"}]
    assert other.joints_line() == f"joints of robot 'mini_arm' ({arm[0]}): 1 pan_joint, 2 lift_joint"
    assert shipped.joint_labels[3] == "elbow flex./ext." and shipped.joint_names[3] == "elbow_flexion_extension"
    assert shipped.joint_title(0) == "joint 1 (shoulder flex./ext.)"
    assert [r.joint_title(1) for r in (shipped, other)] == ["joint 2 (shoulder abd./add.)",
                                                            "joint 2 (lift_joint)"]     # figure titles
    tracking = get_scenario("tracking", 2)
    assert tracking.on(shipped) is tracking and tracking.on(other).initial_source == "scenario 'tracking'"


def test_simulate_names_the_joints_of_the_file(arm, capsys):
    robot, gains, _ = arm
    argv = ["simulate", "--controller", "dic", "--gains", gains, "--robot", robot, "--duration", "0.05",
            "--plant", "nominal", "--no-progress"]
    status, out, err = _run([*argv, "--delta"], capsys)
    assert status == 0, err
    assert f"joints of robot 'mini_arm' ({robot}): 1 pan_joint, 2 lift_joint" in out
    assert "initial state (scenario 'tracking')" in out
    assert [line.split()[-1] for line in out.splitlines() if line.strip()[:1] in "12" and "." in line
            and line.split()[-1] in NAMES] == NAMES          # the Delta table names each joint
    _no_exoskeleton(out)
    status, out, err = _run([*argv, "--json"], capsys)
    res = json.loads(out)["results"][0]
    assert status == 0 and res["joints"] == load_robot(robot).joints_json()
    _no_exoskeleton(out)


def test_codegen_comments_name_the_robot_and_its_joints(arm, capsys):
    robot, gains, d = arm
    out = d / "gen"
    status, printed, err = _run(["codegen", "--out", out, "--robot", robot, "--gains", gains], capsys)
    assert status == 0, err
    assert "1 pan_joint, 2 lift_joint" in printed
    for name in ("exo_model.h", "main.c", "exo_controller.h", "controller_main.c"):
        text = (out / name).read_text()
        assert f"robot 'mini_arm' ({robot})" in text and " *   [0] pan_joint\n *   [1] lift_joint" in text, name
        _no_exoskeleton(text)
    assert "from the initial state of scenario 'tracking'" in (out / "controller_main.c").read_text()


@pytest.fixture
def stub_verify(monkeypatch):
    """The verification stubbed: one report per joint, whatever the gains."""
    def verify(gs, deltas, **kwargs):
        joints = [SimpleNamespace(to_json=lambda j=j: {"joint": j, "verdict": "not certified"})
                  for j in range(1, gs.n_joints + 1)]
        return SimpleNamespace(joints=joints, delta_basis="--delta", exit_status=lambda require: 1,
                               certificate_entries=list)

    monkeypatch.setattr(lyapunov, "verify_gains", verify)
    monkeypatch.setattr(lyapunov, "format_table", lambda reports: "")


def test_verify_names_the_joints_of_the_file(arm, stub_verify, capsys):
    robot, gains, _ = arm
    argv = ["--controller", "dic", "--gains", gains, "--robot", robot, "--delta", "1"]
    status, out, _ = _run([*argv, "--json"], capsys)
    assert status == 1 and [(j["joint"], j["name"]) for j in json.loads(out)["joints"]] == [(1, NAMES[0]),
                                                                                          (2, NAMES[1])]
    status, out, _ = _run(argv, capsys)
    assert out.splitlines()[1] == f"joints of robot 'mini_arm' ({robot}): 1 pan_joint, 2 lift_joint"
    _no_exoskeleton(out)


def test_the_papers_tables_only_on_the_shipped_robot():
    """A copy of the shipped robot file is another robot: its tables carry no paper numbers."""
    from exo_verify.simulate.experiments import SimulationResult, format_comparison
    from exo_verify.symbolic_model.robot import default_robot_path, robot_from_dict

    copy = robot_from_dict(yaml.safe_load(default_robot_path().read_text()), "copy.yaml")
    metrics = [dict(rmse=0.1, max_tau=1.0, settling_time=1.0, chattering=0.0, energy=1.0)] * 5
    run = SimpleNamespace(t=[0.0, 1.0])
    loop = SimpleNamespace(describe=lambda controllers: "loop")
    tables = [format_comparison([SimulationResult("dic", "tracking", metrics, run, loop, "nominal", 0.01,
                                                  robot=robot)]) for robot in (load_robot(None), copy)]
    assert "(0.2634)" in tables[0] and "joints of the shipped exoskeleton: 1 shoulder_flexion_extension" in tables[0]
    assert "(0.2634)" not in tables[1] and "not compared with the paper's Tables 3-4" in tables[1]
    assert "joints of robot 'exo5-upper-limb' (copy.yaml): 1 shoulder_flexion_extension" in tables[1]


def test_check_names_the_joints_of_the_robot_its_certificate_records(arm, capsys):
    """``check`` of a per-joint certificate of the arm names the arm's joints; an old certificate
    without the robot record, checked without ``--robot``, lists joint numbers only (joint 1 alone of a
    robot of several joints too: a one-joint gains file stands for every joint)."""
    robot, gains, d = arm
    cert = d / "arm_cert.json"
    status, _, _ = _run(["--controller", "dic", "--gains", gains, "--robot", robot, "--delta", "1",
                         "--certificate", cert], capsys)
    assert status == 0
    status, out, _ = _run(["check", cert, "--robot", robot, "--no-progress"], capsys)
    lines = out.splitlines()
    assert status == 0 and lines[0] == f"joints of robot 'mini_arm' ({robot}): 1 pan_joint, 2 lift_joint"
    assert lines[1].startswith("joint 1 (pan_joint): dic k1=10.0") and "PROVEN" in lines[1]
    assert lines[2].startswith("joint 2 (lift_joint): dic k1=10.0") and "PROVEN" in lines[2]
    _no_exoskeleton(out)
    old = json.loads(cert.read_text())
    old.pop("robot")
    cert.write_text(json.dumps(old))
    status, out, err = _run(["check", cert, "--no-progress"], capsys)
    assert status == 0 and out.startswith("joint 1: dic k1=10.0") and "does not say which robot" in err

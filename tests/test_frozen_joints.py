"""Frozen joints (the ``freeze`` key of a URDF's side file): the Panda with its fingers frozen against
Pinocchio's reduced model, the robot record, and every refusal (one line, exit 2)."""

import re
import shutil
from pathlib import Path

import pytest
from robot_compare import compare

from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.lyapunov.robot_record import robot_record
from exo_verify.robot_identity import compare_records, read_record
from exo_verify.symbolic_model import build_model, load_robot

pytest.importorskip("yourdfpy")

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "robots" / "panda.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def _panda(tmp_path, side=None):
    """A copy of the shipped Panda example with the side file ``side`` (None: none)."""
    path = tmp_path / "panda.urdf"
    shutil.copy(EXAMPLE, path)
    if side is not None:
        (tmp_path / "panda.uncertainty.yaml").write_text(side)
    return str(path)


def _reduced(pin, path, values: dict):
    """Pinocchio's model of the URDF (mimic ignored: every joint moves) reduced by locking ``values``."""
    full = pin.buildModelFromUrdf(path)
    q = pin.neutral(full)
    ids = [full.getJointId(name) for name in values]
    for jid, v in zip(ids, values.values()):
        q[full.joints[jid].idx_q] = v
    return pin.buildReducedModel(full, ids, q)


def test_the_shipped_panda_loads_with_its_fingers_frozen():
    robot = load_robot(str(EXAMPLE))
    assert robot.n == 7 and robot.joint_names == [f"panda_joint{k}" for k in range(1, 8)]
    assert dict(robot.frozen) == {FINGERS[0]: 0.04, FINGERS[1]: 0.04}   # the mimic follows its leader
    assert any("frozen joints" in note and "panda_finger_joint2 = 0.04" in note for note in robot.notes)


def test_frozen_panda_against_pinocchio_reduced_model(tmp_path):
    """Fingers frozen asymmetrically (the follower given its own value) and a revolute joint frozen
    too: M, C, G, inverse and forward dynamics equal Pinocchio's reduced model to 1e-10."""
    pin = pytest.importorskip("pinocchio")
    from pinocchio_reference import PinocchioReference

    values = {"panda_joint4": -1.2, FINGERS[0]: 0.03, FINGERS[1]: 0.01}
    path = _panda(tmp_path, f"freeze: {{{FINGERS[0]}: 0.03, {FINGERS[1]}: 0.01}}\n")   # the side file's ...
    model = build_model(load_robot(path, freeze={"panda_joint4": -1.2}))               # ... and --freeze-joints
    assert model.n == 6 and dict(model.robot.frozen) == {"panda_joint4": -1.2, FINGERS[0]: 0.03, FINGERS[1]: 0.01}
    worst = compare(model, PinocchioReference(model.robot, _reduced(pin, path, values)), 100, seed=3)
    assert max(worst.values()) < 1e-10, worst
    other = compare(model, PinocchioReference(model.robot, _reduced(pin, path, dict(values, panda_joint4=-1.1))),
                    5, seed=3)
    assert other["G"] > 1e-3    # the comparison sees the frozen value


def test_frozen_joints_are_in_the_robot_record(tmp_path):
    path = _panda(tmp_path, f"freeze: {{{FINGERS[0]}: 0.04}}\n")
    open_hand = robot_record(path)
    assert open_hand["frozen"] == {FINGERS[0]: 0.04, FINGERS[1]: 0.04}
    assert read_record(open_hand, "g.yaml: robot") == open_hand
    assert compare_records(open_hand, robot_record(path), "g.yaml") is None
    (tmp_path / "panda.uncertainty.yaml").write_text(f"freeze: {{{FINGERS[0]}: 0.01}}\n")
    with pytest.raises(InputError, match=re.escape("frozen joints differ: panda_finger_joint1 = 0.04, "
                                                   "panda_finger_joint2 = 0.04 recorded, panda_finger_joint1 = 0.01, "
                                                   "panda_finger_joint2 = 0.01 here")):
        compare_records(open_hand, robot_record(path), "g.yaml")
    with pytest.raises(InputError, match=r"g.yaml: robot.frozen.x: expected a number"):
        read_record(dict(open_hand, frozen={"x": "abc"}), "g.yaml: robot")


ALL_ARM = ", ".join(f"panda_joint{k}: {-1.0 if k == 4 else 0.1}" for k in range(1, 8))
BAD = {
    "unknown joint": ("freeze: {ghost_joint: 0.0}\n", "panda.uncertainty.yaml: freeze: no joint named ghost_joint in"),
    "value not a number": (f"freeze: {{{FINGERS[0]}: abc}}\n",
                           f"panda.uncertainty.yaml: freeze.{FINGERS[0]}: expected a number, got 'abc'"),
    "value not finite": (f"freeze: {{{FINGERS[0]}: .nan}}\n", f"freeze.{FINGERS[0]}: must be finite"),
    "value outside the limits": (f"freeze: {{{FINGERS[0]}: 0.05}}\n",
                                 f"freeze.{FINGERS[0]}: 0.05 is outside the joint's range [0, 0.04]"),
    "revolute value outside the limits": ("freeze: {panda_joint4: 0.5}\n",
                                          "freeze.panda_joint4: 0.5 is outside the joint's range [-3.0718, -0.0698]"),
    "every joint frozen": (f"freeze: {{{ALL_ARM}, {FINGERS[0]}: 0.0}}\n",
                           "freeze: every moving joint of"),
    "fixed joint": ("freeze: {panda_joint8: 0.0}\n", "freeze.panda_joint8: a fixed joint cannot be frozen"),
    "malformed list": (f"freeze: [{FINGERS[0]}=0.04]\n", "freeze: expected a mapping from joint names to values"),
    "malformed text": (f"freeze: {FINGERS[0]}=0.04\n", "freeze: expected a mapping from joint names to values"),
    "unknown key": (f"frieze: {{{FINGERS[0]}: 0.04}}\n", "expected a mapping with 'default' and optionally"),
    "mimic not frozen": (f"freeze: {{{FINGERS[1]}: 0.01}}\n",
                         f"joint '{FINGERS[0]}': prismatic joints are not supported"),
    "no side file": (None, f"joint '{FINGERS[0]}': prismatic joints are not supported (only revolute, continuous "
                           f"and fixed); freeze it in panda.uncertainty.yaml"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_freeze_is_one_line_exit_2(tmp_path, capsys, case):
    side, expected = BAD[case]
    path = _panda(tmp_path, side)
    assert main(["model", "--robot", path]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0] and str(tmp_path) in lines[0], err
    assert out == ""


def test_a_mimic_joint_whose_leader_moves_names_the_way_out(tmp_path):
    text = Path(_panda(tmp_path)).read_text().replace('type="prismatic"', 'type="revolute"')
    (tmp_path / "panda.urdf").write_text(text)
    with pytest.raises(InputError, match=re.escape(f"joint '{FINGERS[1]}': mimic joints are not supported (joint "
                                                   f"coupled to '{FINGERS[0]}'); freeze it or '{FINGERS[0]}'")):
        load_robot(str(tmp_path / "panda.urdf"))


def test_a_follower_is_frozen_at_multiplier_value_plus_offset(tmp_path, capsys):
    path = _panda(tmp_path, f"freeze: {{{FINGERS[0]}: 0.04}}\n")
    text = Path(path).read_text()
    mimic = f'<mimic joint="{FINGERS[0]}"/>'
    Path(path).write_text(text.replace(mimic, f'<mimic joint="{FINGERS[0]}" multiplier="0.5" offset="0.01"/>'))
    assert dict(load_robot(path).frozen) == {FINGERS[0]: 0.04, FINGERS[1]: 0.5 * 0.04 + 0.01}
    Path(path).write_text(text.replace(mimic, f'<mimic joint="{FINGERS[0]}" multiplier="2"/>'))
    assert main(["model", "--robot", path]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(f"freeze.{FINGERS[1]}: 0.08 (mimics '{FINGERS[0]}', frozen at 0.04) is outside the joint's "
                        f"range [0, 0.04]") and len(err.splitlines()) == 1, err


BAD_OPTION = {
    "no value": (FINGERS[0], f"--freeze-joints: expected NAME=VALUE items separated by commas, got '{FINGERS[0]}'"),
    "empty item": (f"{FINGERS[0]}=0.01,", "--freeze-joints: expected NAME=VALUE items separated by commas, got ''"),
    "not a number": (f"{FINGERS[0]}=abc", f"--freeze-joints: {FINGERS[0]}: expected a number, got 'abc'"),
    "not finite": (f"{FINGERS[0]}=inf", f"--freeze-joints: {FINGERS[0]}: must be finite"),
    "twice": (f"{FINGERS[0]}=0.01,{FINGERS[0]}=0.02", f"--freeze-joints: joint '{FINGERS[0]}' given twice"),
    "unknown joint": ("ghost=0", "--freeze-joints: no joint named ghost in"),
    "outside the limits": ("panda_joint7=3", "--freeze-joints: panda_joint7: 3 is outside the joint's range"),
    "every joint": (ALL_ARM.replace(": ", "=").replace(" ", ""), "--freeze-joints: every moving joint of"),
}


@pytest.mark.parametrize("case", sorted(BAD_OPTION))
def test_bad_freeze_option_is_one_line_exit_2(tmp_path, capsys, case):
    text, expected = BAD_OPTION[case]
    path = _panda(tmp_path, f"freeze: {{{FINGERS[0]}: 0.04}}\n")
    assert main(["model", "--robot", path, "--freeze-joints", text]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0] and out == "", err


def test_freeze_option_needs_a_urdf_robot(capsys):
    yaml_robot = str(EXAMPLE.parent / "asymmetric5.yaml")
    for argv, expected in ((["model", "--freeze-joints", "a=1"], "--freeze-joints: needs --robot FILE (a URDF)"),
                           (["model", "--robot", yaml_robot, "--freeze-joints", "a=1"],
                            f"--freeze-joints: freezing joints needs a URDF robot; {yaml_robot} is a YAML robot")):
        assert main(argv) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and expected in lines[0], lines


def test_freeze_option_is_in_the_record_and_refuses_gains_of_other_fingers(capsys):
    """The shipped Panda gains (fingers at 0.04) with the fingers frozen at 0.01: exit 2 before any
    work, one line naming both sets of frozen joints; at 0.04 the record is the shipped file's."""
    from types import SimpleNamespace

    from exo_verify.cli.options import resolve_robot

    gains = str(EXAMPLE.parents[1] / "gains" / "panda_dic.yaml")
    args = SimpleNamespace(robot=str(EXAMPLE), freeze_joints=f"{FINGERS[0]}=0.04")
    resolve_robot(args)
    assert robot_record(args.robot) == robot_record(str(EXAMPLE))   # the same frozen joints as the side file
    args = SimpleNamespace(robot=str(EXAMPLE), freeze_joints=f"{FINGERS[0]}=0.01")
    resolve_robot(args)
    assert robot_record(args.robot)["frozen"] == {FINGERS[0]: 0.01, FINGERS[1]: 0.01}
    assert main(["--controller", "dic", "--gains", gains, "--robot", str(EXAMPLE),
                 "--freeze-joints", f"{FINGERS[0]}=0.01"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "frozen joints differ: panda_finger_joint1 = 0.04, panda_finger_joint2 = 0.04 " \
                               "recorded, panda_finger_joint1 = 0.01, panda_finger_joint2 = 0.01 here" in lines[0]


def test_robot_certificate_premises_carry_the_frozen_joints(tmp_path):
    """A robot certificate's ``robot_frozen`` is applied when its robot is rebuilt, and checked."""
    from exo_verify.lyapunov.robot.premises import check_robot_files, robot_digests

    path = _panda(tmp_path, f"freeze: {{{FINGERS[0]}: 0.04}}\n")
    prem = {"robot_file": path, "robot_name": "panda", **robot_digests(path)}
    check_robot_files(dict(prem, robot_frozen={"panda_joint7": 0.3}))
    with pytest.raises(InputError, match="robot.robot_frozen: panda_joint7: 9 is outside the joint's range"):
        check_robot_files(dict(prem, robot_frozen={"panda_joint7": 9.0}))

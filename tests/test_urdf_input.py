"""URDF files: what is read (fixed-joint merging, rpy, odd axes, side uncertainty) and what is refused."""

import re

import numpy as np
import pytest
from robot_compare import compare

from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.symbolic_model import build_model

pytest.importorskip("yourdfpy")

INERTIA = '<inertia ixx="{a}" ixy="{xy}" ixz="{xz}" iyy="{b}" iyz="{yz}" izz="{c}"/>'


def _inertial(mass=1.0, xyz="0.05 -0.02 0.1", rpy="0.3 -0.4 0.7", a=0.02, b=0.025, c=0.03):
    return (f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>'
            + INERTIA.format(a=a, b=b, c=c, xy=0.05 * a, xz=-0.1 * a, yz=0.07 * a) + "</inertial>")


def arm(extra_links="", extra_joints="", j2_type="revolute", l2_inertial=None, j1_extra=""):
    """A 2-joint arm with a fixed tool body (merged into link2), rpy everywhere, a skew joint axis."""
    l2 = _inertial(0.8, "0.1 0.02 -0.03", "-0.2 0.5 0.1") if l2_inertial is None else l2_inertial
    return f"""<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"><visual><geometry><mesh filename="package://missing/meshes/base.stl"/></geometry></visual></link>
  <link name="link1">{_inertial()}<visual><geometry><mesh filename="/no/such/mesh.dae"/></geometry></visual></link>
  <link name="link2">{l2}</link>
  <link name="tool">{_inertial(0.3, "0 0 0.04", "0.1 0.2 0.3", 0.001, 0.0012, 0.0015)}</link>
  {extra_links}
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0.01 0.02 0.3" rpy="0.1 -0.2 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>{j1_extra}</joint>
  <joint name="j2" type="{j2_type}"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.2 -0.05 0.1" rpy="1.2 0.1 -0.4"/><axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-7" upper="7" effort="10" velocity="2"/></joint>
  <joint name="tool_fixed" type="fixed"><parent link="link2"/><child link="tool"/>
    <origin xyz="0.3 0.01 -0.02" rpy="0.4 0.3 -0.2"/></joint>
  {extra_joints}
</robot>
"""


def _write(tmp_path, text, name="arm.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_small_arm_against_pinocchio_urdf_parser(tmp_path):
    pin = pytest.importorskip("pinocchio")
    from pinocchio_reference import PinocchioReference

    path = _write(tmp_path, arm())       # mesh files are missing: must not matter
    model = build_model(path)
    assert model.n == 2 and model.robot.joint_names == ["j1", "j2"]
    assert np.allclose(model.robot.limits, [[-2.5, 2.5], [-7, 7]])
    assert abs(model.robot.links[1].mass - 1.1) < 1e-15      # the fixed tool is merged into link2
    worst = compare(model, PinocchioReference(model.robot, pin.buildModelFromUrdf(path)), 1000, seed=31)
    assert max(worst.values()) < 1e-9, worst


def test_uncertainty_file_beside_the_urdf(tmp_path):
    path = _write(tmp_path, arm())
    assert "default +-10% mass" in build_model(path).robot.notes[0]
    (tmp_path / "arm.uncertainty.yaml").write_text(
        "default: {mass: 0.2, com: 0.1, inertia: 0.3}\njoints:\n  j2: {mass: 0.05, com: 0, inertia: 0}\n")
    robot = build_model(path).robot
    assert robot.notes == ()
    assert robot.uncertainty["mass"].tolist() == [0.2, 0.05] and robot.uncertainty["inertia"].tolist() == [0.3, 0.0]
    (tmp_path / "arm.uncertainty.yaml").write_text("default: {mass: 0.2, com: 0.1, inertia: 0.3}\njoints: {j9: {}}\n")
    with pytest.raises(InputError, match="no moving joint named j9"):
        build_model(path)


LOOP_LINK = '<link name="extra"/>'
BAD = {
    "loop: a link with two parents": (
        arm(extra_joints='<joint name="j3" type="revolute"><parent link="base"/><child link="link2"/>'
                         '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'),
        "link 'link2' has two parents"),
    "missing parent link": (
        arm(extra_joints='<joint name="j3" type="fixed"><parent link="ghost"/><child link="tool"/></joint>'),
        "joint 'j3': parent link 'ghost' is not defined"),
    "zero inertia": (arm(l2_inertial=_inertial(0.8, a=0, b=0, c=0)), "link 'link2' inertial: zero inertia tensor"),
    "non-positive-definite inertia": (arm(l2_inertial=_inertial(0.8, a=0.02, b=-0.01, c=0.03)),
                                      "link 'link2' inertial inertia: inertia matrix is not positive definite"),
    "prismatic joint": (arm(j2_type="prismatic"), "joint 'j2': prismatic joints are not supported"),
    "floating joint": (arm(j2_type="floating"), "joint 'j2': floating joints are not supported"),
    "mimic joint": (arm(j1_extra='<mimic joint="j2" multiplier="1"/>'), "joint 'j1': mimic joints are not supported"),
    "malformed XML": (arm().replace("</robot>", "</robo>"), "malformed XML"),
    "non-finite joint origin": (arm().replace('xyz="0.2 -0.05 0.1"', 'xyz="0.2 nan 0.1"'),
                                "joint 'j2' origin xyz: must be finite, got nan"),
    "infinite inertial origin": (arm(l2_inertial=_inertial(0.8, xyz="0.1 inf 0")),
                                 "link 'link2' inertial origin xyz: must be finite, got inf"),
    "triangle inequality": (arm(l2_inertial=_inertial(0.8, a=0.01, b=0.01, c=0.05)), "violate the triangle inequality"),
    "limit beyond two turns": (arm().replace('lower="-2.5" upper="2.5"', 'lower="-180" upper="180"'),
                               "joint 'j1' limit: [-180, 180] exceeds two turns"),
    "limit not a number": (arm().replace('lower="-2.5"', 'lower="abc"'),
                           "joint 'j1' limit lower: expected a number, got 'abc'"),
    "link defined twice": (arm(extra_links='<link name="link2"/>'), "link 'link2': defined twice"),
    "joint defined twice": (arm(extra_links='<link name="x"/>', extra_joints=(
        '<joint name="j2" type="fixed"><parent link="tool"/><child link="x"/></joint>')), "joint 'j2': defined twice"),
    "implausible mass": (arm(l2_inertial=_inertial(1e30)), "link 'link2' inertial mass: 1e+30 kg exceeds"),
    "implausible inertia": (arm(l2_inertial=_inertial(0.8, a=1e30, b=1e30, c=1e30)),
                            "link 'link2' inertial inertia: principal moment"),
    "tiny inertia": (arm(l2_inertial=_inertial(0.8, a=1e-30, b=1e-30, c=1e-30)),
                     "link 'link2' inertial inertia: principal moment"),
    "far joint origin": (arm().replace('xyz="0.2 -0.05 0.1"', 'xyz="0.2 1e5 0.1"'),
                         "joint 'j2' origin xyz: 100000 m exceeds"),
    "far inertial origin": (arm(l2_inertial=_inertial(0.8, xyz="0.1 -200 0")),
                            "link 'link2' inertial origin xyz: -200 m exceeds"),
    "partial inertia": (arm().replace(' ixy="0.001"', '', 1), "inertial inertia: missing ixy"),
    "two numbers for xyz": (arm().replace('xyz="0.2 -0.05 0.1"', 'xyz="0.2 -0.05"'),
                            "joint 'j2' origin xyz: expected 3 numbers"),
}


def test_unreadable_urdf_files(tmp_path, capsys):
    """Not UTF-8, larger than the accepted size, or a URDF given as a gains file: one line, exit 2."""
    latin = tmp_path / "latin.urdf"
    latin.write_bytes(arm().replace("test_arm", "test_\xe9").encode("latin-1"))
    big = tmp_path / "big.urdf"
    big.write_text(arm() + "<!--" + "x" * (10 * 2**20) + "-->")
    good = _write(tmp_path, arm())
    for argv, expected in ((["model", "--robot", str(latin)], "latin.urdf: not UTF-8 text (byte 0xe9"),
                           (["model", "--robot", str(big)], "larger than the 10 MB accepted for a robot file"),
                           (["--controller", "dic", "--gains", good], "arm.urdf: XML (a URDF robot description?), "
                                                                      "not a YAML gains file")):
        assert main(argv) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and expected in lines[0], lines


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_urdf_is_one_line_exit_2(tmp_path, capsys, case):
    text, expected = BAD[case]
    path = _write(tmp_path, text)
    with pytest.raises(InputError, match=re.escape(expected)):
        build_model(path)
    assert main(["model", "--robot", path]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and path in lines[0] and expected in lines[0], err
    assert out == "" and sorted(p.name for p in tmp_path.iterdir()) == ["arm.urdf"]


def test_small_arm_matches_the_lagrange_reference(tmp_path):
    model = build_model(_write(tmp_path, arm()))
    rng = np.random.default_rng(32)
    p = model.p_nominal
    for _ in range(20):
        q, dq = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        for ours, ref in ((model.M(q), model.reference["M"](q, p)), (model.C(q, dq), model.reference["C"](q, dq, p)),
                          (model.G(q), model.reference["G"](q, p))):
            assert np.abs(np.array(ours) - np.array(ref)).max() < 1e-10

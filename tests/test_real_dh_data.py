"""Real DH data: massless links, point masses, long joint ranges, motor inertia, friction, base and tool."""

import copy

import numpy as np
import pytest
import yaml
from conftest import EXAMPLES
from robot_compare import compare
from test_joint_conventions import dh_to_mdh

from exo_verify.errors import InputError
from exo_verify.symbolic_model import build_model
from exo_verify.symbolic_model.kinematics import tool_frame
from exo_verify.symbolic_model.robot import robot_from_dict

BASE = {"xyz": [0.1, -0.2, 0.4], "rpy": [0.3, -0.5, 1.1]}
TOOL = {"xyz": [0.02, 0.03, 0.15], "rpy": [-0.4, 0.2, 0.6]}


def real_data() -> dict:
    data = yaml.safe_load((EXAMPLES / "robots" / "asymmetric5.yaml").read_text())
    data.update(base=BASE, tool=TOOL)
    links = data["links"]
    links[1].update(mass=0, inertia=[[0, 0, 0]] * 3)                  # massless link
    links[2].update(inertia=[[0, 0, 0]] * 3)                          # point mass
    links[4]["limits"] = [-float(np.radians(400)), float(np.radians(400))]          # beyond one turn
    links[0]["drive"] = {"motor_inertia": 2.0e-4, "gear_ratio": 62.6}
    links[3]["drive"] = {"armature": 0.05}
    links[0]["friction"] = {"viscous": 1.5, "coulomb": 0.4}
    links[4]["friction"] = {"viscous": 0.2, "coulomb": [0.1, -0.15]}   # asymmetric
    return data


@pytest.fixture(scope="module", params=["dh", "mdh"])
def real_model(request, tmp_path_factory):
    data = real_data() if request.param == "dh" else dh_to_mdh(real_data())
    path = tmp_path_factory.mktemp("real") / f"real_{request.param}.yaml"
    path.write_text(yaml.safe_dump(data))
    return build_model(str(path))


def test_drive_terms_are_read(real_model):
    links = real_model.robot.links
    assert abs(links[0].armature - 2.0e-4 * 62.6 ** 2) < 1e-15 and links[3].armature == 0.05
    assert (links[0].viscous, links[0].coulomb, links[1].mass) == (1.5, 0.4, 0.0)
    assert real_model.robot.base is not None and real_model.robot.tool is not None


def test_real_data_against_pinocchio_at_1000_states(real_model):
    pytest.importorskip("pinocchio")
    from pinocchio_reference import PinocchioReference

    worst = compare(real_model, PinocchioReference(real_model.robot), 1000, seed=41, q_range=7.0)
    assert max(worst.values()) < 1e-9, worst


def test_armature_is_on_the_diagonal_and_friction_in_the_dynamics(real_model):
    plain = build_model(robot_from_dict({**real_data(), "links": [
        {k: v for k, v in link.items() if k not in ("drive", "friction")} for link in real_data()["links"]]}))
    if real_model.robot.convention != "dh":
        pytest.skip("checked once, on the DH form")
    rng = np.random.default_rng(42)
    q, dq, ddq = (rng.uniform(-2, 2, 5) for _ in range(3))
    dM = np.array(real_model.M(q)) - np.array(plain.M(q))
    assert np.allclose(dM, np.diag([2.0e-4 * 62.6 ** 2, 0, 0, 0.05, 0]), atol=1e-12)
    dtau = np.array(real_model.inverse_dynamics(q, dq, ddq) - plain.inverse_dynamics(q, dq, ddq)).ravel()
    friction = np.array([1.5 * dq[0] + 0.4 * np.sign(dq[0]), 0, 0, 0, 0.2 * dq[4] + (0.1 if dq[4] > 0 else -0.15)])
    assert np.allclose(dtau, friction + np.diag(dM) * ddq, atol=1e-12)
    assert np.allclose(np.array(real_model.C(q, dq)), np.array(plain.C(q, dq)), atol=1e-12)


def test_tool_frame_against_pinocchio(real_model):
    pin = pytest.importorskip("pinocchio")
    from pinocchio_reference import PinocchioReference

    pm = PinocchioReference(real_model.robot).model
    Rt, pt = (np.array(x, float) for x in real_model.robot.tool)
    joint = pm.njoints - 1
    link_in_joint = _link_in_joint(real_model.robot)
    frame = pin.Frame("tool", joint, 0, link_in_joint * pin.SE3(Rt, pt), pin.FrameType.OP_FRAME)
    fid = pm.addFrame(frame)
    pd = pm.createData()
    rng = np.random.default_rng(43)
    for q in rng.uniform(-3, 3, (50, 5)):
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        R, o = tool_frame(real_model.robot, q)
        assert np.allclose(np.array(R), pd.oMf[fid].rotation, atol=1e-12)
        assert np.allclose(np.array(o).ravel(), pd.oMf[fid].translation, atol=1e-12)


def _link_in_joint(robot):
    """The last link frame in Pinocchio's last joint frame (DH: Rz(offset) Tz(d) Tx(a) Rx(alpha); MDH: Tz(d))."""
    import pinocchio as pin
    from pinocchio_reference import link_placement

    link = robot.links[-1]
    if robot.convention == "mdh":
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, link.d]))
    R, p = link_placement(link)
    return pin.SE3(R, p)


def test_triangle_inequality_names_the_inequality_and_the_excess():
    data = copy.deepcopy(real_data())
    data["links"][0]["inertia"] = [[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0.05]]
    with pytest.raises(InputError) as err:
        robot_from_dict(data, "arm.yaml")
    msg = str(err.value)
    assert "links[0].inertia" in msg and "I1 + I2 >= I3: 0.01 + 0.02 < 0.05 by 0.02" in msg and "not physical" in msg


@pytest.mark.parametrize("change, message", [
    (lambda d: d["links"][1].update(mass=0), "0 with a nonzero inertia"),
    (lambda d: d["links"][4].update(mass=0, inertia=[[0, 0, 0]] * 3), "the last link is massless"),
    (lambda d: d["links"][0].update(limits=[-800, 800]), "exceeds two turns"),
    (lambda d: d["links"][0].update(drive={"armature": 0.1, "gear_ratio": 3}), "either armature"),
    (lambda d: d["links"][0].update(friction={"viscous": -1}), "must not be negative"),
    (lambda d: d.update(base={"xyz": [0, 0]}), "base.xyz: expected 3 numbers"),
    (lambda d: d["links"][0].update(friction={"coulomb": [-0.1, 0.2]}), "positive-velocity torque >= 0"),
    (lambda d: d["links"][0].update(drive={"motor_inertia": 1e300, "gear_ratio": 1e300}), "not a finite number"),
])
def test_bad_real_data(change, message):
    data = yaml.safe_load((EXAMPLES / "robots" / "asymmetric5.yaml").read_text())
    change(data)
    with pytest.raises(InputError, match=message):
        robot_from_dict(data, "arm.yaml")


def test_real_data_matches_the_lagrange_reference(real_model):
    """The Lagrange form (with the rotors' kinetic energy 1/2 armature dq^2) agrees with the fast path."""
    rng = np.random.default_rng(44)
    p = real_model.p_nominal
    for _ in range(20):
        q, dq = rng.uniform(-3, 3, 5), rng.uniform(-2, 2, 5)
        for ours, ref in ((real_model.M(q), real_model.reference["M"](q, p)),
                          (real_model.C(q, dq), real_model.reference["C"](q, dq, p)),
                          (real_model.G(q), real_model.reference["G"](q, p))):
            assert np.abs(np.array(ours) - np.array(ref)).max() < 1e-10

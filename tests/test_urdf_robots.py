"""URDF robots no one here wrote (example-robot-data) against Pinocchio's own URDF parser."""

import numpy as np
import pytest
from robot_compare import compare
from urdf_robots import arm_urdf

from exo_verify.symbolic_model import build_model

TOL = 1e-9
N_STATES = 1000


@pytest.fixture(scope="module")
def urdf_models(tmp_path_factory):
    pytest.importorskip("yourdfpy")
    tmp, cache = tmp_path_factory.mktemp("urdf"), {}

    def get(name):
        if name not in cache:
            path = arm_urdf(name, tmp)
            cache[name] = (path, build_model(str(path)))
        return cache[name]
    return get


@pytest.mark.parametrize("name, n", [("ur5", 6), ("panda", 7), ("kinova", 6), ("ur10", 6)])
def test_urdf_arm_against_pinocchio_urdf_parser(urdf_models, name, n):
    pin = pytest.importorskip("pinocchio")
    from pinocchio_reference import PinocchioReference

    path, model = urdf_models(name)
    assert model.n == n
    ref = PinocchioReference(model.robot, pin.buildModelFromUrdf(str(path)))
    assert ref.model.nv == n
    worst = compare(model, ref, N_STATES, seed=21)
    print(f"{name}: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()) + f" over {N_STATES} states")
    assert max(worst.values()) < TOL, worst


def test_urdf_limits_and_continuous_joints(urdf_models):
    _, ur5 = urdf_models("ur5")
    assert np.allclose(ur5.robot.limits[0], [-6.28318530718, 6.28318530718])
    _, kinova = urdf_models("kinova")
    assert np.allclose(kinova.robot.limits[0], [-np.pi, np.pi])   # j2s6s200_joint_1 is continuous
    assert any("uncertainty: default" in note for note in kinova.robot.notes)


def test_urdf_robot_on_the_command_line(urdf_models, tmp_path, capsys):
    import json

    from exo_verify.cli.main import main

    path, _ = urdf_models("ur5")
    assert main(["model", "--robot", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["convention"] == "urdf" and len(summary["joints"]) == 6
    assert summary["joints"][0]["axis"] == [0.0, 0.0, 1.0] and "uncertainty: default" in summary["notes"][0]
    assert main(["codegen", "--robot", str(path), "--out", str(tmp_path / "gen")]) == 0
    assert (tmp_path / "gen" / "exo_model.c").is_file()

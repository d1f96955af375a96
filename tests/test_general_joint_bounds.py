"""The robot-level interval enclosure (model_bounds, written on the model's own Functions) on robots
of the general joint model: URDF and modified DH; Coulomb friction is refused there."""

import numpy as np
import pytest
import yaml
from conftest import EXAMPLES
from test_joint_conventions import dh_to_mdh

from exo_verify.errors import InputError
from exo_verify.lyapunov.robot.model_bounds import ModelRegion, model_bounds
from exo_verify.symbolic_model import build_model
from exo_verify.symbolic_model.robot import robot_from_dict

SMALL = ModelRegion.uniform(5, 1e-3, 1e-2, 10.0, 10.0)


def contains_samples(r, tol: float = 1e-11):
    """The enclosure holds every sampled value (up to the samples' own float rounding)."""
    assert r.established and r.n_samples > 0
    assert np.all(r.b_lo <= r.sampled_b_lo + tol) and np.all(r.sampled_b_hi <= r.b_hi + tol)
    assert np.all(r.sampled_coupling <= r.coupling + tol)
    assert np.all(r.sampled_delta_rest <= r.delta_rest)


def test_bounds_of_a_urdf_arm_contain_the_samples(tmp_path):
    pytest.importorskip("yourdfpy")
    from test_urdf_input import arm

    path = tmp_path / "arm.urdf"
    path.write_text(arm())
    model = build_model(str(path))
    r = model_bounds(model, "tracking", ModelRegion.uniform(2, 1e-3, 1e-2, 10.0, 10.0), uncertainty_scale=0.5,
                     budget=32, n_samples=200)
    contains_samples(r)
    assert np.all(r.b_lo < 1.0) and np.all(r.b_hi > 1.0)


@pytest.mark.slow
def test_bounds_of_a_modified_dh_robot_contain_the_samples():
    data = yaml.safe_load((EXAMPLES / "robots" / "asymmetric5.yaml").read_text())
    model = build_model(robot_from_dict(dh_to_mdh(data), "asymmetric5 (mdh)"))
    contains_samples(model_bounds(model, "tracking", SMALL, uncertainty_scale=0.1, budget=128))


def test_coulomb_friction_is_refused_by_the_robot_level_enclosure():
    data = yaml.safe_load((EXAMPLES / "robots" / "asymmetric5.yaml").read_text())
    data["links"][2]["friction"] = {"viscous": 0.3, "coulomb": 0.2}
    model = build_model(robot_from_dict(data, "arm.yaml"))
    with pytest.raises(InputError, match="arm.yaml: joint 'joint3': the robot-level enclosure needs a smooth model"):
        model_bounds(model, "tracking", SMALL, budget=8)

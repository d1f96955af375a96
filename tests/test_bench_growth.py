"""The arms of benchmarks/bench_growth.py: the shipped robot cut to k joints or extended to 6 and 7
joints builds through the package's own path and gives a symmetric positive-definite M."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_growth import arm_description  # noqa: E402


def test_cut_after_five_joints_is_the_shipped_robot():
    from exo_verify.symbolic_model import load_robot

    assert arm_description(5).links == load_robot().links
    assert arm_description(3).links == load_robot().links[:3]


@pytest.mark.parametrize("k", [6, 7])
def test_extended_arm_has_a_symmetric_positive_definite_mass_matrix(k):
    from exo_verify.symbolic_model import build_model

    robot = arm_description(k)
    assert robot.n == k and robot.links[5].name == "extra_joint_6"
    model = build_model(robot)
    rng = np.random.default_rng(k)
    for _ in range(5):
        q = rng.uniform(robot.limits[:, 0], robot.limits[:, 1])
        M = np.array(model.M(q))
        assert M.shape == (k, k)
        assert np.allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0

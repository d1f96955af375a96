"""Shared fixtures: models are derived once per test session."""

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

# compiled libraries of the tests go to a private cache, never the user's; set before pytest-xdist starts
# its workers, which inherit it, so each library is compiled once per run
os.environ.setdefault("EXO_VERIFY_CACHE", tempfile.mkdtemp(prefix="exo-verify-test-cache-"))


@pytest.fixture(scope="session")
def default_model():
    from exo_verify.symbolic_model import build_model

    return build_model()


@pytest.fixture(scope="session")
def asymmetric_model():
    from exo_verify.symbolic_model import build_model

    return build_model(str(EXAMPLES / "robots" / "asymmetric5.yaml"))


@pytest.fixture(params=["default", "asymmetric"])
def any_model(request, default_model, asymmetric_model):
    return default_model if request.param == "default" else asymmetric_model


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run the checks marked slow (CI runs them; the default run skips them)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow") or os.environ.get("EXO_VERIFY_SLOW_TESTS") == "1":
        return
    skip = pytest.mark.skip(reason="slow check: run with --runslow (CI does)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="module")
def two_joint(tmp_path_factory):
    """Elbow and wrist of the shipped robot as a 2-joint robot, with gains scaled from (8, 8, 2)."""
    d = tmp_path_factory.mktemp("robot2")
    data = yaml.safe_load((ROOT / "exo_verify" / "data" / "exo5.yaml").read_text())
    data["links"] = data["links"][3:5]
    data["name"] = "elbow-wrist"
    robot = d / "robot2.yaml"
    robot.write_text(yaml.safe_dump(data))
    from exo_verify.lyapunov.robot.model_bounds import ModelRegion, model_bounds
    from exo_verify.simulate.scenarios import get_scenario
    from exo_verify.symbolic_model import build_model
    from exo_verify.synthesis.robot_search import scaled_gains

    model = build_model(str(robot))
    z = np.zeros(2)
    mb = model_bounds(model, get_scenario("tracking", 2), ModelRegion(z, z, z, z), uncertainty_scale=0.1)
    g, _ = scaled_gains("dic", (8.0, 8.0, 2.0), mb.delta_rest, mb.coupling)
    gains = d / "gains2.yaml"
    gains.write_text(yaml.safe_dump({"controller": "dic", "gains": {k: [float(x) for x in v] for k, v in g.items()}}))
    return robot, gains, d

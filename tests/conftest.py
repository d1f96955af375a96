"""Shared fixtures: models are derived once per test session."""

import os
import tempfile
from pathlib import Path

import pytest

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

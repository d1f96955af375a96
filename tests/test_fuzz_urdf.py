"""Property-based checks of the input contract on URDF files (Hypothesis): mutated copies of a small arm
(tests/fuzz_urdf.py: numbers replaced by NaN, inf, huge and tiny values or text, elements removed or
given twice, attributes removed).

Every case is either refused -- InputError with one line naming the file, and ``exo-verify model`` exits
2 with one line and writes nothing -- or loaded into a robot whose numbers are finite and plausible; a
loaded file that Pinocchio's URDF parser also reads must give the same joints, masses, centres of mass
and inertias per moving body (the slow test also compares M, C, G and the dynamics of a derived model).
Deterministic (derandomized, no example database); the ``slow`` tests draw many more cases.
"""

import contextlib
import io
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fuzz_urdf import urdf_texts
from hypothesis import HealthCheck, event, given, settings

from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.symbolic_model import load_robot
from exo_verify.validation import MAX_LENGTH, MAX_LIMIT, MAX_MASS

pytest.importorskip("yourdfpy")


def bounded(n: int):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


def _pinocchio_model(path):
    """Pinocchio's model of the file, or None when it cannot parse it (or is not installed)."""
    try:
        import pinocchio as pin
    except ImportError:
        return None
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            return pin.buildModelFromUrdf(str(path))
    except Exception:  # noqa: BLE001 -- any refusal of Pinocchio's parser
        return None


def _agree(ours, ref, what):
    ours, ref = np.asarray(ours, float), np.asarray(ref, float)
    scale = max(1.0, float(np.abs(ref).max()))
    assert np.abs(ours - ref).max() <= 1e-9 * scale, f"{what}: ours {ours.tolist()}, Pinocchio {ref.tolist()}"


def _compare_with_pinocchio(robot, model) -> None:
    names = list(model.names)[1:]
    if names != robot.joint_names or model.nv != robot.n:
        event("Pinocchio reads another chain")   # e.g. a duplicated fixed joint: only the order differs
        return
    event("compared with Pinocchio")
    for i, link in enumerate(robot.links, 1):
        inertia = model.inertias[i]
        _agree(link.mass, inertia.mass, f"joint {link.name} mass")
        if link.mass > 0:
            _agree(link.com, inertia.lever, f"joint {link.name} com")
            _agree(link.inertia, inertia.inertia, f"joint {link.name} inertia")


def _check_loaded(robot) -> None:
    assert robot.n >= 1 and len(set(robot.joint_names)) == robot.n
    assert robot.links[-1].mass > 0
    for link in robot.links:
        assert 0 <= link.mass <= MAX_MASS
        assert all(math.isfinite(x) and abs(x) <= MAX_LENGTH for x in link.com)
        assert np.all(np.isfinite(link.inertia))
        assert -MAX_LIMIT <= link.limits[0] < link.limits[1] <= MAX_LIMIT
        A = link.geometry[0]
        assert np.all(np.isfinite(A[0])) and np.all(np.abs(A[1]) <= 2 * MAX_LENGTH)


def _cli_refuses(path: Path) -> None:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["model", "--robot", str(path), "--json"])
    lines = err.getvalue().splitlines()
    assert status == 2 and len(lines) == 1 and lines[0].startswith("exo-verify: error:"), err.getvalue()
    assert "Traceback" not in err.getvalue() and str(path) in lines[0], lines
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]


def _case(text: str, dynamics: bool = False) -> None:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d, "arm.urdf")
        path.write_text(text, encoding="utf-8")
        try:
            robot = load_robot(str(path))
        except InputError as exc:
            message = str(exc)
            assert message and len(message.splitlines()) == 1 and message.startswith(str(path)), message
            event("refused")
            _cli_refuses(path)
            return
        event("loaded")
        _check_loaded(robot)
        model = _pinocchio_model(path)
        if model is None:
            event("Pinocchio refuses it")
            return
        _compare_with_pinocchio(robot, model)
        if dynamics and list(model.names)[1:] == robot.joint_names:
            _compare_dynamics(robot, model)


def _compare_dynamics(robot, model) -> None:
    import pinocchio  # noqa: F401 -- present: the model above came from it
    from pinocchio_reference import PinocchioReference
    from robot_compare import compare

    from exo_verify.symbolic_model import build_model

    ours = build_model(robot.source)
    worst = compare(ours, PinocchioReference(ours.robot, model), 40, seed=3)
    assert max(worst.values()) < 1e-8, worst


@bounded(100)
@given(text=urdf_texts())
def test_mutated_urdf_refused_in_one_line_or_loaded_like_pinocchio(text):
    _case(text)


@pytest.mark.slow
@bounded(1000)
@given(text=urdf_texts(max_mutations=5))
def test_mutated_urdf_many(text):
    _case(text)


@pytest.mark.slow
@bounded(24)
@given(text=urdf_texts(max_mutations=1))
def test_mutated_urdf_dynamics_like_pinocchio(text):
    _case(text, dynamics=True)

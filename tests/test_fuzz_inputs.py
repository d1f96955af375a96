"""Property-based checks of the input contract (Hypothesis) on gains, robot and certificate files and options.

Random YAML text (mappings, lists, deep nesting, duplicate keys, odd numbers, tags, anchors) and
mutations of the shipped example files (a value replaced, a key deleted or added twice, a value
wrapped in lists) are written to disk and read by the loaders and by the command line.

The contract: a loader returns or raises InputError; ``exo-verify`` exits 0, 1 or 2, never 3 and
never with an escaping exception; on 2 stderr is exactly one line ``exo-verify: error: ...`` and
nothing was written.  The CLI runs on gains files replace the Lyapunov verification by a stub (every
input check runs before it) so that a valid file costs nothing; a few cases run the real verification
with a one-box budget.  Robot files go through ``codegen`` and ``model`` (cheap derivations), mutated
certificates through the reader and ``exo-verify check``.  The generators are in tests/fuzz_yaml.py.

The default run is bounded and derandomized (the same examples every run, a few seconds); the tests
marked ``slow`` (--runslow) draw many more.
"""

import contextlib
import io
import json
import math
import os
import tempfile
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from fuzz_yaml import (
    GAINS_SHAPED,
    LONG_NUMBERS,
    PLAUSIBLE,
    SCALARS,
    STRINGS,
    documents,
    emit,
    example_nodes,
    gentle,
    mostly,
    mutated,
    node_of,
)
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import exo_verify.lyapunov as lyapunov
import exo_verify.simulate.delta as delta_estimation
from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.gains import gains_from_dict, load_gains
from exo_verify.lyapunov import read_certificate
from exo_verify.lyapunov.checker import validate_entries
from exo_verify.lyapunov.robot.certificate import load_format2
from exo_verify.symbolic_model import load_robot

ROOT = Path(__file__).resolve().parents[1]
GAINS_EXAMPLES = sorted((ROOT / "examples" / "gains").glob("*.yaml"))
ROBOT_EXAMPLES = [ROOT / "examples" / "robots" / "asymmetric5.yaml", ROOT / "exo_verify" / "data" / "exo5.yaml"]


def bounded(n: int):
    """A fixed, reproducible set of ``n`` examples, no example database, no deadline."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


GAINS_DOCS = documents(example_nodes(GAINS_EXAMPLES), GAINS_SHAPED)
ROBOT_DOCS = documents(example_nodes(ROBOT_EXAMPLES))
#: for the command line: half of the files close to a valid one, so that the checks after loading run too
GAINS_CLI_DOCS = st.one_of(GAINS_DOCS, gentle(example_nodes(GAINS_EXAMPLES)))
ROBOT_CLI_DOCS = st.one_of(ROBOT_DOCS, gentle(example_nodes(ROBOT_EXAMPLES)))


# --- running a loader or the command line -------------------------------------------------------------

def _write(path: Path, doc) -> None:
    if isinstance(doc, bytes):
        path.write_bytes(doc)
    else:
        path.write_text(doc, encoding="utf-8")


def _load_or_input_error(loader, path):
    """The loaded value, or None after an InputError with a one-line message; anything else fails."""
    try:
        value = loader(path)
    except InputError as exc:
        assert str(exc) and len(str(exc).splitlines()) == 1, repr(str(exc))
        event("InputError")
        return None
    event("loaded")
    return value


def _run(argv):
    """(exit status, stderr) of ``exo-verify argv``; stdout is strict UTF-8 like a terminal's."""
    out, err = io.TextIOWrapper(io.BytesIO(), encoding="utf-8"), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, err.getvalue()


def _check_contract(status, err, directory: Path, inputs) -> None:
    event(f"exit {status}")
    assert status in (0, 1, 2), f"exit status {status}; stderr: {err}"
    if status == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("exo-verify: error:") and "Traceback" not in err, err
        written = sorted(p.name for p in directory.iterdir() if p.name not in inputs)
        assert not written, f"exit 2 but {written} written; stderr: {err}"


class _NoVerdict:
    """What the stubbed verification returns: no joint, exit status 1, nothing to certify."""

    joints = []

    def __init__(self, basis):
        self.delta_basis = basis

    def exit_status(self, require):
        return 1

    def certificate_entries(self):
        return []


@contextlib.contextmanager
def _stubbed_verification():
    """Every input check of `exo-verify --gains` runs; the verification and `delta: auto` cost nothing."""
    def verify(gs, deltas, **kwargs):
        return _NoVerdict(kwargs.get("delta_basis", ""))

    with mock.patch.object(lyapunov, "verify_gains", verify), \
            mock.patch.object(delta_estimation, "estimate_delta", lambda *a, **k: (np.ones(5), "stub")):
        yield


# --- the loaders ----------------------------------------------------------------------------------------

def _gains_case(doc):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d, "g.yaml")
        _write(path, doc)
        gs = _load_or_input_error(load_gains, path)
    if gs is None:
        return
    n = gs.n_joints
    assert n >= 1 and all(v.shape == (n,) and np.all(np.isfinite(v)) and np.all(v > 0) for v in gs.gains.values())
    assert gs.delta is None or isinstance(gs.delta, str) or (gs.delta.shape == (n,) and np.all(np.isfinite(gs.delta))
                                                      and np.all(gs.delta > 0))
    again = gains_from_dict(gs.to_yaml_dict())   # what the loader accepted, written back, reads the same
    assert {k: v.tolist() for k, v in again.gains.items()} == {k: v.tolist() for k, v in gs.gains.items()}


def _robot_case(doc):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d, "robot.yaml")
        _write(path, doc)
        robot = _load_or_input_error(load_robot, str(path))
    if robot is None:
        return
    assert robot.n >= 1 and len(set(robot.joint_names)) == robot.n
    for link in robot.links:
        assert math.isfinite(link.mass) and link.mass >= 0 and link.limits[0] < link.limits[1]
        assert all(0 <= u < 1 for u in link.uncertainty)
        assert all(math.isfinite(x) and x >= 0 for x in (link.armature, link.viscous, link.coulomb))
    assert robot.links[-1].mass > 0


@bounded(250)
@given(doc=GAINS_DOCS)
def test_gains_loader_returns_or_raises_input_error(doc):
    _gains_case(doc)


@bounded(250)
@given(doc=ROBOT_DOCS)
def test_robot_loader_returns_or_raises_input_error(doc):
    _robot_case(doc)


@pytest.mark.slow
@bounded(1000)
@given(doc=GAINS_DOCS)
def test_gains_loader_many(doc):
    _gains_case(doc)


@pytest.mark.slow
@bounded(1000)
@given(doc=ROBOT_DOCS)
def test_robot_loader_many(doc):
    _robot_case(doc)


# --- certificate files: the reader, and `exo-verify check` (its replay of a recorded proof is cheap) -------

JSON_SCALARS = st.one_of(PLAUSIBLE, LONG_NUMBERS, STRINGS, st.integers(-10, 10**6).map(str), st.sampled_from(
    ["NaN", "Infinity", "-Infinity", "1e999", "-1e999", "5e-324", "-0", "0", "true", "false", "null", "[]", "{}",
     '"1/0"', '"1/3"', '"-0"', '"1e400"', '"abs"', '"sgn"', '"9"', '"dic"', '"3sta"']))
CERTIFICATE_NODES = [node_of(json.loads((ROOT / "tests" / "fixtures" / "sta_gf5_certificate.json").read_text()))]
CERTIFICATE_DOCS = st.one_of(gentle(CERTIFICATE_NODES, mostly(PLAUSIBLE, JSON_SCALARS, 30), render=emit),
                             mutated(CERTIFICATE_NODES, JSON_SCALARS, render=emit), st.binary(max_size=64))


def _certificate_case(doc):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d, "c.json")
        _write(path, doc)
        load_format2(path)   # None or the parsed object, never an exception
        entries = _load_or_input_error(read_certificate, path)
        if entries is not None:
            _load_or_input_error(validate_entries, entries)


@bounded(60)
@given(doc=CERTIFICATE_DOCS)
def test_certificate_reader_returns_or_raises_input_error(doc):
    _certificate_case(doc)


@pytest.mark.slow
@bounded(1000)
@given(doc=CERTIFICATE_DOCS)
def test_certificate_reader_many(doc):
    _certificate_case(doc)


def _cli_certificate_case(doc):
    with tempfile.TemporaryDirectory() as d:
        _write(Path(d, "c.json"), doc)
        status, err = _run(["check", str(Path(d, "c.json"))])   # a replay of the recorded proof: about 0.5 s
        _check_contract(status, err, Path(d), {"c.json"})


@bounded(15)
@given(doc=CERTIFICATE_DOCS)
def test_cli_check_on_certificate_files(doc):
    _cli_certificate_case(doc)


@pytest.mark.slow
@bounded(60)
@given(doc=CERTIFICATE_DOCS)
def test_cli_check_on_certificate_files_many(doc):
    _cli_certificate_case(doc)


# --- the command line -----------------------------------------------------------------------------------

def _cli_gains_case(doc, extra=()):
    with tempfile.TemporaryDirectory() as d:
        gains = Path(d, "g.yaml")
        _write(gains, doc)
        with _stubbed_verification():
            status, err = _run(["--gains", str(gains), "--certificate", str(Path(d, "c.json")), "--json", *extra])
        _check_contract(status, err, Path(d), {"g.yaml"})


def _cli_robot_case(doc, command):
    with tempfile.TemporaryDirectory() as d:
        robot = Path(d, "robot.yaml")
        _write(robot, doc)
        argv = {"codegen": ["codegen", "--out", str(Path(d, "out"))], "model": ["model"],
                "model --json": ["model", "--json"]}[command] + ["--robot", str(robot)]
        status, err = _run(argv)
        assert status != 1, err   # these commands have no verdict
        _check_contract(status, err, Path(d), {"robot.yaml"})


@bounded(100)
@given(doc=GAINS_CLI_DOCS)
def test_cli_on_gains_files(doc):
    _cli_gains_case(doc)


@bounded(40)
@given(doc=ROBOT_CLI_DOCS, command=st.sampled_from(["codegen", "model", "model --json"]))
def test_cli_on_robot_files(doc, command):
    _cli_robot_case(doc, command)


@pytest.mark.slow
@bounded(200)
@given(doc=GAINS_CLI_DOCS)
def test_cli_on_gains_files_many(doc):
    _cli_gains_case(doc)


@pytest.mark.slow
@bounded(80)
@given(doc=ROBOT_CLI_DOCS, command=st.sampled_from(["codegen", "model", "model --json"]))
def test_cli_on_robot_files_many(doc, command):
    _cli_robot_case(doc, command)


ODD_VALUES = ["", " ", "-", "--json", "\x00", "nan", "inf", "-inf", "1e309", "9" * 400, "9" * 5000, "0x10", "1_000"]
OPTION_CHOICES = {
    "--controller": ["dic", "3sta", "ntsmc", "DIC"],
    "--delta": ["1", "2.5", "1e-5", "1e-100", "1e300", "auto", " AUTO ", "1,2", "1,,2", ",", "1, 1, 1, 1, 1", "-1",
                "0"],
    "--family": ["paper", "gf4", "gf5", "gf6", "auto", "gf9", "PAPER"],
    "--require": ["proof", "numeric", "PROOF"],
    "--proof-boxes": ["1", "10", "0", "-1", "1e3", "9" * 30, "\u0663"],
    "--proof-time": ["1", "0.5", "0", "-1", "1e-300"],
}
OPTIONS = sorted(OPTION_CHOICES)
OPTION_PAIRS = st.sampled_from(OPTIONS).flatmap(lambda o: st.tuples(st.just(o), st.one_of(
    st.sampled_from(OPTION_CHOICES[o]), st.sampled_from(OPTION_CHOICES[o]), st.sampled_from(ODD_VALUES),
    st.text(max_size=10))))
CERTIFICATE_PATHS = ["", ".", "c.json", "sub/c.json", "g.yaml/c.json", "nodir/c.json"]


@contextlib.contextmanager
def _cwd(path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def _cli_options_case(pairs, flags, certificate):
    with tempfile.TemporaryDirectory() as d, _cwd(d):
        Path(d, "g.yaml").write_text("controller: dic\ndelta: 1\ngains: {k1: [25.5], k2: [3.2], k3: [2.02]}\n")
        Path(d, "sub").mkdir()
        argv = ["--gains", "g.yaml", *[x for pair in pairs for x in pair], *flags]
        if certificate is not None:
            argv += ["--certificate", certificate]
        with _stubbed_verification():
            status, err = _run(argv)
        _check_contract(status, err, Path(d), {"g.yaml", "sub"})
        assert not any(Path(d, "sub").iterdir())


@bounded(60)
@given(pairs=st.lists(OPTION_PAIRS, max_size=3),
       flags=st.lists(st.sampled_from(["--json", "--bracket", "--bogus", "-x"]), max_size=2),
       certificate=st.one_of(st.none(), st.sampled_from(CERTIFICATE_PATHS)))
def test_cli_options(pairs, flags, certificate):
    _cli_options_case(pairs, flags, certificate)


# --- a few cases through the real verification, with a one-box proof budget ---------------------------------

ONE_JOINT = [node_of({"controller": c, "delta": 1.0, "gains": {"k1": [25.5], "k2": [3.2], "k3": [k3]}})
             for c, k3 in (("dic", 2.02), ("3sta", 0.5))]


def _real_cli_case(doc):
    with tempfile.TemporaryDirectory() as d:
        Path(d, "g.yaml").write_text(doc, encoding="utf-8")
        status, err = _run(["--gains", str(Path(d, "g.yaml")), "--certificate", str(Path(d, "c.json")),
                            "--proof-boxes", "1", "--proof-time", "5", "--family", "paper",
                            "--json"])
        _check_contract(status, err, Path(d), {"g.yaml"})


@bounded(4)   # one scalar replaced: at most one joint, about a second per valid file
@given(doc=gentle(ONE_JOINT, mostly(PLAUSIBLE, SCALARS, 50), keep=True))
def test_cli_real_verification(doc):
    _real_cli_case(doc)


@pytest.mark.slow
@bounded(12)
@given(doc=gentle(ONE_JOINT, mostly(PLAUSIBLE, SCALARS, 50), keep=True))
def test_cli_real_verification_many(doc):
    _real_cli_case(doc)

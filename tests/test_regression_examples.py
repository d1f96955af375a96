"""Regression over the shipped examples: verdicts, margins, certificates and CLI outputs.

The fixtures in ``tests/fixtures/regression/`` hold the JSON reports, certificates and printed
output of the main job on Table 1 (DIC and 3-STA, without the Delta bracket), of
``check`` on those certificates, of ``bracket`` on DIC joints 3 and 4, of a 4 x 4 map and of the
refusal of an unsupported controller.  Every comparison goes through
``fixture_compare.assert_matches``: verdicts, families, terms and printed structure exactly,
numbers by the kind of quantity they are (its docstring states the tolerance of each kind);
wall-clock figures and the location of the examples folder are normalised first.
"""

from __future__ import annotations

import json
import shutil

import pytest
from fixture_compare import (
    EXAMPLES,
    actual_json,
    assert_matches,
    fixture_path,
    load_json,
    load_output,
    load_text,
    normalise_text,
)

from exo_verify.cli.main import main

#: the module fixtures are computed once: every test of this module runs on one xdist worker
pytestmark = pytest.mark.xdist_group("regression")

GAINS = {"dic": EXAMPLES / "gains" / "table1_dic.yaml", "3sta": EXAMPLES / "gains" / "table1_3sta.yaml"}
NAMES = {"dic": "dic", "3sta": "sta"}


@pytest.fixture(scope="module", autouse=True)
def _one_verification_per_gain_set():
    """Each verification runs once in this module: the text and the JSON runs of the main job on the
    same gains print the same report (``verify_gains`` memoised on its arguments, progress aside)."""
    import exo_verify.lyapunov as lyapunov

    real, memo = lyapunov.verify_gains, {}

    def once(gainset, deltas, **kw):
        key = (gainset.source, gainset.controller, tuple(map(float, deltas)),
               repr(sorted((k, v) for k, v in kw.items() if k != "progress")))
        if key not in memo:
            memo[key] = real(gainset, deltas, **kw)
        return memo[key]

    patch = pytest.MonkeyPatch()
    patch.setattr(lyapunov, "verify_gains", once)
    yield
    patch.undo()


def _run(argv, capsys):
    status = main([str(a) for a in argv])
    out = capsys.readouterr().out
    return status, out


def _certificate(path):
    """The certificate at ``path`` prepared like its fixture: its robot record, which the fixtures
    predate, split off and required to be the shipped robot's (the main job and ``bracket`` run on it)."""
    from exo_verify.lyapunov.robot_record import robot_record

    cert = json.loads(path.read_text())
    assert cert.pop("robot") == robot_record(None)
    return actual_json(cert)


def _unnamed(report):
    """The report prepared like its fixture: the joint names, which the fixtures predate, split off
    and required to be the shipped robot's."""
    from exo_verify.symbolic_model import load_robot

    names = load_robot(None).joint_names
    for entry in report["joints"]:
        assert entry.pop("name") == names[entry["joint"] - 1]
    return report


def _verify(controller, tmp_path, capsys, *extra):
    cert = tmp_path / "cert.json"
    status, out = _run(["--controller", controller, "--gains", GAINS[controller], "--json",
                        "--certificate", cert, *extra], capsys)
    return status, actual_json(_unnamed(json.loads(out))), _certificate(cert)


@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_verify_without_bracket_unchanged(controller, tmp_path, capsys):
    status, report, cert = _verify(controller, tmp_path, capsys)
    name = NAMES[controller]
    assert_matches(report, load_json(f"{name}_nold.json"))
    assert_matches(cert, load_json(f"{name}_nold_cert.json"))
    assert status == report["exit_status"]


@pytest.mark.slow
def test_bracket_unchanged(tmp_path, capsys):
    """``exo-verify bracket`` on Table 1 DIC joints 3 and 4: both ends, bases and certificate."""
    cert = tmp_path / "cert.json"
    status, out = _run(["bracket", "--controller", "dic", "--gains", GAINS["dic"], "--joints", "3,4", "--json",
                        "--certificate", cert], capsys)
    assert_matches(actual_json(_unnamed(json.loads(out))), load_json("dic_bracket.json"))
    assert_matches(_certificate(cert), load_json("dic_bracket_cert.json"))
    assert status == 0


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_verify_text_unchanged(controller, capsys):
    from exo_verify.symbolic_model import load_robot

    status, out = _run(["--controller", controller, "--gains", GAINS[controller]], capsys)
    lines = out.splitlines(keepends=True)
    assert lines.pop(1) == load_robot(None).joints_line() + "\n"   # the joint names: newer than the fixture
    assert_matches(normalise_text("".join(lines)), load_text(f"{NAMES[controller]}_nold.txt"))


@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_check_output_unchanged(controller, tmp_path, capsys, monkeypatch):
    name = NAMES[controller]
    shutil.copy(fixture_path(f"{name}_nold_cert.json"), tmp_path / f"{name}_nold_cert.json")
    monkeypatch.chdir(tmp_path)
    status, out = _run(["check", f"{name}_nold_cert.json"], capsys)
    expected, want = load_output(f"{name}_check.txt")
    assert_matches(normalise_text(out), expected)
    assert status == want


def test_ntsmc_refused_unchanged(capsys):
    status = main(["--controller", "ntsmc", "--gains", str(EXAMPLES / "gains" / "table2_ntsmc.yaml")])
    err = capsys.readouterr().err
    expected, want = load_output("ntsmc.err")
    assert_matches(normalise_text(err), expected)
    assert status == want


def test_small_map_unchanged(tmp_path, capsys):
    out_json = tmp_path / "map4.json"
    status, out = _run(["map", "--controller", "dic", "--delta", "1", "--k3", "2", "--n", "4",
                        "--out", tmp_path / "map4.png", "--json", out_json, "--no-progress"], capsys)
    assert status == 0
    assert_matches(actual_json(json.loads(out_json.read_text())), load_json("map4.json"))
    assert_matches(normalise_text(out), load_text("map4.txt"))

"""Regression over the shipped examples: verdicts, margins, certificates and CLI outputs.

The fixtures in ``tests/fixtures/regression/`` were written by the command line before the
pipeline was reorganised into public stages; every verdict, margin, certificate byte and
printed line must stay the same.  Two changes were made on purpose since: the certificates gained
the recorded proof tree (``proof.tree``; the files were rewritten after checking that nothing else
changed), and ``check`` prints the replay of that tree by the independent checker.  With the
families gf7 and gf8 in ``--family auto``, DIC joints 1, 2 and 5 moved from "not certified" to
"proven" (every joint proven before is proven with the same family, coefficients and margin); the
default run no longer bisects (the brackets are held by the ``exo-verify bracket`` fixture of
joints 3 and 4), and the fixtures were rewritten after checking exactly that.  The map's JSON gained
the counts of its block pass (``blocks``; every verdict unchanged).  Only wall-clock figures (``seconds`` fields, "1.30 s" in
text) and the location of the examples folder are normalised before comparing.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from exo_verify.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
FIX = ROOT / "tests" / "fixtures" / "regression"
GAINS = {"dic": EXAMPLES / "gains" / "table1_dic.yaml", "3sta": EXAMPLES / "gains" / "table1_3sta.yaml"}
NAMES = {"dic": "dic", "3sta": "sta"}
_TIME = re.compile(r"\d+(\.\d+)? s\b")


def _drop_seconds(obj):
    if isinstance(obj, dict):
        return {k: (None if k == "seconds" else _drop_seconds(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_drop_seconds(v) for v in obj]
    return obj


def _fixture_json(name: str):
    text = (FIX / name).read_text().replace("{EXAMPLES}", str(EXAMPLES))
    return _drop_seconds(json.loads(text))


def _fixture_text(name: str) -> str:
    return _TIME.sub("<t> s", (FIX / name).read_text().replace("{EXAMPLES}", str(EXAMPLES)))


def _run(argv, capsys):
    status = main([str(a) for a in argv])
    out = capsys.readouterr().out
    return status, out


def _verify(controller, tmp_path, capsys, *extra):
    cert = tmp_path / "cert.json"
    status, out = _run(["--controller", controller, "--gains", GAINS[controller], "--json",
                        "--certificate", cert, *extra], capsys)
    return status, _drop_seconds(json.loads(out)), _drop_seconds(json.loads(cert.read_text()))


@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_verify_without_largest_delta_unchanged(controller, tmp_path, capsys):
    status, report, cert = _verify(controller, tmp_path, capsys, "--no-largest-delta")
    name = NAMES[controller]
    assert report == _fixture_json(f"{name}_nold.json")
    assert cert == _fixture_json(f"{name}_nold_cert.json")
    assert status == report["exit_status"]


@pytest.mark.slow
def test_bracket_unchanged(tmp_path, capsys):
    """``exo-verify bracket`` on Table 1 DIC joints 3 and 4: both ends, bases and certificate bytes."""
    cert = tmp_path / "cert.json"
    status, out = _run(["bracket", "--controller", "dic", "--gains", GAINS["dic"], "--joints", "3,4", "--json",
                        "--certificate", cert], capsys)
    assert _drop_seconds(json.loads(out)) == _fixture_json("dic_bracket.json")
    assert _drop_seconds(json.loads(cert.read_text())) == _fixture_json("dic_bracket_cert.json")
    assert status == 0


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_verify_text_unchanged(controller, capsys):
    status, out = _run(["--controller", controller, "--gains", GAINS[controller], "--no-largest-delta"], capsys)
    assert _TIME.sub("<t> s", out) == _fixture_text(f"{NAMES[controller]}_nold.txt")


@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_check_output_unchanged(controller, tmp_path, capsys, monkeypatch):
    name = NAMES[controller]
    shutil.copy(FIX / f"{name}_nold_cert.json", tmp_path / f"{name}_nold_cert.json")
    monkeypatch.chdir(tmp_path)
    status, out = _run(["check", f"{name}_nold_cert.json"], capsys)
    expected = _fixture_text(f"{name}_check.txt").splitlines()
    assert _TIME.sub("<t> s", out).splitlines() == expected[:-1]
    assert status == int(expected[-1])


def test_ntsmc_refused_unchanged(capsys):
    status = main(["--controller", "ntsmc", "--gains", str(EXAMPLES / "gains" / "table2_ntsmc.yaml")])
    err = capsys.readouterr().err
    lines = _fixture_text("ntsmc.err").splitlines()
    assert err.splitlines() == lines[:-1]
    assert status == int(lines[-1])


def test_small_map_unchanged(tmp_path, capsys):
    out_json = tmp_path / "map4.json"
    status, out = _run(["map", "--controller", "dic", "--delta", "1", "--k3", "2", "--n", "4",
                        "--out", tmp_path / "map4.png", "--json", out_json, "--no-progress"], capsys)
    assert status == 0
    assert _drop_seconds(json.loads(out_json.read_text())) == _fixture_json("map4.json")
    assert _TIME.sub("<t> s", out) == _fixture_text("map4.txt")

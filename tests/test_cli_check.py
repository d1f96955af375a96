"""`exo-verify check OUT.json`: exit 0 all proven, 1 any not (joint and box named), 2 malformed."""

import json
from fractions import Fraction as F
from pathlib import Path

import pytest

from exo_verify.cli.main import main

FIXTURE = Path(__file__).parent / "fixtures" / "dic_gf6_certificate.json"


def _write(tmp_path, obj, name="c.json"):
    path = tmp_path / name
    path.write_text(json.dumps(obj))
    return str(path)


@pytest.fixture()
def cert_obj():
    return json.loads(FIXTURE.read_text())


def test_valid_certificate_exits_0(capsys):
    assert main(["check", str(FIXTURE)]) == 0
    out = capsys.readouterr().out
    assert "joint 1: dic" in out and "PROVEN" in out and "1 of 1 joint(s) proven" in out


def test_tampered_coefficient_exits_1_naming_joint_and_box(tmp_path, capsys, cert_obj):
    joint = cert_obj["joints"][0]
    joint["joint"] = 4
    joint["coefficients"][0] = str(F(joint["coefficients"][0]) * F(101, 100))
    assert main(["check", _write(tmp_path, cert_obj)]) == 1
    out = capsys.readouterr().out
    assert "joint 4" in out and "NOT PROVEN" in out
    assert "joint 4: proof fails on the box e1 in [" in out


def test_second_joint_tampered_in_two_joint_file(tmp_path, capsys, cert_obj):
    second = json.loads(json.dumps(cert_obj["joints"][0]))
    second["joint"] = 2
    second["gains"]["k3"] = 0.9       # k3 lowered below delta = 1
    cert_obj["joints"].append(second)
    assert main(["check", _write(tmp_path, cert_obj)]) == 1
    out = capsys.readouterr().out
    assert "joint 1: dic" in out and "PROVEN, margin" in out
    assert "joint 2: proof fails on the box" in out and "1 of 2 joint(s) proven" in out


def test_inflated_recorded_margin_is_not_accepted(tmp_path, capsys, cert_obj):
    cert_obj["joints"][0]["proof"]["margin"] = 1000.0
    assert main(["check", _write(tmp_path, cert_obj)]) == 1
    assert "not reproduced" in capsys.readouterr().out


@pytest.mark.parametrize("text", ["{broken", json.dumps({"format": "exo-verify-certificate/1", "joints": [{}]})])
def test_malformed_file_exits_2_with_one_line(tmp_path, capsys, text):
    path = tmp_path / "bad.json"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("exo-verify: error:") and "Traceback" not in err


def test_missing_file_exits_2(tmp_path, capsys):
    assert main(["check", str(tmp_path / "none.json")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_two_controller_certificate_exits_0(tmp_path, capsys, cert_obj):
    sta = json.loads((FIXTURE.parent / "sta_gf5_certificate.json").read_text())["joints"][0]
    sta["joint"] = 2
    cert_obj["joints"].append(sta)
    assert main(["check", _write(tmp_path, cert_obj)]) == 0
    out = capsys.readouterr().out
    assert "joint 2: 3sta" in out and "2 of 2 joint(s) proven" in out

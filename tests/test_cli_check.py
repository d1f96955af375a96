"""`exo-verify check OUT.json`: exit 0 all proven, 1 any not (joint and box named), 2 malformed.

The certificate is the regression fixture of Table 1 DIC (joint 3 only, a proof of 3,231 recorded
leaf boxes that the independent checker replays in about half a second)."""

import json
from fractions import Fraction as F
from pathlib import Path

import pytest

from exo_verify.cli.main import main

FIXTURE = Path(__file__).parent / "fixtures" / "regression" / "dic_nold_cert.json"
STA = Path(__file__).parent / "fixtures" / "sta_gf5_certificate.json"


def _write(tmp_path, obj, name="c.json"):
    path = tmp_path / name
    path.write_text(json.dumps(obj))
    return str(path)


@pytest.fixture()
def cert_obj():
    obj = json.loads(FIXTURE.read_text())
    obj["joints"] = [j for j in obj["joints"] if j["joint"] == 3]
    obj.pop("brackets", None)
    return obj


def test_valid_certificate_exits_0(tmp_path, capsys, cert_obj):
    """... with progress on stderr (timed lines): the recorded boxes replayed of the total, ending at the
    total (stdout as without it: the regression fixtures of `check` are compared with progress on)."""
    assert main(["check", _write(tmp_path, cert_obj)]) == 0
    out, err = capsys.readouterr()
    assert "joint 3: dic" in out and "PROVEN by the replay of 3231 recorded boxes" in out
    assert "1 of 1 joint(s) proven" in out
    lines = [line for line in err.splitlines() if line.startswith("exo-verify check [")]
    assert lines and lines[0].endswith("1 joint(s): 3231 recorded boxes to replay")
    assert lines[-1].endswith("joint 3: 3231 of 3231 boxes replayed (3231 of 3231 in all)")


def test_tampered_coefficient_exits_1_naming_joint_and_box(tmp_path, capsys, cert_obj):
    joint = cert_obj["joints"][0]
    joint["joint"] = 4
    joint["coefficients"][0] = str(F(joint["coefficients"][0]) * F(101, 100))
    assert main(["check", _write(tmp_path, cert_obj)]) == 1
    out = capsys.readouterr().out
    assert "joint 4" in out and "NOT PROVEN" in out
    assert "on a recorded box (root " in out and "x1 in [" in out


def test_second_joint_tampered_in_two_joint_file(tmp_path, capsys, cert_obj):
    second = json.loads(json.dumps(cert_obj["joints"][0]))
    second["joint"] = 2
    second["gains"]["k3"] = 0.9       # k3 lowered below delta = 1
    cert_obj["joints"].append(second)
    assert main(["check", _write(tmp_path, cert_obj)]) == 1
    out = capsys.readouterr().out
    assert "joint 3: dic" in out and "PROVEN by the replay" in out
    assert "joint 2: dic" in out and "k3=0.9" in out and "NOT PROVEN" in out and "1 of 2 joint(s) proven" in out


def test_recorded_numbers_are_not_used(tmp_path, capsys, cert_obj):
    """The verdict and the printed bounds come from the replay, not from the recorded numbers."""
    main(["check", _write(tmp_path, cert_obj)])
    plain = capsys.readouterr().out
    proof = cert_obj["joints"][0]["proof"]
    proof.update(margin=1000.0, v_min=1000.0, vdot_max=-1000.0, n_boxes=1, proven=False, reason="edited")
    assert main(["check", _write(tmp_path, cert_obj, "edited.json")]) == 0
    assert capsys.readouterr().out.replace("edited.json", "c.json") == plain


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
    sta = json.loads(STA.read_text())["joints"][0]
    sta["joint"] = 2
    cert_obj["joints"].append(sta)
    assert main(["check", _write(tmp_path, cert_obj)]) == 0
    out = capsys.readouterr().out
    assert "joint 2: 3sta" in out and "2 of 2 joint(s) proven" in out


def _bracket_with_witness(cert_obj, witness, refuted=25.0, proof=False):
    """``witness`` as the refuted end of DIC joint 3; with ``proof`` its proof (Delta = 1) as the proven end."""
    entry = cert_obj["joints"][0]
    proven = {"proven": entry["delta"], "ratio": refuted / entry["delta"], "proven_certificate": entry} if proof \
        else {"proven": None, "ratio": None, "proven_certificate": None}
    return {"format": cert_obj["format"], "joints": [], "brackets": [{
        "joint": 3, "controller": "dic", "gains": entry["gains"], "refuted": refuted, "refuted_by": "witness",
        "witness": witness, **proven}]}


def _forged(cert_obj, **cycle):
    """The issue's forgery: constant d = -Delta from (0.8833, 1, -0.0746) claimed as a cycle of tau 0.082."""
    gains = cert_obj["joints"][0]["gains"]
    cyc = {"start": [0.8833, 1.0, -0.0746], "period_tau": 0.082, "lambda": 3.0, "cycles": 3, **cycle}
    return {"controller": "dic", "gains": gains, "delta": 25.0, "policy": {"kind": "constant", "sign": -1},
            "cycle": cyc}


@pytest.mark.parametrize("cycle,needle,proof", [
    ({}, "not a cycle", True),                                        # the forgery, with a real proof
    ({"period_tau": 1e-5, "lambda": 1.0000001}, "not a cycle", False),  # too short a "cycle"
    ({"cycles": 1}, ">= 3 needed", False),
    ({"start": [0.8833 * 8, 4.0, -0.0746 * 2]}, "not on the unit section", False),
])
def test_forged_transient_refutation_exits_1(tmp_path, capsys, cert_obj, cycle, needle, proof):
    obj = _bracket_with_witness(cert_obj, _forged(cert_obj, **cycle), proof=proof)
    assert main(["check", _write(tmp_path, obj)]) == 1
    out = capsys.readouterr().out
    assert "bracket of joint 3" in out and "NOT CONFIRMED: witness rejected by the replay" in out and needle in out


def test_old_witness_format_exits_2_with_one_line(tmp_path, capsys, cert_obj):
    old = {"controller": "dic", "gains": cert_obj["joints"][0]["gains"], "delta": 25.0,
           "policy": {"kind": "constant", "sign": -1}, "initial_state": [0.8833, 1.0, -0.0746],
           "integrator": {"method": "DOP853", "horizon_tau": 0.082}, "growth": 10.5, "switches": 0}
    path = _write(tmp_path, _bracket_with_witness(cert_obj, old))
    assert main(["check", path]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert path in err and "bracket of joint 3: witness: the witness format is old" in err and "re-run" in err



def test_no_progress_silences_the_progress(tmp_path, capsys):
    obj = json.loads(FIXTURE.read_text())
    obj["joints"] = [j for j in obj["joints"] if j["joint"] == 4]      # 1,810 recorded boxes
    obj.pop("brackets", None)
    assert main(["check", _write(tmp_path, obj), "--no-progress"]) == 0
    out, err = capsys.readouterr()
    assert "PROVEN by the replay of 1810 recorded boxes" in out and "exo-verify check" not in err

"""Files that say which robot they belong to (issue 30, item 3): the ``robot`` record of gains files
written by ``search`` and of per-joint certificates, compared by ``check``, ``codegen --gains`` and
``simulate`` with the robot in use; a mismatch is exit 2 with one line naming both robots unless
``--accept-other-robot`` (a note then says so); a file without the record is read with a note."""

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.gains import load_gains, save_gains
from exo_verify.lyapunov.certificate import read_certificate, read_certificate_parts, write_certificate
from exo_verify.lyapunov.robot_record import model_record, robot_record
from exo_verify.robot_identity import compare_records, read_record
from exo_verify.symbolic_model import load_robot
from exo_verify.symbolic_model.robot import default_robot_path

ROOT = Path(__file__).resolve().parents[1]
OTHER = ROOT / "examples" / "robots" / "asymmetric5.yaml"     # another 5-joint robot
TABLE1 = ROOT / "examples" / "gains" / "table1_dic.yaml"       # an example file without the record
CERT = ROOT / "tests" / "fixtures" / "regression" / "dic_nold_cert.json"   # a certificate without it
STA = ROOT / "tests" / "fixtures" / "sta_gf5_certificate.json"


def _gains(tmp_path, robot, name="g.yaml"):
    gs = load_gains(TABLE1)
    gs.robot = robot
    save_gains(gs, tmp_path / name)
    return str(tmp_path / name)


def _certificate(tmp_path, robot, name="c.json"):
    """The Table 1 DIC certificate, joint 3 only (replayed in about half a second), with ``robot``."""
    obj = json.loads(CERT.read_text())
    obj["joints"] = [j for j in obj["joints"] if j["joint"] == 3]
    if robot is not None:
        obj["robot"] = robot
    (tmp_path / name).write_text(json.dumps(obj))
    return str(tmp_path / name)


def _refused(capsys):
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert "'asymmetric5'" in err and str(OTHER) in err and "'exo5-upper-limb' (the shipped robot)" in err, err
    assert "--accept-other-robot" in err, err
    return err


def _one_note(capsys, *words):
    out, err = capsys.readouterr()
    notes = [line for line in err.splitlines() if line.startswith("note: ")]
    assert len(notes) == 1 and all(w in notes[0] for w in words), err
    return out


# ---------------------------------------------------------------------------- the record itself

def test_record_of_the_shipped_and_of_another_robot():
    import hashlib

    shipped = robot_record(None)
    assert shipped == {"name": "exo5-upper-limb", "file": None, "uncertainty_sha256": None,
                       "sha256": hashlib.sha256(default_robot_path().read_bytes()).hexdigest()}
    assert robot_record(str(default_robot_path())) == shipped      # the shipped file named is the shipped robot
    other = robot_record(str(OTHER))
    assert other["name"] == "asymmetric5" and other["file"] == str(OTHER) and other["sha256"] != shipped["sha256"]
    assert model_record(SimpleNamespace(robot=load_robot(str(OTHER)))) == other
    assert model_record(None) == shipped


def test_records_compare_by_sha256_and_uncertainty_file():
    shipped, other = robot_record(None), robot_record(str(OTHER))
    assert compare_records(shipped, dict(shipped, name="renamed", file="copy.yaml"), "g.yaml") is None
    with pytest.raises(InputError, match="uncertainty file differs"):
        compare_records(shipped, dict(shipped, uncertainty_sha256="0" * 64), "g.yaml")
    with pytest.raises(InputError, match="sha256 differs"):
        compare_records(other, shipped, "g.yaml")
    assert compare_records(other, shipped, "g.yaml", accept=True).startswith("note: --accept-other-robot: g.yaml")
    assert "does not say which robot" in compare_records(None, shipped, "g.yaml")


@pytest.mark.parametrize("bad, message", [
    ("yes", "g.yaml: robot: expected a mapping"),
    ({"name": "x", "file": None, "sha256": "0" * 64}, "missing field(s) uncertainty_sha256"),
    ({"name": "x", "file": None, "sha256": "0" * 64, "uncertainty_sha256": None, "colour": 1},
     "unknown field(s) colour"),
    ({"name": "", "file": None, "sha256": "0" * 64, "uncertainty_sha256": None}, "robot.name"),
    ({"name": "x", "file": 3, "sha256": "0" * 64, "uncertainty_sha256": None}, "robot.file"),
    ({"name": "x", "file": None, "sha256": "ABC", "uncertainty_sha256": None}, "robot.sha256"),
    ({"name": "x", "file": None, "sha256": "0" * 64, "uncertainty_sha256": "x"}, "robot.uncertainty_sha256"),
])
def test_a_malformed_record_is_refused_naming_the_field(tmp_path, bad, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        read_record(bad, "g.yaml: robot")
    path = tmp_path / "g.yaml"
    data = yaml.safe_load(TABLE1.read_text())
    path.write_text(yaml.safe_dump({**data, "robot": bad}))
    with pytest.raises(InputError, match="robot"):
        load_gains(path)


# ---------------------------------------------------------------------------- what is written

def test_gains_files_and_certificates_keep_the_record(tmp_path):
    other = robot_record(str(OTHER))
    assert load_gains(_gains(tmp_path, other)).robot == other
    assert load_gains(TABLE1).robot is None                       # an old file: read, without a record
    entries = read_certificate(STA)
    write_certificate(tmp_path / "shipped.json", entries)         # verify and bracket: the shipped robot
    write_certificate(tmp_path / "other.json", entries, robot=other)
    write_certificate(tmp_path / "none.json", entries, robot=None)
    assert read_certificate_parts(tmp_path / "shipped.json")[2] == robot_record(None)
    assert read_certificate_parts(tmp_path / "other.json")[2] == other
    assert read_certificate_parts(tmp_path / "none.json")[2] is None
    assert read_certificate_parts(CERT)[2] is None                # an old certificate: read


def test_search_writes_the_record_of_the_robot_it_searched_on(tmp_path):
    """The files ``search`` writes (write_outputs of a synthesis on ``OTHER``) record that robot."""
    from exo_verify.synthesis.gain_search import SynthesisResult, write_outputs

    ent = read_certificate(STA)[0]
    rep = SimpleNamespace(joint=2, verdict="proven", rests_on="interval proof", bracket=None, **{
        k: ent[k] for k in ("controller", "gains", "delta", "family", "terms", "coefficients", "proof")})
    gains = {k: np.array([ent["gains"][k]]) for k in ("k1", "k2", "k3")}
    record = model_record(SimpleNamespace(robot=load_robot(str(OTHER))))
    res = SynthesisResult(ent["controller"], np.array([ent["delta"]]), [2], [ent["gains"]], gains, [rep], [],
                          "torque", [1.0], robot=record)
    paths = write_outputs(res, tmp_path / "g.yaml")
    assert yaml.safe_load(paths["gains"].read_text())["robot"] == record == robot_record(str(OTHER))
    assert read_certificate_parts(paths["certificate"])[2] == record


# ---------------------------------------------------------------------------- check

def test_check_refuses_a_certificate_of_another_robot(tmp_path, capsys):
    path = _certificate(tmp_path, robot_record(str(OTHER)))
    assert main(["check", path]) == 2
    assert _refused(capsys).startswith(f"exo-verify: error: certificate {path}: robot: ")
    assert main(["check", path, "--accept-other-robot"]) == 0
    assert "1 of 1 joint(s) proven" in _one_note(capsys, "--accept-other-robot", "'asymmetric5'", "'exo5-upper-limb'")
    from exo_verify.cli import options

    args = SimpleNamespace(robot=str(OTHER), accept_other_robot=False)
    options.check_robot_record(args, robot_record(str(OTHER)), path)   # the robot it records: no note
    assert options.notes_after_run(args) == []


def test_check_reads_an_old_certificate_with_a_note(tmp_path, capsys):
    assert main(["check", _certificate(tmp_path, None)]) == 0
    _one_note(capsys, "does not say which robot it belongs to", "'exo5-upper-limb' (the shipped robot)")
    assert main(["check", _certificate(tmp_path, robot_record(None), "mine.json"), "--robot", str(OTHER)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "'exo5-upper-limb' (the shipped robot), not to robot 'asymmetric5'" in err


def test_check_of_a_robot_certificate_refuses_robot_options(tmp_path, capsys):
    from exo_verify.lyapunov.robot.certificate import FORMAT2

    path = tmp_path / "r.json"
    path.write_text(json.dumps({"format": FORMAT2}))
    assert main(["check", str(path), "--robot", str(OTHER)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "--robot: only for a per-joint certificate" in err


# ---------------------------------------------------------------------------- codegen --gains

def test_codegen_refuses_gains_of_another_robot(tmp_path, capsys):
    gains = _gains(tmp_path, robot_record(str(OTHER)))
    assert main(["codegen", "--out", str(tmp_path / "gen"), "--gains", gains]) == 2
    _refused(capsys)
    assert not (tmp_path / "gen").exists() or not any((tmp_path / "gen").iterdir())
    assert main(["codegen", "--out", str(tmp_path / "gen"), "--gains", gains, "--accept-other-robot"]) == 0
    assert "wrote" in _one_note(capsys, "--accept-other-robot", "'asymmetric5'", "'exo5-upper-limb'")
    assert main(["codegen", "--out", str(tmp_path / "gen2"), "--gains", gains, "--robot", str(OTHER)]) == 0
    assert capsys.readouterr().err == ""


def test_codegen_reads_old_gains_with_a_note(tmp_path, capsys):
    assert main(["codegen", "--out", str(tmp_path / "gen"), "--gains", str(TABLE1)]) == 0
    _one_note(capsys, str(TABLE1), "does not say which robot it belongs to")
    assert main(["codegen", "--out", str(tmp_path / "gen3"), "--accept-other-robot"]) == 2
    assert "only with --gains" in capsys.readouterr().err


# ---------------------------------------------------------------------------- simulate

SHORT = ["--duration", "0.05", "--no-progress"]


def test_simulate_refuses_gains_of_another_robot(tmp_path, capsys):
    gains = _gains(tmp_path, robot_record(str(OTHER)))
    assert main(["simulate", "--controller", "dic", "--gains", gains, *SHORT]) == 2
    _refused(capsys)
    assert main(["simulate", "--controller", "all", "--gains", gains, *SHORT]) == 2
    _refused(capsys)
    assert main(["simulate", "--controller", "dic", "--gains", gains, *SHORT, "--accept-other-robot", "--json"]) == 0
    out = _one_note(capsys, "--accept-other-robot", "'asymmetric5'", "'exo5-upper-limb'")
    json.loads(out)                                               # the note is not on stdout


def test_simulate_reads_old_gains_with_a_note_and_an_error_stays_one_line(tmp_path, capsys):
    assert main(["simulate", "--controller", "dic", "--gains", str(TABLE1), *SHORT, "--json"]) == 0
    _one_note(capsys, "does not say which robot it belongs to")
    two = tmp_path / "two.yaml"
    two.write_text(yaml.safe_dump({"controller": "dic", "gains": {"k1": [25.5, 23.2], "k2": 3.2, "k3": 2.02}}))
    assert main(["simulate", "--controller", "dic", "--gains", str(two), *SHORT]) == 2   # 2 joints, robot of 5
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("exo-verify: error:"), err


def test_verify_bracket_and_robot_refuse_gains_of_another_robot_and_record_it(tmp_path, capsys, monkeypatch):
    """The main job, bracket and robot compare the gains file's record with --robot (the shipped robot
    without it), and the certificate the main job writes records the robot it was given."""
    from exo_verify import lyapunov

    other = _gains(tmp_path, robot_record(str(OTHER)))
    for argv in (["--gains", other, "--delta", "1"], ["bracket", "--gains", other, "--delta", "1"],
                 ["robot", "--gains", other]):
        assert main(argv) == 2
        _refused(capsys)
    entries = [e for e in read_certificate(CERT) if e["joint"] == 3]
    monkeypatch.setattr(lyapunov, "verify_gains", lambda gs, deltas, **kw: SimpleNamespace(
        joints=[], delta_basis="--delta", exit_status=lambda require: 0, certificate_entries=lambda: entries))
    cert = tmp_path / "out.json"
    assert main(["--gains", other, "--delta", "1", "--robot", str(OTHER), "--certificate", str(cert)]) == 0
    assert json.loads(cert.read_text())["robot"] == robot_record(str(OTHER))

"""The command line under bad input and hostile outputs: exit 2 with one line, nothing half-written."""

import json

import pytest
import yaml

from exo_verify.cli.main import main


def _gains_file(path, k1, delta=1.0, controller="dic"):
    path.write_text(yaml.safe_dump({"controller": controller, "delta": delta,
                                    "gains": {"k1": [k1], "k2": [1.0], "k3": [3.0]}}))
    return str(path)


def test_extreme_gains_are_unusable_input(tmp_path, capsys):
    assert main(["--gains", _gains_file(tmp_path / "big.yaml", 1e300)]) == 2
    err = capsys.readouterr().err
    assert "supported range" in err and "Traceback" not in err
    assert len([line for line in err.splitlines() if "error" in line]) == 1


def test_unwritable_outputs_fail_before_the_work(tmp_path, capsys):
    g = _gains_file(tmp_path / "g.yaml", 5.0)
    for argv in (["--gains", g, "--certificate", str(tmp_path)],
                 ["--gains", g, "--certificate", str(tmp_path / "missing" / "c.json")],
                 ["search", "--controller", "dic", "--delta", "1", "--out", str(tmp_path / "nodir" / "g.yaml")],
                 ["map", "--controller", "dic", "--k3", "2", "--n", "2", "--json", str(tmp_path / "no" / "m.json")],
                 ["report", "--controller", "dic", "--out", g + "/sub"],
                 ["codegen", "--out", g]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("exo-verify: error:"), argv
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.yaml"]


def test_unknown_subcommand(capsys):
    assert main(["bogus"]) == 2
    assert "unknown subcommand 'bogus'" in capsys.readouterr().err


def test_certificate_files_are_world_readable(tmp_path):
    import stat

    from exo_verify.lyapunov.certificate import write_certificate

    path = tmp_path / "c.json"
    write_certificate(path, [])
    assert stat.S_IMODE(path.stat().st_mode) & 0o044 == 0o044
    assert json.loads(path.read_text())["joints"] == []


def test_broken_pipe_is_never_success(monkeypatch):
    import exo_verify.cli.model as model_cmd

    def closed(args):
        raise BrokenPipeError

    monkeypatch.setattr(model_cmd, "run", closed)
    import os
    import sys

    saved = os.dup(sys.stdout.fileno())
    try:
        assert main(["model"]) == 141
    finally:
        os.dup2(saved, sys.stdout.fileno())
        os.close(saved)


def test_non_regular_output_targets_are_refused(tmp_path, capsys):
    import os

    g = _gains_file(tmp_path / "g.yaml", 5.0)
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "target.json")
    for target in (fifo, link, "/dev/null"):
        assert main(["--gains", g, "--certificate", str(target)]) == 2, target
        assert "Traceback" not in capsys.readouterr().err
    assert fifo.exists() and not fifo.is_file() and link.is_symlink()
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")


@pytest.mark.parametrize("delta", ["1e-100", "1e300"])
def test_delta_outside_the_supported_scale_is_unusable_input(tmp_path, capsys, delta):
    g = tmp_path / "g.yaml"
    g.write_text(yaml.safe_dump({"controller": "dic", "delta": float(delta),
                                 "gains": {"k1": [3.2], "k2": [2.4], "k3": [1.5 * float(delta)]}}))
    assert main(["--gains", str(g)]) == 2
    assert "supported range" in capsys.readouterr().err
    assert main(["map", "--controller", "dic", "--delta", delta, "--k3", str(2 * float(delta)), "--n", "2"]) == 2
    assert main(["search", "--controller", "dic", "--delta", delta]) == 2


def test_no_certificate_is_written_when_nothing_is_certified(tmp_path):
    g = _gains_file(tmp_path / "g.yaml", 5.0, delta=3.5)  # k3 = 3 <= Delta: refuted
    cert = tmp_path / "c.json"
    assert main(["--gains", g, "--certificate", str(cert)]) == 1
    assert not cert.exists()


def _one_error_line(err):
    lines = [line for line in err.strip().splitlines() if line]
    return len(lines) == 1 and lines[0].startswith("exo-verify: error:") and "Traceback" not in err


@pytest.mark.parametrize("k1", ["1" + "0" * 400, "1" + "0" * 5000])
def test_integers_too_large_for_a_float_are_unusable_input(tmp_path, capsys, k1):
    """400 digits overflow float(); 5000 digits exceed what Python converts from text at all."""
    g = tmp_path / "g.yaml"
    g.write_text(f"controller: dic\ndelta: 1\ngains:\n  k1: [{k1}]\n  k2: [1.0]\n  k3: [3.0]\n")
    assert main(["--gains", str(g)]) == 2
    assert _one_error_line(capsys.readouterr().err)


def test_deeply_nested_inputs_are_unusable_input(tmp_path, capsys):
    deep = 20000
    g = tmp_path / "g.yaml"
    g.write_text("controller: dic\ndelta: 1\ngains:\n  k1: " + "[" * deep + "1" + "]" * deep + "\n")
    assert main(["--gains", str(g)]) == 2
    assert _one_error_line(capsys.readouterr().err)
    c = tmp_path / "c.json"
    c.write_text("[" * deep + "]" * deep)
    assert main(["check", str(c)]) == 2
    assert _one_error_line(capsys.readouterr().err)


def test_an_unexpected_failure_is_neither_a_verdict_nor_unusable_input(tmp_path, capsys, monkeypatch):
    """An injected failure inside a stage: exit 3 and one line naming it, never 0, 1 or 2."""
    import exo_verify.lyapunov as lyapunov

    def broken(*_a, **_k):
        raise RuntimeError("injected")

    monkeypatch.setattr(lyapunov, "verify_gains", broken)
    assert main(["--gains", _gains_file(tmp_path / "g.yaml", 5.0)]) == 3
    err = [line for line in capsys.readouterr().err.strip().splitlines() if not line.startswith("exo-verify [")]
    assert len(err) == 1 and "internal error (RuntimeError: injected)" in err[0]   # progress lines aside


def test_empty_certificate_path_directory_gains_and_single_error_prefix(tmp_path, capsys):
    g = _gains_file(tmp_path / "g.yaml", 5.0)
    for argv in (["--gains", g, "--certificate", ""], ["robot", "--gains", g, "--certificate", ""]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert _one_error_line(err) and "--certificate: empty file name" in err, argv
    assert main(["--gains", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and "is a directory" in err
    assert main([]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and err.count("exo-verify") == 1, err
    assert main(["robot"]) == 2
    assert capsys.readouterr().err.startswith("exo-verify: error: robot: the following arguments are required")


def test_a_key_given_twice_is_refused_with_both_lines(tmp_path, capsys):
    g = tmp_path / "g.yaml"
    g.write_text("controller: dic\ndelta: 1\ngains:\n  k1: [5.0]\n  k2: [1.0]\n  k3: [3.0]\n  k1: [6.0]\n")
    assert main(["--gains", str(g)]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and "key 'k1' given twice (lines 4 and 7)" in err
    robot = tmp_path / "r.yaml"   # the robot file goes through the same reader
    robot.write_text("name: a\nname: b\n")
    assert main(["robot", "--gains", _gains_file(tmp_path / "ok.yaml", 5.0), "--robot", str(robot)]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and "key 'name' given twice (lines 1 and 2)" in err


def test_only_a_number_applies_to_every_joint(tmp_path, capsys):
    """k1: 25.5 next to two-entry lists is every joint; k1: [25.5] is a likely typo and refused."""
    from exo_verify.gains import gains_from_dict

    both = {"k2": [1.0, 1.1], "k3": [3.0, 3.1]}
    gs = gains_from_dict({"controller": "dic", "gains": {"k1": 25.5, **both}})
    assert list(gs.gains["k1"]) == [25.5, 25.5]
    g = tmp_path / "g.yaml"
    g.write_text(yaml.safe_dump({"controller": "dic", "gains": {"k1": [25.5], **both}}))
    assert main(["--gains", str(g)]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and "k1 has 1, k2 has 2" in err and "give a number" in err
    g.write_text(yaml.safe_dump({"controller": "dic", "delta": [2.0], "gains": {"k1": 25.5, **both}}))
    assert main(["--gains", str(g)]) == 2
    assert "1 value for 2 joints" in capsys.readouterr().err


def test_keys_of_mixed_types_are_named_not_compared(tmp_path, capsys):
    """Found by tests/test_fuzz_inputs.py: `1: x` next to a text key made sorting the unknown keys fail."""
    g = tmp_path / "g.yaml"
    g.write_text("controller: dic\ndelta: 1\ngains: {k1: [5.0], k2: [1.0], k3: [3.0]}\n1: x\n~: y\nfoo: z\n")
    assert main(["--gains", str(g)]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and "unknown key(s) 1, None, foo" in err
    robot = tmp_path / "r.yaml"
    good = _gains_file(tmp_path / "ok.yaml", 5.0)
    for text, where in (("name: a\n1: x\nfoo: y\n", "unknown field(s) 1, foo"),
                        ("name: a\ngravity: [0, 0, -9.81]\nconvention: dh\nlinks:\n  - {name: l, 2: x, foo: y}\n",
                         "links[0]: unknown field(s) 2, foo")):
        robot.write_text(text)
        for argv in (["model", "--robot", str(robot)], ["robot", "--gains", good, "--robot", str(robot)]):
            assert main(argv) == 2, argv
            err = capsys.readouterr().err
            assert _one_error_line(err) and where in err, err


def test_lone_surrogate_escapes_are_unusable_input(tmp_path, capsys):
    """Found by tests/test_fuzz_inputs.py: a robot named "\\ud800" could not be printed or written (exit 3)."""
    robot = tmp_path / "r.yaml"
    from exo_verify.symbolic_model.robot import default_robot_path

    text = default_robot_path().read_text()
    first = next(line for line in text.splitlines() if line.startswith("name:"))
    robot.write_text(text.replace(first, 'name: "arm \\ud800"', 1))
    out = tmp_path / "c"
    for argv in (["model", "--robot", str(robot)], ["codegen", "--out", str(out), "--robot", str(robot)]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert _one_error_line(err) and "lone surrogate" in err, err
    assert not out.exists()
    g = tmp_path / "g.yaml"   # a UTF-16 pair written as two escapes is one character, not an error
    g.write_text('controller: dic\ndelta: 1\ngains: {k1: [5.0], k2: [1.0], k3: [3.0], "\\ud83d\\ude00": 1}\n')
    assert main(["--gains", str(g)]) == 2
    assert "unknown gain(s) \U0001F600" in capsys.readouterr().err


def test_a_fifo_as_input_is_refused_not_waited_on(tmp_path, capsys):
    """`exo-verify check FIFO` used to block in the read for ever; gains and robot files said 'not found'."""
    import os

    fifo = tmp_path / "in.fifo"
    os.mkfifo(fifo)
    for argv, kind in ((["check", str(fifo)], "certificate file"), (["--gains", str(fifo)], "gains file"),
                       (["model", "--robot", str(fifo)], "robot file")):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert _one_error_line(err) and f"not a regular file (a FIFO, device or socket), expected a {kind}" in err


@pytest.mark.parametrize("field, value, message", [
    ("controller", ["3sta"], "joints[0].controller: expected one of"),
    ("proof.margin", 10 ** 400, "joints[0].proof.margin: an integer of 401 digits is too large for a float"),
])
def test_malformed_certificate_fields_found_by_fuzzing(tmp_path, capsys, field, value, message):
    """Found by tests/test_fuzz_inputs.py: a list as controller (unhashable) and a 400-digit recorded
    margin (OverflowError) were internal errors (exit 3)."""
    from pathlib import Path

    cert = json.loads((Path(__file__).parent / "fixtures" / "sta_gf5_certificate.json").read_text())
    *parents, last = ["joints", 0, *field.split(".")]
    target = cert
    for key in parents:
        target = target[key]
    target[last] = value
    path = tmp_path / "c.json"
    path.write_text(json.dumps(cert))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and message in err, err


def test_an_empty_input_path_is_named_as_such(capsys):
    """`--gains ""` read as Path("") is the current directory: it said ": is a directory"."""
    for argv, kind in ((["--gains", ""], "gains file"), (["model", "--robot", ""], "robot file"),
                       (["check", ""], "certificate file")):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert _one_error_line(err) and f"empty file name given for the {kind}" in err, err


def test_yaml_merge_keys_are_read_as_yaml_defines_them(tmp_path):
    """``<<: *anchor`` merges a mapping (a written key overrides a merged one); keys written twice in
    one mapping are still refused."""
    from exo_verify.errors import InputError
    from exo_verify.gains import load_gains

    g = tmp_path / "g.yaml"
    g.write_text("controller: dic\ndelta: 1.0\nshared: &s {k1: 25.5, k2: 3.2, k3: 9.0}\n"
                 "gains:\n  <<: *s\n  k3: 2.02\n")
    with pytest.raises(InputError, match="unknown key"):      # 'shared' is not a gains-file key
        load_gains(g)
    g.write_text("controller: dic\ndelta: 1.0\ngains: &s\n  <<: {k1: 25.5, k2: 3.2, k3: 9.0}\n  k3: 2.02\n")
    gs = load_gains(g)
    import numpy as np

    assert [float(np.ravel(gs.gains[k])[0]) for k in ("k1", "k2", "k3")] == [25.5, 3.2, 2.02]
    g.write_text("controller: dic\ndelta: 1.0\ngains:\n  <<: {k1: 25.5, k2: 3.2}\n  k3: 2.02\n  k3: 3.0\n")
    with pytest.raises(InputError, match="given twice"):
        load_gains(g)

"""`exo-verify --controller C --gains FILE`: bad input -> exit 2 naming the problem; good runs."""

import json

import pytest

from exo_verify.cli.main import main

GOOD = "controller: dic\ndelta: 1.0\ngains:\n  k1: [37.3]\n  k2: [16.2]\n  k3: [28.2]\n"


def _run(argv, capsys):
    status = main(argv)
    out = capsys.readouterr()
    return status, out.out, out.err


def _file(tmp_path, text, name="g.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


BAD = [
    ("missing", None, [], "not found"),
    ("yaml", "controller: dic\ngains: [1, 2\n", [], "YAML syntax error"),
    ("missing key", "controller: dic\ngains:\n  k1: [1]\n  k2: [1]\n", [], "missing k3"),
    ("extra key", GOOD + "speed: 3\n", [], "unknown key"),
    ("extra gain", GOOD.replace("k3: [28.2]", "k3: [28.2]\n  k4: [1]"), [], "unknown gain"),
    ("lengths", GOOD.replace("k1: [37.3]", "k1: [37.3, 2.0]").replace("k2: [16.2]", "k2: [1, 2, 3]"), [],
     "different lengths"),
    ("non-numeric", GOOD.replace("k2: [16.2]", "k2: [abc]"), [], "expected a number"),
    ("non-finite", GOOD.replace("k2: [16.2]", "k2: [.inf]"), [], "finite"),
    ("non-positive", GOOD.replace("k2: [16.2]", "k2: [-1]"), [], "positive"),
    ("delta", GOOD, ["--delta", "0"], "positive"),
    ("delta text", GOOD, ["--delta", "big"], "expected a number"),
    ("controller mismatch", GOOD, ["--controller", "3sta"], "--controller 3sta"),
    ("family", GOOD, ["--family", "gf9"], "unknown family"),
    ("require", GOOD, ["--require", "maybe"], "--require"),
    ("no delta", GOOD.replace("delta: 1.0\n", ""), [], "no delta"),
    ("ntsmc", "controller: ntsmc\ngains:\n  rho: 0.5\n  k1: 1\n  k2: 0.01\n  omega1: 0.75\n  omega2: 1.25\n", [],
     "NTSMC"),
]


@pytest.mark.parametrize("name,text,extra,message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exit_2_names_problem(tmp_path, capsys, name, text, extra, message):
    path = str(tmp_path / "absent.yaml") if text is None else _file(tmp_path, text)
    cert = tmp_path / "cert.json"
    status, out, err = _run(["--gains", path, "--certificate", str(cert), *extra], capsys)
    assert status == 2
    lines = [ln for ln in err.splitlines() if ln.startswith("exo-verify: error:")]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in err
    assert not cert.exists()


def test_removed_no_largest_delta_names_bracket(tmp_path, capsys):
    """The removed --no-largest-delta: exit 2 at parsing, one line naming --bracket, nothing run."""
    status, out, err = _run(["--gains", _file(tmp_path, GOOD), "--no-largest-delta"], capsys)
    assert status == 2 and out == "" and "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("exo-verify: error: --no-largest-delta")
    assert "--bracket" in lines[0]


def test_good_run_json_and_certificate(tmp_path, capsys):
    path = _file(tmp_path, GOOD)
    cert = tmp_path / "cert.json"
    status, out, err = _run(["--controller", "dic", "--gains", path, "--family", "gf5", "--json",
                             "--require", "numeric", "--certificate", str(cert)], capsys)
    rep = json.loads(out)
    assert status == 0 and rep["exit_status"] == 0
    j = rep["joints"][0]
    assert j["verdict"] in ("proven", "numerically verified") and j["family"] == "gf5"
    assert j["paper_conditions"]["status"] in ("not evaluable", "fail")
    assert "joint 1" in err                                   # progress on stderr
    from exo_verify.lyapunov.certificate import read_certificate
    entries = read_certificate(str(cert))
    assert len(entries) == 1 and [str(c) for c in entries[0]["coefficients"]] == j["coefficients"]


def test_human_table_and_exit_1_for_refuted(tmp_path, capsys):
    text = "controller: dic\ndelta: 1.0\ngains:\n  k1: [37.3, 37.3]\n  k2: [16.2, 16.2]\n  k3: [28.2, 0.8]\n"
    path = _file(tmp_path, text)
    status, out, _ = _run(["--gains", path, "--family", "gf5", "--require", "numeric"], capsys)
    assert status == 1
    rows = [ln for ln in out.splitlines() if ln.strip().startswith(("1 ", "2 "))]
    assert len(rows) == 2 and "refuted" in rows[1]
    assert "NOT a proof" in out or "interval proof over" in out


def test_delta_option_forms(tmp_path):
    from exo_verify.errors import InputError
    from exo_verify.gains import load_gains
    from exo_verify.lyapunov import resolve_deltas
    gs = load_gains(_file(tmp_path, GOOD.replace("[37.3]", "[37.3, 30]").replace("[16.2]", "[16.2, 15]")
                          .replace("[28.2]", "[28.2, 20]")))

    def resolve(spec):
        return resolve_deltas(spec, gs.n_joints, gs.delta, gs.source)

    assert list(resolve("0.5,2").values) == [0.5, 2.0] and resolve("0.5,2").basis == "--delta"
    assert list(resolve("3").values) == [3.0, 3.0]
    assert list(resolve(None).values) == [1.0, 1.0] and resolve(None).basis.endswith(": delta")
    with pytest.raises(InputError, match="3 values for 2 joints"):
        resolve("1,2,3")
    with pytest.raises(InputError, match="finite"):
        resolve("nan")
    with pytest.raises(InputError, match="outside the supported range"):
        resolve("1e9")
    with pytest.raises(InputError, match="no delta"):
        resolve_deltas(None, 2, None, "g.yaml")

"""`exo-verify selftest`: the ITF1788 (IEEE 1788) vectors pass on both interval cores (read for
containment), a broken core or a wrong vector fails, the platform checks pass and can fail, and the
command's exit codes are 0 / 1 / 2."""

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from exo_verify import intervals
from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.lyapunov import platform_checks
from exo_verify.lyapunov.independent import exact_intervals
from exo_verify.lyapunov.itl import float_down, float_up, parse_itl, parse_number, read_itl
from exo_verify.lyapunov.selftest import EXACT_FUNCTIONS, FLOAT_FUNCTIONS, default_itl_files, run_selftest

SMALL = """/* a hand-written file */
testcase small {
    add [1.0,2.0] [3.0,4.0] = [4.0,6.0];   // exact
    mul [0.1,0.1] [10.0,10.0] = [1.0,1.0];
    pown [-2.0,3.0] 2 = [0.0,9.0];
    sqrt [4.0,9.0] = [2.0,3.0];
}
"""
FI_LIB = next(f for f in default_itl_files() if f.endswith("fi_lib.itl"))
WRONG = "testcase wrong {\n    add [1.0,2.0] [3.0,4.0] = [4.0,7.0];\n}\n"


@pytest.fixture(scope="module")
def shipped():
    return run_selftest(platform=False)


def _write(tmp_path, text, name="v.itl"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_every_shipped_vector_passes_on_both_cores(shipped):
    assert [Path(f).name for f in shipped.files] == ["fi_lib.itl", "libieeep1788_elem.itl"]
    assert shipped.n_vectors > 4000
    float_core, exact_core = shipped.cores
    for core in shipped.cores:
        bad = {fn: t.failures for fn, t in core.operations.items() if t.failed}
        assert core.failed == 0, bad
    assert float_core.passed >= 1000 and exact_core.passed >= 200
    # every function met vectors it could run (no row is empty by a parsing or domain mistake)
    for core in shipped.cores:
        for fn, t in core.operations.items():
            assert t.passed > 0, (core.name, fn)
    assert float_core.operations["div"].passed > 300 and float_core.operations["mul"].passed > 100
    assert exact_core.operations["mul"].passed > 50 and exact_core.operations["pown"].passed > 40
    # the exact core's outward-rounded results are the tight ones except where a vector's decimal
    # input was rounded to nearest when the tight result was computed (libieeep1788's pown)
    for fn, t in exact_core.operations.items():
        assert t.tight == t.passed or fn == "pown", fn


def test_skips_are_for_the_stated_reasons(shipped):
    float_core, exact_core = shipped.cores
    assert set(float_core.skip_reasons()) <= {"operation not implemented", "decorated", "empty input",
                                              "input not in [0, inf)", "negative exponent",
                                              "second argument not of the form [-h, h]", "no finite literal"}
    assert exact_core.skip_reasons()["unbounded input"] > 0 and exact_core.skip_reasons()["negative exponent"] > 0
    assert "div" in exact_core.not_implemented and "div" not in float_core.not_implemented
    assert float_core.not_implemented["pow"] > 1000
    assert float_core.operations["fraction_interval"].passed > 4000


def test_literals_denote_their_float_hull():
    (vec,) = parse_itl("testcase t { fma [0.1,0.1] [-0.0,0.1] [0X1.8P+1, 1e400] = [entire]; }", "t.itl")
    point, a, b = vec.args
    assert point.lo == point.hi == Fraction(1, 10)
    assert point.floats() == (math.nextafter(0.1, 0), 0.1)  # the hull: 0.1 (nearest) is above 1/10
    assert math.copysign(1.0, a.floats()[0]) == -1.0 and a.floats()[1] == 0.1  # -0.0 is kept
    assert b.floats() == (3.0, math.inf) and b.lo == 3
    assert float_up(Fraction(1, 10)) == 0.1 and float_down(Fraction(1, 10)) == math.nextafter(0.1, 0)
    assert float_down(Fraction(1, 2 ** 1075)) == 0.0 and float_up(Fraction(1, 2 ** 1075)) == 2.0 ** -1074
    assert float_down(Fraction(2) ** 1024) == 1.7976931348623157e308 and float_up(Fraction(2) ** 1024) == math.inf
    assert parse_number("0XF.FFFFFFFFFFFF8P+1020") == Fraction(1.7976931348623157e308)
    assert parse_number("-7451.145") == Fraction(-7451145, 1000)


def test_dropping_the_outward_rounding_of_add_is_caught(monkeypatch):
    monkeypatch.setattr(intervals, "add", lambda a, b: (a[0] + b[0], a[1] + b[1]))
    report = run_selftest([FI_LIB], platform=False)
    float_core = report.cores[0]
    assert float_core.operations["add"].failed > 0 and float_core.operations["add"].failures
    assert float_core.operations["add_cheap"].failed == 0 and not report.ok


def test_a_wrong_exact_product_is_caught(monkeypatch):
    monkeypatch.setattr(exact_intervals, "mul", lambda a, b: (a[0] * b[0], a[1] * b[1]))  # ignores signs
    report = run_selftest([FI_LIB], platform=False)
    assert report.cores[1].operations["mul"].failed > 0 and not report.ok


def test_a_literal_beyond_the_floats_is_unbounded_for_the_exact_core(tmp_path):
    text = "testcase big {\n    add [1.0,1e400] [1.0,2.0] = [2.0,infinity];\n}\n"
    float_core, exact_core = run_selftest([_write(tmp_path, text)], platform=False).cores
    assert float_core.operations["add"].passed == 1
    assert exact_core.operations["add"].skip_reasons == {"unbounded input": 1}


def test_a_tight_result_no_core_can_contain_fails(tmp_path):
    report = run_selftest([_write(tmp_path, WRONG)], platform=False)
    for core in report.cores:
        assert core.operations["add"].failed == 1
        assert core.operations["add"].failures[0]["vector"] == "add [1.0,2.0] [3.0,4.0] = [4.0,7.0];"


def test_platform_checks_pass_here_and_can_fail(monkeypatch):
    checks = platform_checks.run_platform_checks()
    assert [c.name for c in checks] == ["round_to_nearest_even", "no_flush_to_zero", "no_extended_precision",
                                        "no_fma_contraction", "nextafter_one_ulp", "correct_rounding"]
    assert all(c.passed for c in checks), [c for c in checks if not c.passed]
    real = np.nextafter
    monkeypatch.setattr(np, "nextafter", lambda x, d: real(real(x, d), d))  # two ulps
    assert not platform_checks.check_nextafter().passed


def test_functions_listed_exist_in_the_cores():
    assert all(hasattr(intervals, fn) for rows in FLOAT_FUNCTIONS.values() for fn, _ in rows)
    assert all(hasattr(exact_intervals, fn) for rows in EXACT_FUNCTIONS.values() for fn, _ in rows)


@pytest.mark.parametrize("text, line", [
    ("testcase a {\n add [1.0,2.0] [3.0 = [4.0,6.0];\n}\n", 2),
    ("testcase a {\n add [1.0,2.0] [3.0,4.0] [4.0,6.0];\n}\n", 2),
    ("testcase a {\n\n add [2.0,1.0] [3.0,4.0] = [4.0,6.0];\n}\n", 3),
    ("testcase a {\n add [1.0,2.0]_xyz [3.0,4.0] = [4.0,6.0];\n}\n", 2),
    ("testcase a {\n add [1.0,2.0] [3.0,4.0] = [4.0,6.0];\n", 2),
    ("/* never closed\ntestcase a { }", 1),
    ("testcase a {\n add [1.0,0x1.G] [3.0,4.0] = [4.0,6.0];\n}\n", 2),
])
def test_malformed_files_name_file_and_line(tmp_path, text, line):
    path = _write(tmp_path, text, "bad.itl")
    with pytest.raises(InputError, match=rf"bad\.itl:{line}: "):
        read_itl(path)


def test_cli_default_run_exits_0_with_json_shape(capsys):
    assert main(["selftest", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["passed"] is True and obj["vectors"] > 4000
    assert set(obj["cores"]) == {"float64", "exact"}
    for core in obj["cores"].values():
        assert core["failed"] == 0 and core["passed"] >= 200
        for row in core["operations"].values():
            assert {"passed", "failed", "skipped", "failures", "skip_reasons"} <= set(row)
    assert obj["cores"]["exact"]["operations"]["add"]["passed"] > 0
    assert [p["passed"] for p in obj["platform"]] == [True] * 6 and all(p["detail"] for p in obj["platform"])


def test_cli_text_exit_0_then_1(tmp_path, capsys):
    assert main(["selftest", "--itl", _write(tmp_path, SMALL)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert any(line.startswith("float64 add -> add ") and "passed    1" in line for line in out)
    assert any(line.startswith("exact   pown -> pown ") for line in out)
    assert any(line.startswith("platform no_fma_contraction") and "PASS" in line for line in out)
    assert out[-1].startswith("selftest PASSED: 4 vectors from 1 file(s)")
    assert main(["selftest", "--itl", _write(tmp_path, SMALL), _write(tmp_path, WRONG, "w.itl")]) == 1
    out = capsys.readouterr().out
    assert "FAILED" in out.splitlines()[-1] and "w.itl:2: add [1.0,2.0] [3.0,4.0] = [4.0,7.0];" in out


def test_cli_bad_input_exits_2_with_one_line(tmp_path, capsys):
    bad = _write(tmp_path, "testcase a {\n add [1.0,2.0] [3.0,4.0] = [4.0,6.0]\n}\n", "bad.itl")
    assert main(["selftest", "--itl", bad, "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.itl:2:" in err and "Traceback" not in err
    assert main(["selftest", "--itl", str(tmp_path / "missing.itl")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing.itl" in err


def test_vectors_and_licence_are_shipped_as_package_data():
    folder = Path(default_itl_files()[0]).parent
    assert {p.name for p in folder.iterdir()} >= {"fi_lib.itl", "libieeep1788_elem.itl", "LICENSE", "NOTICE"}
    pyproject = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text()
    assert '"data/itf1788/*"' in pyproject


def test_an_overflowed_end_never_becomes_nan(tmp_path, monkeypatch):
    """pown [MAX, MAX] 2 overflows: the result must be [MAX-ish, inf], and a core that turns the
    overflowed lower end into NaN (the former cheap step, inf - inf) fails the vector."""
    text = ("testcase overflow {\n    pown [0x1.FFFFFFFFFFFFFp1023,0x1.FFFFFFFFFFFFFp1023] 2 = "
            "[0x1.FFFFFFFFFFFFFp1023,infinity];\n}\n")
    path = _write(tmp_path, text)
    assert run_selftest([path], platform=False).cores[0].operations["pown"].passed == 1
    monkeypatch.setattr(intervals, "down_cheap", lambda x: x - (np.abs(x) * 2.0 ** -52 + 2.0 ** -1022))
    report = run_selftest([path], platform=False)
    assert report.cores[0].operations["pown"].failed == 1 and not report.ok

"""The fixture comparison helper: its tolerances by kind, and that no test compares a fixture otherwise."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from fixture_compare import FIXTURES, SOLVER_FACTOR, TOLERANCE, Expected, assert_matches, load_json, load_text

TESTS = Path(__file__).resolve().parent


def _matches(actual, expected, printed="solver") -> bool:
    try:
        assert_matches(actual, Expected(expected, "inline", printed))
    except AssertionError:
        return False
    return True


def test_exact_kinds():
    e = {"verdict": "proven", "family": "gf7", "joint": 3, "ok": True, "note": None, "terms": [["3/2", "abs"]]}
    assert _matches(dict(e), e)
    assert not _matches({**e, "verdict": "not certified"}, e)
    assert not _matches({**e, "joint": 4}, e)
    assert not _matches({**e, "ok": False}, e)
    assert not _matches({**e, "note": 0}, e)
    assert not _matches({**e, "terms": [["5/2", "abs"]]}, e)
    assert not _matches({**e, "extra": 1}, e)
    assert not _matches({k: v for k, v in e.items() if k != "joint"}, e)
    assert not _matches({**e, "terms": []}, e)


def test_computed_floats_within_their_tolerance():
    x = 2.1544346900318843
    assert _matches({"k1": [2.154434690031884]}, {"k1": [x]})
    assert _matches({"k1": x * (1 + 0.5 * TOLERANCE["computed"])}, {"k1": x})
    assert not _matches({"k1": x * (1 + 3 * TOLERANCE["computed"])}, {"k1": x})
    assert not _matches({"k1": float("nan")}, {"k1": x})
    assert _matches({"k1": float("nan")}, {"k1": float("nan")})


def test_solver_quantities_by_sign_and_magnitude():
    """Another LP solver release may return another point of the optimal face: same sign, same order."""
    e = {"lp_margin": 0.14187314122131328, "coefficients": ["1/64", "-3/4", "1"], "min_V": 0.5147600849093489,
         "proof": {"margin": 2.99e-08, "v_min": 7.8e-07}}
    assert _matches({**e, "lp_margin": 0.1418731412213133, "min_V": 0.5147600849093488}, e)
    # measured between Clarabel 0.6 and 0.11: a margin 21 times smaller, coefficients 30 % apart
    assert _matches({**e, "proof": {"margin": 1.42e-09, "v_min": 6.9e-07},
                     "coefficients": ["1/32", "-1/2", "13/10"]}, e)
    assert not _matches({**e, "proof": {"margin": -1.42e-09, "v_min": 6.9e-07}}, e)          # the sign flips
    assert not _matches({**e, "lp_margin": 0.14187314122131328 / (2 * SOLVER_FACTOR)}, e)
    assert not _matches({**e, "coefficients": ["1/64", "-3/4", str(3 * int(SOLVER_FACTOR))]}, e)
    assert not _matches({**e, "coefficients": ["x", "-3/4", "1"]}, e)
    assert not _matches({**e, "coefficients": ["1/64", "1"]}, e)                               # another length


def test_nlp_results_by_structure_only():
    e = {"paper_conditions": {"status": "fail", "margins": {"(17a) w1 > 0": 9.97, "(18a) alpha1 > 0": 6.69},
                              "smallest_margin": -0.00563, "not_evaluable": []}}
    other = {"paper_conditions": {"status": "not evaluable", "margins": {"(17a) w1 > 0": 9.5, "(18a) alpha1 > 0": 57.4},
                                  "smallest_margin": 0.0638, "not_evaluable": []}}
    assert _matches(other, e)
    assert not _matches({"paper_conditions": {**other["paper_conditions"], "margins": {"(17a) w1 > 0": 9.5}}}, e)
    assert not _matches({"paper_conditions": {**other["paper_conditions"], "smallest_margin": float("nan")}}, e)


def test_work_counts_and_trees():
    e = {"n_boxes": 18500, "rounds": 3, "tree": {"half": True, "section": [1.0, 1.0, 1.0], "roots": "1L" + "L" * 99}}
    assert _matches({**e, "n_boxes": 19000, "rounds": 4}, e)
    assert not _matches({**e, "n_boxes": 40000}, e)
    assert _matches({**e, "tree": {**e["tree"], "roots": "2" + "L" * 101}}, e)
    assert not _matches({**e, "tree": {**e["tree"], "roots": "L" * 40}}, e)
    assert not _matches({**e, "tree": {**e["tree"], "half": False}}, e)


def test_printed_text_of_a_deterministic_command():
    e = "joint 1: PROVEN by the replay of 9256 recorded boxes: V >= 8.52339e-11\n    1     25.5  proven  gf7\n"
    assert _matches(e, e, "exact")
    assert _matches(e.replace("8.52339e-11", "8.52338e-11"), e, "exact")   # the last digit rounds the other way
    assert not _matches(e.replace("8.52339e-11", "8.52336e-11"), e, "exact")
    assert not _matches(e.replace("9256", "9257"), e, "exact")              # replayed boxes: exact
    assert not _matches(e.replace("joint 1", "joint 2"), e, "exact")
    assert not _matches(e.replace("PROVEN", "NOT PROVEN"), e, "exact")
    assert not _matches(e.replace("gf7", "gf8"), e, "exact")
    assert _matches(e.replace("    1     25.5", "    1      25.5"), e, "exact")   # a column one space wider
    assert not _matches(e + "extra line\n", e, "exact")
    assert not _matches(e.replace("25.5", "25.7"), e, "exact")


def test_printed_text_of_a_pipeline_run():
    e = ("joint 1: proven - interval proof over 18500 boxes, margin 1.1e-10\n"
         "    3     20.5   fail (evaluable part: min margin -0.00563)   proven  gf5\n"
         "  paper conditions: fail (best margin -0.00563 at (17c) third minor > 0)\n")
    assert _matches(e, e)
    assert _matches(e.replace("1.1e-10", "2.4e-09").replace("18500", "19800"), e)
    assert _matches(e.replace("fail (evaluable part: min margin -0.00563)",
                              "not evaluable (evaluable part: min margin 0.0638)")
                     .replace("fail (best margin -0.00563 at (17c) third minor > 0)",
                              "not evaluable: theta undefined in the source (evaluable part passes, margin 0.0638)"), e)
    assert not _matches(e.replace("margin 1.1e-10", "margin -1.1e-10"), e)
    assert not _matches(e.replace("proven  gf5", "refuted  gf5"), e)
    assert not _matches(e.replace("gf5", "gf6"), e)
    assert not _matches(e.replace("    3 ", "    4 "), e)


def test_a_fixture_cannot_be_compared_with_equals():
    fixture = load_json("map4.json")
    with pytest.raises(TypeError, match="assert_matches"):
        _ = fixture == fixture.value
    with pytest.raises(TypeError):
        assert_matches({}, fixture.value)       # only loaded fixtures


def test_every_fixture_file_loads():
    for path in sorted(FIXTURES.iterdir()):
        loaded = load_json(path.name) if path.suffix == ".json" else load_text(path.name)
        assert isinstance(loaded, Expected)
        assert "{EXAMPLES}" not in str(loaded.value)


def _compares_a_fixture(node: ast.Compare, source: str) -> bool:
    if not any(isinstance(op, (ast.Eq, ast.NotEq)) for op in node.ops):
        return False
    text = ast.get_source_segment(source, node) or ""
    return any(word in text for word in ("load_json(", "load_text(", "load_output(", "fixtures", "FIXTURES",
                                         "_fixture_json(", "_fixture_text("))


def test_no_test_compares_a_fixture_digit_for_digit():
    """No test module compares a regression fixture with == (AST scan of every test)."""
    offenders = []
    for path in sorted(TESTS.glob("*.py")):
        if path.name in ("fixture_compare.py", Path(__file__).name):
            continue
        source = path.read_text()
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Compare) and _compares_a_fixture(node, source):
                offenders.append(f"{path.name}:{node.lineno}")
        if "fixtures/regression" in source or '"regression"' in source:
            # reading a regression fixture is allowed as an input file (a certificate to check); any
            # comparison with one goes through fixture_compare
            assert "read_text().replace(\"{EXAMPLES}\"" not in source, path.name
    assert offenders == []

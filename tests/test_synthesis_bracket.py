"""The Delta bracket of synthesised gains: `search` and `report` answer "how much perturbation do
these gains tolerate" with the largest Delta proven and the smallest refuted (exo_verify.synthesis.chosen_bracket).

The formatting tests here stub the bracket (and the synthesis) and test only what is printed and
written; the numbers come from a real bracket of a synthesised joint in tests/test_synthesis.py."""

import copy
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.gains import gains_from_dict, load_gains
from exo_verify.lyapunov.bracket import Bracket, ProvenEnd
from exo_verify.lyapunov.report import JointReport
from exo_verify.synthesis.gain_search import SynthesisResult, describe, write_outputs


def _gains(**extra):
    return {"controller": "dic", "gains": {"k1": [8.0, 20.0], "k2": [3.0, 6.0], "k3": [1.5, 6.0]}, **extra}


def test_gains_file_bracket_block_is_validated():
    ok = {"proven": [1.485, None], "refuted": [1.5, 6.0], "refuted_by": ["necessary condition", "witness"]}
    gs = gains_from_dict(_gains(bracket=ok), "g.yaml")
    assert gs.n_joints == 2 and gs.to_yaml_dict().keys() == {"controller", "gains"}   # read, not carried
    bad = [({**ok, "proven": [1.485]}, "bracket.proven: expected a list of 2"),
           ({**ok, "proven": [1.6, 1.0]}, "joint 1: the proven end 1.6 is not below the refuted end 1.5"),
           ({**ok, "refuted_by": ["guess", "witness"]}, "refuted_by[0]: expected one of"),
           ({**ok, "refuted_by": [None, "witness"]}, "joint 1: refuted and refuted_by must be both"),
           ({**ok, "proven": [-1.0, None]}, "bracket.proven[0]: must be positive"),
           ({"proven": ok["proven"], "refuted": ok["refuted"]}, "exactly the keys proven, refuted, refuted_by"),
           ([1, 2], "bracket: expected a mapping")]
    for block, needle in bad:
        with pytest.raises(InputError, match=needle.replace("[", r"\[").replace("]", r"\]")):
            gains_from_dict(_gains(bracket=block), "g.yaml")


def _bracket(proven, refuted, by="necessary condition"):
    return Bracket(ProvenEnd(proven, "gf6", f"interval proof at Delta {proven}"), refuted, by,
                   f"refuted at {refuted} ({by})")


def _result(brackets=True):
    """A synthesis of two joints (Delta 1 and 4) with stub brackets: for the formatting only."""
    gains = {"k1": np.array([8.0, 20.16]), "k2": np.array([3.0, 6.0]), "k3": np.array([1.5, 6.0])}
    reports = [JointReport(j + 1, "dic", {k: float(v[j]) for k, v in gains.items()}, d, "proven", "proof",
                           family="gf6")
               for j, d in enumerate((1.0, 4.0))]
    if brackets:
        reports[0].bracket, reports[1].bracket = _bracket(1.485, 1.5), _bracket(5.941, 6.0)
    return SynthesisResult("dic", np.array([1.0, 4.0]), [1, 2], [{"k1": 8.0, "k2": 3.0, "k3": 1.5}] * 2, gains,
                           reports, [], "torque", [10.0, 20.0], 1.0)


def test_search_prints_and_writes_the_bracket_of_the_chosen_gains(monkeypatch, capsys):
    import exo_verify.synthesis.gain_search as gs

    calls = []

    def stub_synthesise(*args, bracket=False, **kw):
        calls.append(bracket)
        res = _result(brackets=False)
        if bracket:
            for r, b in zip(res.reports, (_bracket(1.485, 1.5), _bracket(5.941, 16.6, "witness"))):
                r.bracket = b
        return res

    monkeypatch.setattr(gs, "synthesise", stub_synthesise)
    argv = ["search", "--controller", "dic", "--delta", "1,4,1,1,1", "--joints", "1,2", "--no-progress"]
    assert main(argv + ["--bracket"]) == 0
    out = capsys.readouterr().out
    assert "Delta bracket of the chosen gains" in out
    row = next(line for line in out.splitlines() if line.split()[:2] == ["2", "4"] and "witness" in line)
    assert row.split() == ["2", "4", "5.941", "gf6", "16.6", "witness", "2.79", "1.49"]
    assert "joint 1: bracket: proven Delta 1.485 (gf6), refuted Delta 1.5 (necessary condition)" in out
    assert main(argv + ["--json", "--bracket"]) == 0
    summary = json.loads(capsys.readouterr().out)
    b2 = summary["brackets"][1]
    assert (b2["joint"], b2["name"], b2["proven"], b2["refuted"], b2["refuted_by"]) == \
        (2, "shoulder_abduction_adduction", 5.941, 16.6, "witness")
    assert b2["proven_over_delta"] == pytest.approx(5.941 / 4) and "inside the proven range" in b2["place"]
    assert summary["reports"][1]["bracket"]["proven"] == 5.941
    assert main(argv + ["--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["brackets"] is None and summary["reports"][0]["bracket"] is None and calls == [True, True, False]


def test_written_gains_carry_the_bracket_block(tmp_path):
    res = _result()
    paths = write_outputs(res, tmp_path / "g.yaml")
    data = yaml.safe_load(paths["gains"].read_text())
    assert data["bracket"] == {"proven": [1.485, 5.941], "refuted": [1.5, 6.0],
                               "refuted_by": ["necessary condition"] * 2}
    assert load_gains(paths["gains"]).n_joints == 2
    cert = json.loads(paths["certificate"].read_text())
    assert [(b["joint"], b["proven"], b["refuted"]) for b in cert["brackets"]] == [(1, 1.485, 1.5), (2, 5.941, 6.0)]
    plain = write_outputs(_result(brackets=False), tmp_path / "h.yaml")
    assert "bracket" not in yaml.safe_load(plain["gains"].read_text())
    assert "brackets" not in json.loads(plain["certificate"].read_text())
    assert "Delta bracket" not in describe(_result(brackets=False), "proof")


def _report(bracketed, paper):
    from exo_verify.synthesis.report import Report

    syn = _result(brackets=bracketed)
    sim = SimpleNamespace(robot=None, metrics=[{"rmse": 0.1, "settling_time": 1.0, "max_tau": 2.0}] * 2, plant="p",
                          initial={"text": "x"}, options=SimpleNamespace(describe=lambda c: "loop"), controller="dic",
                          band=0.01)
    paper_reports = None
    if paper:
        paper_reports = [copy.deepcopy(r) for r in _result(brackets=False).reports]
        paper_reports[0].largest_delta = 1.2
        if bracketed:
            paper_reports[0].bracket = _bracket(1.3, 4.2, "witness")
    files = {"gains": Path("synthesised_gains.yaml"), "certificate": Path("synthesised_gains.certificate.json")}
    return Report("dic", np.array([1.0, 4.0]), "given", syn, paper and object(), paper_reports, sim,
                  paper and sim, {"synthesised": [], "paper": [], "files": files}, 1.0, bracketed=bracketed)


def test_report_table_has_the_bracket_column(tmp_path):
    from exo_verify.synthesis.report import write_markdown

    md = write_markdown(_report(True, True), tmp_path).read_text()
    assert "| verdict (family) | Delta bracket: proven / refuted (ratio) | rests on |" in md
    assert "| 1 | synthesised | 8 | 3 | 1.5 | proven (gf6) | 1.49 / 1.5 (1.01x) |" in md
    assert "| 1 | paper Table 1 | 8 | 3 | 1.5 | proven (gf6) | 1.3 / 4.2* (3.23x) |" in md
    assert "| 2 | paper Table 1 | 20.16 | 6 | 6 | proven (gf6) | - |" in md
    md = write_markdown(_report(False, True), tmp_path).read_text()   # without --bracket: the largest certifiable Delta
    assert "| largest certifiable Delta |" in md and "Delta bracket" not in md
    assert "| 1 | synthesised | 8 | 3 | 1.5 | proven (gf6) | - |" in md
    assert "| 1 | paper Table 1 | 8 | 3 | 1.5 | proven (gf6) | 1.2 |" in md


def test_proofs_step_down_no_further_than_the_delta_proven_before(monkeypatch):
    """The bracket of synthesised gains spends no proof at or below the Delta the joint is proven at
    (its own proof stands there); the search and proof are stubbed: only the count of attempts is tested."""
    from exo_verify.lyapunov import bracket

    tried = []
    monkeypatch.setattr(bracket, "_search_end", lambda *a: ("gf6", 10.0, "no coefficients at 10.2", 1, None, False))
    monkeypatch.setattr(bracket, "_proof_at",
                        lambda c, f, g, d, *a: (tried.append(d),
                                                (SimpleNamespace(found=False), SimpleNamespace(proven=False)))[1])
    gains = {"k1": 8.0, "k2": 3.0, "k3": 12.0}
    end = bracket.largest_proven_delta("dic", ["gf6"], gains, 12.0, floor=9.5)
    assert end.delta is None and "down to the Delta proven before, 9.5" in end.basis
    assert len(tried) == 3 and min(tried) > 9.5          # 10, 9.80, 9.61; 9.42 is below the floor
    tried.clear()
    bracket.largest_proven_delta("dic", ["gf6"], gains, 12.0)
    assert len(tried) == bracket.BRACKET_MAX_PROOFS      # without a floor: every attempt of the budget

"""The Delta bracket: its proven end is a replayable proof, its ends scale by the exact law, the
refuted end never lies below a proof, and ``exo-verify bracket`` refuses bad input in one line."""

from __future__ import annotations

import json

import pytest

from exo_verify.cli.main import main
from exo_verify.lyapunov import scaling
from exo_verify.lyapunov.bracket import bracket_joint, largest_proven_delta
from exo_verify.lyapunov.bracket_certificate import write_bracket_certificate
from exo_verify.lyapunov.pipeline import verify_joint

#: the module fixtures are computed once: every test of this module runs on one xdist worker
pytestmark = pytest.mark.xdist_group("bracket")

DIC4 = {"k1": 37.3, "k2": 16.2, "k3": 28.2}       # paper Table 1, DIC joint 4
STA1 = {"k1": 5.5, "k2": 1.7, "k3": 10.2}         # paper Table 1, 3-STA joint 1


@pytest.fixture(scope="module")
def sta_bracket():
    return bracket_joint("3sta", STA1, "gf6")


@pytest.mark.slow
def test_proven_end_is_a_proof_at_that_delta(sta_bracket):
    b = sta_bracket
    assert b.proven.delta is not None and b.proven.proof.proven
    assert b.refuted is not None and b.proven.delta < b.refuted <= STA1["k3"]
    # the proven end is at least where the pipeline proves: the Delta asked of Table 1
    assert b.proven.delta >= 1.0
    assert abs(b.ratio - b.refuted / b.proven.delta) < 1e-15 * b.ratio


@pytest.mark.slow
def test_bracket_certificate_is_replayed_by_check(sta_bracket, tmp_path, capsys):
    path = tmp_path / "bracket.json"
    write_bracket_certificate(path, "3sta", [(1, STA1, sta_bracket)])
    assert main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "bracket of joint 1" in out and "CONFIRMED" in out
    # tampering: the proven end moved above the Delta its proof holds at
    obj = json.loads(path.read_text())
    obj["brackets"][0]["proven"] = obj["brackets"][0]["proven"] * 1.5
    obj["brackets"][0]["ratio"] = obj["brackets"][0]["refuted"] / obj["brackets"][0]["proven"]
    path.write_text(json.dumps(obj))
    assert main(["check", str(path)]) == 1
    assert "NOT CONFIRMED" in capsys.readouterr().out


@pytest.mark.slow
def test_bracket_certificate_with_a_false_ratio_is_not_confirmed(sta_bracket, tmp_path, capsys):
    path = tmp_path / "bracket.json"
    write_bracket_certificate(path, "3sta", [(1, STA1, sta_bracket)])
    obj = json.loads(path.read_text())
    obj["brackets"][0]["ratio"] = 1.01
    path.write_text(json.dumps(obj))
    assert main(["check", str(path)]) == 1
    assert "ratio" in capsys.readouterr().out


@pytest.mark.parametrize("where", ["entry", "bracket"])
def test_a_refutation_below_a_proof_of_the_same_gains_is_rejected(where, tmp_path, capsys, monkeypatch):
    """The forgery of a transient 'witness' below a proven Delta: even when the witness replays as
    diverging, check rejects a refuted end at or below a proof of the same gains in the file."""
    from fixture_compare import fixture_path

    import exo_verify.lyapunov.independent.witness_replay as witness_replay

    cert = json.loads(fixture_path("dic_nold_cert.json").read_text())
    entry = next(e for e in cert["joints"] if e["joint"] == 3)          # DIC joint 3, proven at Delta = 1
    monkeypatch.setattr(witness_replay, "replay_witness", lambda w: (True, "diverges (forged)"))
    monkeypatch.setattr(witness_replay, "check_format", lambda w: None)   # the forged witness is not a real one
    forged = {"joint": 3, "controller": "dic", "gains": entry["gains"], "proven": None, "refuted": 0.99,
              "ratio": None, "refuted_by": "witness", "proven_certificate": None,
              "witness": {"controller": "dic", "gains": entry["gains"], "delta": 0.99}}
    if where == "bracket":      # the proof is the proven end of another joint's bracket with the same gains
        proof = {**forged, "joint": 4, "proven": entry["delta"], "refuted": None, "refuted_by": None,
                 "witness": None, "proven_certificate": {**entry, "joint": 4}}
        obj = {"format": cert["format"], "joints": [], "brackets": [proof, forged]}
    else:
        obj = {"format": cert["format"], "joints": [entry], "brackets": [forged]}
    path = tmp_path / "forged.json"
    path.write_text(json.dumps(obj))
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "a refutation cannot lie below a proof" in out and "NOT CONFIRMED" in out
    # the same witness above the proof is not contradicted
    forged["refuted"] = forged["witness"]["delta"] = 1.5
    path.write_text(json.dumps(obj))
    status = main(["check", str(path)])
    assert "a refutation cannot lie below a proof" not in capsys.readouterr().out and status == 0


def test_a_refuted_end_not_above_its_proven_end_is_rejected(tmp_path, capsys, monkeypatch):
    """Within one bracket: a refuted end equal to the proven end is refused even when its witness replays."""
    from fixture_compare import fixture_path

    import exo_verify.lyapunov.independent.witness_replay as witness_replay

    cert = json.loads(fixture_path("dic_nold_cert.json").read_text())
    entry = next(e for e in cert["joints"] if e["joint"] == 3)          # DIC joint 3, proven at Delta = 1
    monkeypatch.setattr(witness_replay, "replay_witness", lambda w: (True, "diverges (forged)"))
    monkeypatch.setattr(witness_replay, "check_format", lambda w: None)   # the forged witness is not a real one
    d = entry["delta"]
    bracket = {"joint": 3, "controller": "dic", "gains": entry["gains"], "proven": d, "refuted": d, "ratio": 1.0,
               "refuted_by": "witness", "proven_certificate": entry,
               "witness": {"controller": "dic", "gains": entry["gains"], "delta": d}}
    path = tmp_path / "forged.json"
    path.write_text(json.dumps({"format": cert["format"], "joints": [], "brackets": [bracket]}))
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert f"proven end {d!r} is not below the refuted end {d!r}" in out and "NOT CONFIRMED" in out


@pytest.mark.slow
def test_refuted_by_necessary_condition_must_be_k3(sta_bracket, tmp_path, capsys):
    if sta_bracket.refuted_by != "necessary condition":
        pytest.skip("this gain set is refuted by a witness below k3")
    path = tmp_path / "bracket.json"
    write_bracket_certificate(path, "3sta", [(1, STA1, sta_bracket)])
    obj = json.loads(path.read_text())
    obj["brackets"][0]["refuted"] = 0.5 * STA1["k3"]
    obj["brackets"][0]["ratio"] = obj["brackets"][0]["refuted"] / obj["brackets"][0]["proven"]
    path.write_text(json.dumps(obj))
    assert main(["check", str(path)]) == 1


@pytest.mark.slow
def test_proven_end_scales_exactly_with_the_gains():
    """L = 64: L^(2/3), L^(1/2), L are powers of two, so the scaled problem is the same problem in
    floating point and every bisection point scales exactly."""
    L = 64.0
    # gf5 stops well below k3 (about 7.7), so the bisection of the search and the proof both run
    base = largest_proven_delta("dic", ["gf5"], DIC4, DIC4["k3"], known_ok=1.0, known_family="gf5")
    big = scaling.scale_gains("dic", DIC4, L)
    scaled = largest_proven_delta("dic", ["gf5"], big, big["k3"], known_ok=L, known_family="gf5")
    assert base.delta is not None and base.delta < DIC4["k3"] / 2
    assert scaled.delta == L * base.delta


@pytest.mark.slow
def test_bracket_never_moves_a_proven_verdict():
    rep = verify_joint("dic", DIC4, 1.0, 4, paper=False, bracket=True)
    assert rep.verdict == "proven"
    assert rep.bracket.proven.delta >= 1.0
    assert "proven range" in rep.bracket.place(1.0)


@pytest.mark.parametrize("argv, needle", [
    (["--joints", "0"], "--joints: joint 0 is not in 1..5"),
    (["--joints", "1,x"], "--joints: expected a comma list"),
    (["--joints", "2,2"], "listed twice"),
    (["--family", "gf99"], "family"),
])
def test_bracket_cli_refuses_bad_options(argv, needle, capsys):
    from pathlib import Path

    gains = Path(__file__).resolve().parents[1] / "examples" / "gains" / "table1_dic.yaml"
    assert main(["bracket", "--controller", "dic", "--gains", str(gains), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_stiff_gains_are_not_refuted_by_an_integration_artefact():
    """Explicit Euler at a fixed relative step named a divergence for DIC (1e6, 1e3, 2) at Delta = 1
    that accurate integration does not show; the verdict now rests on a witness confirmed with error
    control, and there is none."""
    rep = verify_joint("dic", {"k1": 1e6, "k2": 1e3, "k3": 2.0}, 1.0, family="gf4", bisect=False, paper=False)
    assert rep.verdict != "refuted"
    assert "no divergence witness" in rep.rests_on


def test_a_delta_asked_inside_the_last_bisection_step_is_proven_there(monkeypatch):
    """``proven_at_asked``: a Delta asked between the proven end and k3 gets one search and proof of its
    own, which become the proven end when the proof holds; below the proven end, or at k3 and above,
    nothing is tried.  The search and proof are stubbed: only what is tried and kept is tested."""
    from types import SimpleNamespace

    from exo_verify.lyapunov import bracket

    tried = []
    verdict = {"proven": True}

    def proof_at(controller, fam, gains, delta, budget, search, working=None):
        tried.append((fam, delta))
        cs = SimpleNamespace(found=True, terms=["t"], coefficients=[1])
        return cs, SimpleNamespace(proven=verdict["proven"], n_boxes=7)

    monkeypatch.setattr(bracket, "_proof_at", proof_at)
    gains = {"k1": 2.7, "k2": 5.345, "k3": 1.1}

    def end():
        return bracket.ProvenEnd(0.995, "gf8", "interval proof at Delta 0.995; no proof at 1.005", searches=18,
                                 proofs=3)

    got = bracket.proven_at_asked(end(), "dic", gains, ["gf6", "gf8"], 1.0)
    assert tried == [("gf8", 1.0)] and got.delta == 1.0 and got.family == "gf8"
    assert got.basis.startswith("interval proof at the Delta asked, 1, on 7 boxes") and "0.995" in got.basis
    assert (got.searches, got.proofs) == (19, 4)
    for asked in (None, 0.9, 0.995, 1.1, 2.0):                 # nothing to try: the end stands as it is
        tried.clear()
        assert bracket.proven_at_asked(end(), "dic", gains, ["gf8"], asked).delta == 0.995 and not tried
    verdict["proven"] = False
    got = bracket.proven_at_asked(end(), "dic", gains, ["gf8"], 1.0)
    assert got.delta == 0.995 and got.basis.endswith("at the Delta asked, 1: no proof within the budget "
                                                      f"({bracket.ProofBudget(max_boxes=bracket.BRACKET_PROOF_MAX_BOXES).describe()})")
    none = bracket.ProvenEnd(None, None, "no proof", searches=2)
    tried.clear()
    verdict["proven"] = True
    assert bracket.proven_at_asked(none, "dic", gains, ["gf6", "gf8"], 1.0).delta == 1.0 and tried == [("gf8", 1.0)]

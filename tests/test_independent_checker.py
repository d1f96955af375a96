"""The independent checker: its own V-dot agrees with the prover's, its bounds are sound, and it
accepts a certificate only when the recorded boxes prove the written claims.

References: the prover's exact V-dot (:mod:`exo_verify.lyapunov.proof.field`, derived from
exo_verify.controllers by another route) for the derivation; CasADi evaluations of V and V-dot
(:mod:`exo_verify.lyapunov.candidates`, from the controller code) at points inside recorded boxes for
the bounds.
"""

import json
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from exo_verify.cli.main import main
from exo_verify.lyapunov.candidates import lyapunov_function, vdot_function
from exo_verify.lyapunov.certificate import read_certificate
from exo_verify.lyapunov.independent.boxes import ExactPoly
from exo_verify.lyapunov.independent.derivation import all_orthants, orthant_polys, restrict
from exo_verify.lyapunov.independent.replay import leaves, replay, roots
from exo_verify.lyapunov.proof.enclosure import fold
from exo_verify.lyapunov.proof.field import derive

FIX = Path(__file__).parent / "fixtures"
DIC = FIX / "regression" / "dic_nold_cert.json"
STA = FIX / "sta_gf5_certificate.json"
NAMES = ("e1", "z2", "e3")


def _entry(path, joint=None):
    """The entry of ``joint`` (default: DIC joint 3, gf5, 6,450 recorded boxes; the 3-STA file's only one)."""
    entries = read_certificate(path)
    joint = joint or (3 if path == DIC else entries[0]["joint"])
    return next(e for e in entries if e["joint"] == joint)


def _replay(e, tree=None, **changes):
    e = dict(e, **changes)
    return replay(e["controller"], e["gains"], e["delta"], [(t.powers, t.kinds) for t in e["terms"]],
                  e["coefficients"], NAMES, e["proof"].tree if tree is None else tree)


@pytest.mark.parametrize("path", [DIC, STA], ids=["dic", "3sta"])
def test_vdot_agrees_with_the_prover_in_every_orthant(path):
    e = _entry(path)
    d = derive(e["controller"], e["gains"], e["delta"], e["terms"], e["coefficients"])
    sw = {"dic": 0, "3sta": 1}[e["controller"]]
    for sigma in all_orthants():
        V, W = orthant_polys(e["controller"], e["gains"], [(t.powers, t.kinds) for t in e["terms"]],
                             e["coefficients"], sigma, NAMES)
        assert V == {k: c for k, c in fold(d.V, sigma, sigma, 1).items() if c}
        for s in (1, -1):
            for pm in (1, -1):
                theirs = fold(d.nominal, sigma, sigma, s)
                fold(d.g, sigma, sigma, s, scale=pm * d.delta, into=theirs)
                mine = restrict(W, s, pm * F(e["delta"]))
                assert mine == {k: c for k, c in theirs.items() if c}, (sigma, s, pm, sw)


@pytest.mark.parametrize("path", [DIC, STA], ids=["dic", "3sta"])
def test_recorded_proof_replays(path):
    e = _entry(path)
    out = _replay(e)
    assert out.ok and out.problem is None
    assert out.n_leaves == sum(code.count("L") for code in e["proof"].tree["roots"])
    assert 0 < out.v_min and out.vdot_max < 0


def test_bounds_contain_casadi_values_inside_recorded_boxes():
    """Exact box bounds against V and V-dot evaluated by CasADi from the controller code."""
    e = _entry(DIC)
    terms = [(t.powers, t.kinds) for t in e["terms"]]
    Vf, Wf = lyapunov_function("dic", e["terms"]), vdot_function("dic", e["terms"])
    w = np.array([float(c) for c in e["coefficients"]])
    rng = np.random.default_rng(3)
    tree = e["proof"].tree
    checked = 0
    for (lo, hi, e0, sigma), code in list(zip(roots(tree["section"], tree["half"]), tree["roots"]))[::3]:
        V = ExactPoly(orthant_polys("dic", e["gains"], terms, e["coefficients"], sigma, NAMES)[0])
        Wd = orthant_polys("dic", e["gains"], terms, e["coefficients"], sigma, NAMES)[1]
        for pm in (1, -1):
            W = ExactPoly(restrict(Wd, sigma[0], pm * F(e["delta"])))
            for blo, bhi, be in list(leaves(code, lo, hi, e0))[:40]:
                vl, wu = F(*V.lower(blo, bhi, be)), F(*W.upper(blo, bhi, be))
                for _ in range(3):
                    u = np.array([(a + rng.random() * (b - a)) / 2 ** be for a, b in zip(blo, bhi)])
                    z = [sigma[0] * u[0] ** 3, sigma[1] * u[1] ** 2, sigma[2] * u[2]]
                    if min(abs(v) for v in z) == 0:
                        continue
                    k = [e["gains"][n] for n in ("k1", "k2", "k3")]
                    v = float(Vf(z, w))
                    vd = float(Wf(z, w, k, sigma[0], pm * e["delta"]))
                    tol = 1e-9 * max(1.0, abs(v))
                    assert v >= float(vl) - tol and vd <= float(wu) + 1e-9 * max(1.0, abs(vd))
                    checked += 1
    assert checked > 100


def test_tree_tampering_is_rejected():
    e = _entry(DIC)
    tree = e["proof"].tree
    big = max(range(len(tree["roots"])), key=lambda i: len(tree["roots"][i]))

    def edited(code):
        roots_ = list(tree["roots"])
        roots_[big] = code
        return dict(tree, roots=roots_)

    code = tree["roots"][big]
    assert "ends before" in _replay(e, edited(code[:-1])).problem
    assert "after the end" in _replay(e, edited(code + "L")).problem
    assert "not shown" in _replay(e, edited("L")).problem           # one coarse box does not prove it
    assert "recorded trees for" in _replay(e, dict(tree, roots=tree["roots"][:-1])).problem


def test_half_section_needs_an_even_candidate():
    e = _entry(DIC)
    assert e["proof"].tree["half"]
    odd = type(e["terms"][0])((F(5, 3), F(0), F(0)), ("sgn", "abs", "abs"))   # sgn(e1)|e1|^(5/3): odd, degree 5
    out = _replay(e, terms=e["terms"] + [odd], coefficients=e["coefficients"] + [F(1, 10 ** 30)])
    assert not out.ok and "V(-z) != V(z)" in out.problem


def test_a_candidate_that_is_not_homogeneous_is_not_checkable():
    """The section argument needs V of one degree: a term of another degree is refused, however small."""
    e = _entry(DIC)
    other = type(e["terms"][0])((F(0), F(0), F(4)), ("abs", "abs", "abs"))   # |e3|^4: degree 4, even
    out = _replay(e, terms=e["terms"] + [other], coefficients=e["coefficients"] + [F(1, 10 ** 30)])
    assert not out.ok and "not checkable" in out.problem and "degrees [4, 5]" in out.problem


def test_edited_claims_are_judged_by_the_boxes(tmp_path, capsys):
    """A claim that the recorded boxes still prove is accepted as proven for the edited values (and
    says so exactly); one they do not prove is refused; neither depends on the recorded margin."""
    obj = json.loads(DIC.read_text())
    obj["joints"] = [j for j in obj["joints"] if j["joint"] == 3]
    obj.pop("brackets", None)
    obj["joints"][0]["proof"]["margin"] = None
    obj["joints"][0]["gains"]["k3"] = 25.300000000000004
    p = tmp_path / "c.json"
    p.write_text(json.dumps(obj))
    assert main(["check", str(p)]) == 0
    assert "k3=25.300000000000004" in capsys.readouterr().out
    obj["joints"][0]["delta"] = 30.0
    p.write_text(json.dumps(obj))
    assert main(["check", str(p)]) == 1
    assert "delta=30.0" in capsys.readouterr().out


def test_no_recorded_proof_is_not_proven(tmp_path, capsys):
    obj = json.loads(DIC.read_text())
    obj["joints"] = [j for j in obj["joints"] if j["joint"] == 3]
    obj.pop("brackets", None)
    obj["joints"][0]["proof"] = None
    p = tmp_path / "c.json"
    p.write_text(json.dumps(obj))
    assert main(["check", str(p)]) == 1
    assert "records no proof" in capsys.readouterr().out


def _one_line(err):
    lines = [line for line in err.strip().splitlines() if line]
    return len(lines) == 1 and lines[0].startswith("exo-verify: error:") and "Traceback" not in err


@pytest.mark.parametrize("edit, words", [
    (lambda j: j.update(family="paper"), "family label 'paper' does not match"),
    (lambda j: j.update(delta=1e9), "outside the supported range"),
    (lambda j: j.update(joint=int("1" + "0" * 400)), "joints[0].joint"),
    (lambda j: j["gains"].update(k1=int("1" + "0" * 400)), "joints[0].gains.k1"),
    (lambda j: j.update(delta=int("1" + "0" * 400)), "joints[0].delta"),
])
def test_false_label_out_of_range_and_huge_values_are_unusable_input(tmp_path, capsys, edit, words):
    obj = json.loads(DIC.read_text())
    edit(obj["joints"][0])
    p = tmp_path / "c.json"
    p.write_text(json.dumps(obj))
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert _one_line(err) and words in err


def test_duplicate_json_keys_are_refused(tmp_path, capsys):
    text = DIC.read_text().replace('"delta": 1.0,', '"delta": 1.0, "delta": 1.3,', 1)
    p = tmp_path / "c.json"
    p.write_text(text)
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert _one_line(err) and "'delta' given twice" in err


@pytest.mark.parametrize("path", [DIC, STA], ids=["dic", "3sta"])
def test_smear_split_proof_replays(path):
    """The smear rule halves boxes along other sides than the widest: its tree is a different proof
    of the same claim, and the independent checker accepts it (it replays whichever side each node
    was halved along)."""
    from exo_verify.lyapunov.proof import prove

    e = _entry(path)
    widest = prove(e["controller"], e["gains"], e["delta"], e["terms"], e["coefficients"])
    smear = prove(e["controller"], e["gains"], e["delta"], e["terms"], e["coefficients"], split="smear")
    assert widest.proven and smear.proven and smear.tree != widest.tree
    out = _replay(e, smear.tree)
    assert out.ok and out.n_leaves == sum(code.count("L") for code in smear.tree["roots"])

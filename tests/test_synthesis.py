"""Gain synthesis and certified-region maps (the synthesis issue's tests)."""

import json

import pytest
import yaml

from exo_verify.cli.main import main
from exo_verify.lyapunov.scaling import scale_gains
from exo_verify.synthesis.gain_search import synthesise, write_outputs
from exo_verify.synthesis.region_map import region_map

#: the module fixtures are computed once: every test of this module runs on one xdist worker
pytestmark = pytest.mark.xdist_group("synthesis")

SMALL = {"k1": (4.0, 8.0), "k2": (3.0,), "k3": (1.5,)}


@pytest.fixture(scope="module")
def synthesis_margin():
    return synthesise("dic", [1.0, 4.0], objective="margin", grid=SMALL)


def test_synthesised_gains_pass_check(synthesis_margin, tmp_path, capsys):
    res = synthesis_margin
    assert all(r.verdict == "proven" for r in res.reports)
    paths = write_outputs(res, tmp_path / "gains.yaml")
    data = yaml.safe_load(paths["gains"].read_text())
    assert data["controller"] == "dic" and len(data["gains"]["k1"]) == 2
    from exo_verify.lyapunov.robot_record import robot_record

    assert data["robot"] == robot_record(None) == json.loads(paths["certificate"].read_text())["robot"]
    assert main(["check", str(paths["certificate"])]) == 0
    assert "proven" in capsys.readouterr().out.lower()
    # the gains file is a valid gains file that `exo-verify` certifies at its own delta
    assert main(["--controller", "dic", "--gains", str(paths["gains"]), "--family", "gf6", "--json"]) == 0


def test_synthesised_gains_follow_the_scaling_law(synthesis_margin):
    res = synthesis_margin
    g1 = {k: res.gains[k][0] for k in ("k1", "k2", "k3")}
    g4 = {k: res.gains[k][1] for k in ("k1", "k2", "k3")}
    expected = scale_gains("dic", g1, 4.0)  # joint 2 has 4 x the Delta of joint 1
    for k in ("k1", "k2", "k3"):
        assert g4[k] == pytest.approx(expected[k], rel=1e-12)
    assert res.reports[1].delta == 4.0 and res.reports[1].verdict == "proven"


@pytest.mark.slow
def test_bracket_of_a_synthesised_joint(synthesis_margin, tmp_path):
    """A real bracket of the first synthesised joint (`search` reports it; tests/test_synthesis_bracket.py
    has the formatting): the gains (8, 3, 1.5) chosen for Delta 1 are proven up to Delta 1.485 and
    refuted at 1.5 = k3 (exact); the proven end is an interval proof at that Delta."""
    import copy

    from exo_verify.parallel import JobQueue
    from exo_verify.synthesis.chosen_bracket import bracket_on_queue

    res = copy.deepcopy(synthesis_margin)
    res.joints, res.reports, res.deltas = res.joints[:1], res.reports[:1], res.deltas[:1]
    res.gains = {k: v[:1] for k, v in res.gains.items()}
    with JobQueue(workers=1) as queue:      # as synthesise(bracket=True) does, on its queue (here: this process)
        note = bracket_on_queue("dic", res.reports, "auto", queue, lambda m: None, lambda label, n: None)
    assert note.startswith("Delta bracket of the chosen gains in")
    b = res.reports[0].bracket
    assert b.refuted == 1.5 and b.refuted_by == "necessary condition"
    assert 1.0 < b.proven.delta < 1.5 and b.ratio <= 1.02
    assert b.proven.proof.proven and b.proven.family == res.reports[0].family
    paths = write_outputs(res, tmp_path / "g.yaml")
    assert yaml.safe_load(paths["gains"].read_text())["bracket"]["proven"] == [b.proven.delta]
    (entry,) = json.loads(paths["certificate"].read_text())["brackets"]
    assert entry["proven_certificate"]["delta"] == b.proven.delta and entry["refuted"] == 1.5


@pytest.mark.slow
def test_map_agrees_with_direct_verification(tmp_path, capsys):
    """A proven point and a point not proven of a 3 x 2 map get the same verdict from the main job."""
    rmap = region_map("dic", 2.0, 4.0, (3.0, 20.0), (1.0, 10.0), 3, 2, families=("gf6",))
    assert len(rmap.verdicts) == 2 and len(rmap.verdicts[0]) == 3
    points = [(i, j) for i in (0, 1) for j in (0, 1, 2)]
    chosen = [next(p for p in points if (rmap.verdicts[p[0]][p[1]] == "proven") is want) for want in (True, False)]
    for i, j in chosen:
        k1, k2 = float(rmap.k1[j]), float(rmap.k2[i])
        f = tmp_path / f"g{i}{j}.yaml"
        f.write_text(yaml.safe_dump({"controller": "dic", "delta": 2.0,
                                     "gains": {"k1": [k1], "k2": [k2], "k3": [4.0]}}))
        code = main(["--controller", "dic", "--gains", str(f), "--family", "gf6", "--json"])
        report = json.loads(capsys.readouterr().out)
        verdict = report["joints"][0]["verdict"]
        if rmap.verdicts[i][j] == "proven":
            assert verdict == "proven" and code == 0
        else:
            assert verdict != "proven" and code == 1


def test_bad_search_options_exit_2(tmp_path, capsys):
    for argv in (["search", "--controller", "ntsmc", "--delta", "1"],
                 ["search", "--controller", "dic", "--delta", "-1"],
                 ["search", "--controller", "dic", "--delta", "1", "--objective", "speed"],
                 ["search", "--controller", "dic", "--delta", "1", "--joints", "7"],
                 ["map", "--controller", "dic", "--k3", "0.5", "--delta", "1"],
                 ["map", "--controller", "dic", "--k3", "2", "--family", "gf9"],
                 ["report", "--controller", "dic", "--out", str(tmp_path / "r"), "--family", "x"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "r").exists()


def test_map_verifies_the_paper_points_themselves():
    """Each paper marker carries the verdict of those gains at the equivalent Delta (exact scaling)."""
    from exo_verify.lyapunov import verify_joint
    from exo_verify.paper import TABLE1

    rmap = region_map("dic", 1.0, 2.0, (1.0, 30.0), (1.0, 10.0), 2, 2, families=("gf6",))
    assert [p["joint"] for p in rmap.paper_points] == [1, 2, 3, 4, 5]
    p = rmap.paper_points[3]  # joint 4, proven up to Delta ~ 27 with gf6
    gains = {k: TABLE1["dic"][k][3] for k in ("k1", "k2", "k3")}
    assert p["delta_equivalent"] == pytest.approx(gains["k3"] / 2.0)
    direct = verify_joint("dic", gains, p["delta_equivalent"], family="gf6", bisect=False, paper=False)
    assert (p["verdict"] == "proven") == (direct.verdict == "proven")

"""Synthesis certifies candidates lazily (in the order of each joint's objective) and proves the
chosen certificate scaled to each joint: the same choice as certifying every candidate first."""

import numpy as np
import pytest

from exo_verify.gains import GainSet
from exo_verify.lyapunov.scaling import scale_gains
from exo_verify.simulate.experiments import simulate_gains
from exo_verify.synthesis.gain_search import REFINE, certify_job, grid_candidates, synthesise

GRID = {"k1": (4.0, 8.0), "k2": (3.0, 6.0), "k3": (1.5,)}
DELTAS = [1.0, 4.0, 1.0, 4.0, 2.0]


def _torques(cands, default_model):
    out = []
    for c in cands:
        per = [scale_gains("dic", c, d) for d in DELTAS]
        gs = GainSet("dic", {k: np.array([g[k] for g in per]) for k in ("k1", "k2", "k3")}, np.array(DELTAS), "<t>")
        v = simulate_gains(gs, "tracking", model=default_model).metric("max_tau")
        out.append(np.where(np.isfinite(v), v, np.inf))
    return np.array(out)


def _eager_choice(cands, default_model):
    """The rule written out: certify everything, take each joint's smallest peak torque (first on ties)."""
    ok = [certify_job("dic", c["k1"], c["k2"], c["k3"], 1.0, "gf6", "proof", False)["ok"] for c in cands]
    vals = _torques(cands, default_model)
    return [min((i for i in range(len(cands)) if ok[i]), key=lambda i: (vals[i, j], i)) for j in range(len(DELTAS))]


@pytest.mark.slow
def test_lazy_synthesis_chooses_what_certifying_everything_would(default_model, monkeypatch):
    res = synthesise("dic", DELTAS, family="gf6", objective="torque", grid=GRID, model=default_model)
    grid = grid_candidates("dic", GRID)
    first = _eager_choice(grid, default_model)
    extra = [{"k1": grid[i]["k1"] * a, "k2": grid[i]["k2"] * b, "k3": grid[i]["k3"]} for i in sorted(set(first))
             for a in (1.0, *REFINE) for b in (1.0, *REFINE) if (a, b) != (1.0, 1.0)]
    pool = grid + extra
    final = _eager_choice(pool, default_model)
    assert res.normalised == [pool[i] for i in final]
    assert all(r.verdict == "proven" for r in res.reports)
    # every joint's evidence is the chosen certificate scaled by the law and proven at the joint's own gains
    assert all("given, not searched" in r.rests_on for r in res.reports)
    assert len(res.candidates) <= len(pool)
    # what was certified ahead of time depends on the workers' speed; the choice and the record do not
    monkeypatch.setenv("EXO_VERIFY_WORKERS", "1")
    serial = synthesise("dic", DELTAS, family="gf6", objective="torque", grid=GRID, model=default_model)
    assert serial.normalised == res.normalised and serial.notes == res.notes
    assert serial.objective_values == res.objective_values
    assert [c["gains"] for c in serial.candidates] == [c["gains"] for c in res.candidates]


@pytest.mark.slow
def test_a_candidate_proven_by_verify_joint_is_certified_by_the_synthesis():
    """The synthesis certifies by the map's per-point procedure, which proves at least what
    ``verify_joint`` with --family auto proves (and here, at Delta = 1, exactly that)."""
    from exo_verify.lyapunov import verify_joint

    for g in ({"k1": 2.0, "k2": 3.0, "k3": 1.5}, {"k1": 2.0, "k2": 1.5, "k3": 1.5}, {"k1": 8.0, "k2": 3.0, "k3": 2.5}):
        rep = verify_joint("dic", g, 1.0, 1, "auto", use_proof=True, bisect=False, paper=False, refute_sim=False)
        job = certify_job("dic", g["k1"], g["k2"], g["k3"], 1.0, "auto", "proof", False)
        assert job["ok"] == (rep.verdict == "proven"), (g, rep.verdict, job["verdict"])
        assert job["family"] == rep.family

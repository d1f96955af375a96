"""Certified-region maps by blocks (exo_verify/synthesis/region_blocks.py, docs/map.md).

* the lemma the blocks rest on, checked against an independent computation: the nominal V-dot of
  every term (CasADi's derivative of the error system) is affine in the gains of DIC and in k1 of
  3-STA at a fixed k2, and NOT affine in k2 of 3-STA (so the test can fail, and 3-STA blocks are
  rows only);
* a certificate proven at a rectangle's corners is proven (by its own interval proof) inside;
* a map by blocks has the verdicts of the same map point by point, where blocks are proven, and
  across the certified region's edge, where it skips searches that must fail (37 of 82 run);
* a certificate searched for a block's four corners at once holds there and inside.
"""

import numpy as np
import pytest

from exo_verify.lyapunov import candidates, prove_certificate
from exo_verify.synthesis import region_blocks
from exo_verify.synthesis.region_map import map_job, region_map


def _tdot(controller, family, x, k):
    f = candidates.term_rates_function(controller, candidates.family_terms(controller, family))
    return np.array([np.array(f(xi, k, 1.0)[1]).ravel() for xi in x])


@pytest.mark.parametrize("controller,family,ka,kb,affine", [
    ("dic", "gf6", [3.0, 2.0, 1.5], [11.0, 7.5, 4.0], True),
    ("3sta", "gf5", [3.0, 2.0, 1.5], [11.0, 2.0, 4.0], True),     # k1 and k3 vary, k2 fixed
    ("3sta", "gf5", [3.0, 2.0, 1.5], [3.0, 6.0, 1.5], False),     # k2 varies: not affine
])
def test_vdot_is_affine_in_the_gains_the_blocks_vary(controller, family, ka, kb, affine):
    x = np.random.default_rng(0).uniform(0.05, 1.0, (20, 3)) * np.array([1, 1, 1])
    a, b = _tdot(controller, family, x, ka), _tdot(controller, family, x, kb)
    m = _tdot(controller, family, x, list((np.array(ka) + np.array(kb)) / 2))
    err = np.max(np.abs(m - (a + b) / 2)) / np.max(np.abs(m))
    assert (err < 1e-12) if affine else (err > 1e-6)


def test_split_keeps_rows_for_3sta_and_halves_dic_blocks():
    assert region_blocks.split((0, 4, 0, 4), True) == [(0, 2, 0, 2), (0, 2, 2, 4), (2, 4, 0, 2), (2, 4, 2, 4)]
    assert region_blocks.split((3, 3, 0, 4), False) == [(3, 3, 0, 2), (3, 3, 2, 4)]
    assert region_blocks.split((0, 1, 0, 4), True) == [(0, 1, 0, 2), (0, 1, 2, 4)]
    assert region_blocks.initial_blocks(4, 3, False) == [(0, 0, 0, 3), (1, 1, 0, 3), (2, 2, 0, 3)]


def test_certificate_proven_at_corners_is_proven_inside():
    k1, k2 = (10.5, 11.8), (8.0, 8.8)
    corners = [(a, b) for a in k1 for b in k2]
    res = [map_job("dic", a, b, 2.0, 1.0, ("gf6",), True, False) for a, b in corners]
    assert all(r["verdict"] == "proven" for r in res)
    won = region_blocks.cross_prove_job("dic", corners, 2.0, 1.0,
                                        [(n, r["terms"], r["coefficients"], r["boxes"]) for n, r in enumerate(res)],
                                        "gf6")
    assert won is not None
    terms, coeffs = res[won]["terms"], res[won]["coefficients"]
    for a, b in np.random.default_rng(1).uniform([k1[0], k2[0]], [k1[1], k2[1]], (3, 2)):
        proof, _ = prove_certificate("dic", {"k1": float(a), "k2": float(b), "k3": 2.0}, 1.0, terms, coeffs)
        assert proof.proven


@pytest.mark.slow
def test_block_map_has_the_verdicts_of_the_point_map():
    args = ("dic", 1.0, 2.0, (9.0, 13.0), (7.0, 10.0), 5, 5)
    by_blocks = region_map(*args, families=("gf6",), blocks=True)
    by_points = region_map(*args, families=("gf6",), blocks=False)
    assert by_blocks.blocks["points_proven_by_blocks"] > 0
    assert by_blocks.verdicts == by_points.verdicts and by_blocks.verdict_family == by_points.verdict_family
    assert by_points.blocks is None


@pytest.mark.slow
def test_a_common_certificate_of_the_corners_is_proven_inside():
    from exo_verify.lyapunov import search_common_certificate
    from exo_verify.lyapunov.search import prepare_family
    from exo_verify.lyapunov.search.family import margins
    from exo_verify.lyapunov.search.robust import search_many

    k1, k2 = np.geomspace(0.5, 40, 40)[[25, 29]], np.geomspace(0.3, 15, 40)[[30, 34]]
    gains = [{"k1": float(a), "k2": float(b), "k3": 2.0} for b in k2 for a in k1]
    fam = prepare_family("dic", "gf6", gains[0])
    ks = [[g["k1"], g["k2"], 2.0] for g in gains]
    res = search_many(fam, ks, 1.0)
    assert res.feasible
    for k in ks:                                   # the LP's claim, evaluated independently at each corner
        V, W = margins(fam, res.working, k, 1.0, res.w)
        assert V.min() > 0 and W.max() < 0
    terms, coeffs = search_common_certificate("dic", "gf6", gains, 1.0)
    for g in gains:
        assert prove_certificate("dic", g, 1.0, terms, coeffs)[0].proven
    for a, b in np.random.default_rng(2).uniform([k1[0], k2[0]], [k1[1], k2[1]], (2, 2)):
        proof, _ = prove_certificate("dic", {"k1": float(a), "k2": float(b), "k3": 2.0}, 1.0, terms, coeffs)
        assert proof.proven
    assert search_common_certificate("3sta", "gf4", [{"k1": 3.0, "k2": 2.0, "k3": 1.5}], 1.0) is None


@pytest.mark.slow
def test_skipping_what_must_fail_keeps_the_verdicts_of_the_point_map(monkeypatch):
    """A 6 x 6 map across the certified region's edge: by blocks, families are skipped on a neighbour's
    states (and neighbours' certificates that fail at a sample are not proven), so fewer searches
    run; the verdicts and families are those of the map point by point."""
    import importlib

    rm = importlib.import_module("exo_verify.synthesis.point_verdict")
    monkeypatch.setenv("EXO_VERIFY_WORKERS", "1")          # in this process, so the calls can be counted
    calls = {"search": 0}
    fast = rm._fast_proof

    def counted(*a, **k):
        calls["search"] += 1
        return fast(*a, **k)

    monkeypatch.setattr(rm, "_fast_proof", counted)
    args = ("dic", 1.0, 2.0, (1.5, 6.0), (1.0, 5.0), 6, 6)
    by_points = region_map(*args, families=("paper", "gf6"), blocks=False)
    searches_points = calls["search"]
    calls["search"] = 0
    by_blocks = region_map(*args, families=("paper", "gf6"), blocks=True)
    assert set(by_points.counts()) == {"not certified", "proven (gf6)"}
    assert by_blocks.verdicts == by_points.verdicts and by_blocks.verdict_family == by_points.verdict_family
    assert calls["search"] < searches_points, (calls["search"], searches_points)

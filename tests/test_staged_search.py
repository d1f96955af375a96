"""The staged search of the map's first search at a point (``search(..., staged=True)``,
exo_verify/lyapunov/search/exchange.py; ``point_verdict.FAST_SEARCH``).

* where the family cannot certify the point, the staged search ends "family infeasible" as the
  full search does, without one IPOPT refinement, and an independent LP on its working set has no
  margin either;
* where the family certifies the point, it ends "converged" only after a round with the IPOPT
  refinement found nothing to add, and its coefficients are proven by the interval proof;
* ``EXO_VERIFY_UNSTAGED_MAP=1`` (the benchmark's baseline) gives the map the default search;
* the default search is unchanged (the certificate and proof fixtures of the other tests pin it).
"""

import numpy as np
import pytest
from search_checks import assert_proven

import exo_verify.lyapunov.search.exchange as exchange
from exo_verify.lyapunov.search.family import evaluate_rates, prepare_family
from exo_verify.lyapunov.search.infeasibility import no_margin
from exo_verify.synthesis.point_verdict import FAST_SEARCH, MAP_PROOF_SPLIT, point_strategy

INFEASIBLE = {"k1": 1.7208, "k2": 5.5012, "k3": 2.0}   # gf6 has no certificate here (4 rounds)
FEASIBLE = {"k1": 13.004, "k2": 5.501, "k3": 2.0}      # gf6 proves this point (3 rounds)


def _run(gains, monkeypatch, **options):
    calls = []
    real = exchange.local_worst

    def counted(fam, k, delta, w, starts, kind):
        calls.append(len(starts))
        return real(fam, k, delta, w, starts, kind)

    monkeypatch.setattr(exchange, "local_worst", counted)
    fam = prepare_family("dic", "gf6", gains)
    res = exchange.search(fam, [gains["k1"], gains["k2"], gains["k3"]], 1.0, **options)
    return fam, res, calls


def test_the_map_searches_in_stages_unless_the_baseline_is_asked(monkeypatch):
    """The point strategy is chosen by name; the environment variable only sets the default name."""
    from exo_verify.defaults import PROOF_SPLIT
    from exo_verify.errors import InputError

    assert FAST_SEARCH == {"staged": True, "lp": "highs", "refine": "stencil", "stage_grid_n": 18}
    monkeypatch.delenv("EXO_VERIFY_UNSTAGED_MAP", raising=False)
    staged = point_strategy()
    assert (staged.name, staged.search_options(), staged.split, staged.certifier) == ("staged", FAST_SEARCH,
                                                                                      MAP_PROOF_SPLIT, "map")
    base = point_strategy("unstaged")
    assert (base.search_options(), base.split, base.certifier) == ({}, PROOF_SPLIT, "verify_joint")
    monkeypatch.setenv("EXO_VERIFY_UNSTAGED_MAP", "1")
    assert point_strategy().name == "unstaged" and point_strategy("staged") is staged
    with pytest.raises(InputError, match="unknown point strategy 'fast'; choose from staged, unstaged"):
        point_strategy("fast")


def test_staged_search_ends_infeasible_without_refinement(monkeypatch):
    _, full, full_calls = _run(INFEASIBLE, monkeypatch)
    fam, res, calls = _run(INFEASIBLE, monkeypatch, staged=True)
    assert full.lp_infeasible and full_calls, "the full search refines before it ends"
    assert res.lp_infeasible and not res.feasible and calls == []
    k = [INFEASIBLE["k1"], INFEASIBLE["k2"], INFEASIBLE["k3"]]
    assert no_margin(fam, evaluate_rates(fam, res.working, k), 1.0)


def test_staged_search_converges_only_after_a_refined_round(monkeypatch):
    fam, res, calls = _run(FEASIBLE, monkeypatch, staged=True)
    assert res.feasible and res.reason == "exchange loop converged"
    assert calls, "the last round ran the IPOPT refinement"
    _, full, _ = _run(FEASIBLE, monkeypatch)
    assert full.feasible
    assert_proven("dic", "gf6", FEASIBLE, fam, res)
    assert np.isfinite(res.worst_v) and res.worst_v > 0 and res.worst_vdot < 0


def test_a_search_that_does_not_converge_leaves_the_point_to_verify_joint(monkeypatch):
    """Only an LP without margin skips the family; a search that ran out of rounds is no evidence."""
    import importlib

    import exo_verify.lyapunov as lyapunov
    from exo_verify.lyapunov.search.exchange import SearchResult

    rm = importlib.import_module("exo_verify.synthesis.point_verdict")
    fam = prepare_family("dic", "gf6", FEASIBLE)
    for infeasible, expected in ((False, "open"), (True, "infeasible")):
        res = SearchResult(False, 1e-3 if not infeasible else 0.0, np.zeros(len(fam.terms)), 15, 900,
                           "exchange loop did not converge in 15 rounds" if not infeasible else "family infeasible",
                           working=np.zeros((0, 3)), lp_infeasible=infeasible)
        monkeypatch.setattr(lyapunov, "search_coefficients", lambda *a, _found=(fam, res), **k: _found)
        assert rm._fast_proof("dic", FEASIBLE, 1.0, "gf6")[0] == expected


def test_a_coarse_first_stage_ends_on_the_fine_grid(monkeypatch):
    """With ``stage_grid_n`` the rounds without refinement see the coarse grid only, and the round
    that converges (with the refinement) sees the fine grid: the same final test.  An infeasible
    ending rests on its LP alone, checked independently."""
    sizes = []
    real = exchange._violators

    def seen(fam, k, delta, P, rows, t, w, most, starts, refiner=None):
        sizes.append((P.shape[0], starts))
        return real(fam, k, delta, P, rows, t, w, most, starts, refiner)

    monkeypatch.setattr(exchange, "_violators", seen)
    options = dict(staged=True, stage_grid_n=18)
    fam, res, _ = _run(FEASIBLE, monkeypatch, **options)
    fine = exchange.cube_grid("dic", 36, shift=0.0).shape[0] + 3000
    coarse = exchange.cube_grid("dic", 18, shift=0.0).shape[0] + 3000
    assert res.feasible and sizes[-1] == (fine, 8)
    assert all(n == coarse for n, starts in sizes if starts == 0) and any(starts == 0 for _, starts in sizes)
    assert_proven("dic", "gf6", FEASIBLE, fam, res)
    sizes.clear()
    fam, res, calls = _run(INFEASIBLE, monkeypatch, **options)
    assert res.lp_infeasible and calls == [] and all(n == coarse for n, _ in sizes)
    k = [INFEASIBLE["k1"], INFEASIBLE["k2"], INFEASIBLE["k3"]]
    assert no_margin(fam, evaluate_rates(fam, res.working, k), 1.0)

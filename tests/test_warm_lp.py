"""The search's LP re-solved from its last basis (exo_verify/lyapunov/search/warm_lp.py).

* on a working set that grows round by round (the exchange loop's pattern), its optimal margin is
  the margin Clarabel finds from scratch on the same rows (an independent solver, an interior-point
  method), to 1e-8, and zero margins are zero for both (the search's infeasible test agrees);
* the returned coefficients really reach the returned margin on the rows;
* rows that are not the model's rows plus new ones (a rescaled family) make it build a new model;
* for 3-STA too (a basis with singular constraints, so the box is on basis @ v);
* a family whose LP rescales its columns (gf7, gf8) keeps its model while the scales change, with
  Clarabel's margin and each round's own box; its search's certificate is proven;
* in a search: the same ending as the Clarabel LP at a point gf6 cannot certify, and a proven
  certificate at a point it can.
"""

import numpy as np
import pytest
from search_checks import assert_proven

from exo_verify.lyapunov.search.exchange import T_INFEASIBLE, search
from exo_verify.lyapunov.search.family import evaluate_rates, prepare_family
from exo_verify.lyapunov.search.lp import NORMALISED_FAMILIES, achieved_margin, column_scales, solve_lp
from exo_verify.lyapunov.search.sampling import cube_grid, random_face_points
from exo_verify.lyapunov.search.warm_lp import WarmLP

INFEASIBLE = {"k1": 1.7208, "k2": 5.5012, "k3": 2.0}   # gf6 has no certificate here
FEASIBLE = {"k1": 13.004, "k2": 5.501, "k3": 2.0}      # gf6 proves this point
SYNTHESIS = {"k1": 2.5, "k2": 3.75, "k3": 1.5}         # a synthesis candidate only gf7 and gf8 prove


def _grown(controller, family, gains, rounds=5, per_round=120, seed=3):
    fam = prepare_family(controller, family, gains)
    k = [gains["k1"], gains["k2"], gains["k3"]]
    rng = np.random.default_rng(seed)
    X = cube_grid(controller, 6)
    sets = [X]
    for _ in range(rounds):
        X = np.vstack([X, random_face_points(controller, per_round, rng)])
        sets.append(X)
    return fam, k, sets


@pytest.mark.parametrize("controller,family,gains", [
    ("dic", "gf6", FEASIBLE), ("dic", "gf6", INFEASIBLE), ("dic", "gf4", FEASIBLE),
    ("3sta", "gf6", {"k1": 6.0, "k2": 4.0, "k3": 2.0}),
    ("dic", "gf8", FEASIBLE), ("dic", "gf7", FEASIBLE), ("dic", "gf8", SYNTHESIS)])
def test_warm_margin_is_clarabels_margin_on_a_growing_working_set(controller, family, gains):
    fam, k, sets = _grown(controller, family, gains)
    warm = WarmLP(fam, 1.0)
    for X in sets:
        rows = evaluate_rates(fam, X, k)
        t, w, y = warm.solve(rows)
        t_ref, _, _ = solve_lp(fam, rows, 1.0)
        assert (t > T_INFEASIBLE) == (t_ref > T_INFEASIBLE)
        assert abs(t - t_ref) <= 1e-8 * max(1.0, abs(t_ref))
        assert np.allclose(w, fam.basis @ y)
        TB, DB, GB = (r @ fam.basis for r in rows)
        assert achieved_margin(TB, DB, GB, 1.0, y) >= t - 1e-8
        if family in NORMALISED_FAMILIES:
            # this round's box: each term's largest |V| on the working set at most 1 (lp.column_scales),
            # though the scales changed every round and the model was kept
            assert np.max(np.abs(column_scales(TB, DB) * y)) <= 1 + 1e-8
        else:
            assert np.max(np.abs(w)) <= 1 + 1e-8          # the box on w = basis @ y
    assert warm.rebuilds == 1, "every later round added rows to the first model"


def test_changed_rows_build_a_new_model():
    fam, k, sets = _grown("dic", "gf6", FEASIBLE, rounds=1)
    warm = WarmLP(fam, 1.0)
    warm.solve(evaluate_rates(fam, sets[1], k))
    fam.scale = fam.scale * np.array([1.3, 1.0, 0.8])      # as the search's rebalancing does
    rows = evaluate_rates(fam, sets[1], k)
    t, _, _ = warm.solve(rows)
    assert warm.rebuilds == 2
    assert abs(t - solve_lp(fam, rows, 1.0)[0]) <= 1e-8


def test_a_gf8_search_with_the_warm_lp_is_proven():
    from exo_verify.synthesis.point_verdict import FAST_SEARCH

    fam = prepare_family("dic", "gf8", SYNTHESIS)
    res = search(fam, [SYNTHESIS["k1"], SYNTHESIS["k2"], SYNTHESIS["k3"]], 1.0, **FAST_SEARCH)
    assert_proven("dic", "gf8", SYNTHESIS, fam, res)


def test_search_with_the_warm_lp_ends_as_with_clarabel():
    def run(gains, lp):
        fam = prepare_family("dic", "gf6", gains)
        return fam, search(fam, [gains["k1"], gains["k2"], gains["k3"]], 1.0, staged=True, lp=lp)

    _, a = run(INFEASIBLE, "highs")
    _, b = run(INFEASIBLE, "clarabel")
    assert a.lp_infeasible and b.lp_infeasible
    fam, res = run(FEASIBLE, "highs")
    assert_proven("dic", "gf6", FEASIBLE, fam, res)
    with pytest.raises(ValueError, match="lp must be"):
        search(fam, [1.0, 1.0, 2.0], 1.0, lp="simplex")


def test_an_infeasible_ending_carries_the_basic_support_of_its_last_lp():
    from exo_verify.lyapunov.search.infeasibility import infeasible_points, no_margin

    fam = prepare_family("dic", "gf6", INFEASIBLE)
    k = [INFEASIBLE["k1"], INFEASIBLE["k2"], INFEASIBLE["k3"]]
    res = search(fam, k, 1.0, staged=True, lp="highs")
    assert res.lp_infeasible and res.support is not None and res.support.shape == (res.working.shape[0],)
    n = int(res.support.sum())
    assert 1 <= n <= fam.basis.shape[1] + 1, n
    rows = evaluate_rates(fam, res.working[res.support], k)
    assert no_margin(fam, rows, 1.0)             # Clarabel: no margin on those few states alone
    S = infeasible_points(fam, k, 1.0, res.working, checked=True, support=res.support)
    assert S is not None and np.allclose(S, res.working[res.support] * fam.scale)
    clarabel = search(prepare_family("dic", "gf6", INFEASIBLE), k, 1.0, staged=True)
    assert clarabel.lp_infeasible and clarabel.support is None


def test_a_failed_highs_solve_falls_back_to_clarabels_lp(monkeypatch):
    fam, k, sets = _grown("dic", "gf6", FEASIBLE, rounds=1)
    warm = WarmLP(fam, 1.0)
    monkeypatch.setattr(WarmLP, "_add_and_run", lambda self, scaled, n_old, P: None)   # not optimal
    rows = evaluate_rates(fam, sets[1], k)
    t, w, y = warm.solve(rows)
    t_ref, w_ref, y_ref = solve_lp(fam, rows, 1.0)
    assert t == t_ref and np.array_equal(w, w_ref) and np.array_equal(y, y_ref)
    assert warm.highs is None and warm.support() is None, "the next round starts a new model"


def test_a_cycling_simplex_stops_at_its_iteration_budget_and_the_round_goes_to_clarabel():
    """On this gf8 LP (a synthesis grid candidate) HiGHS' dual simplex, warm-started, cycled without
    end; with its budget of iterations the round goes to Clarabel, and the search ends infeasible,
    which Clarabel confirms on the final working set."""
    from exo_verify.lyapunov.search.infeasibility import no_margin
    from exo_verify.lyapunov.search.warm_lp import HIGHS_OPTIONS
    from exo_verify.synthesis.point_verdict import FAST_SEARCH

    assert HIGHS_OPTIONS["simplex_iteration_limit"] <= 10_000
    gains = {"k1": 2.0, "k2": 6.0, "k3": 4.0}
    fam = prepare_family("dic", "gf8", gains)
    k = [gains["k1"], gains["k2"], gains["k3"]]
    res = search(fam, k, 1.0, **FAST_SEARCH)
    assert res.lp_infeasible
    assert no_margin(fam, evaluate_rates(fam, res.working, k), 1.0)

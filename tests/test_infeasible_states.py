"""States on which a family has no certificate, reused at neighbouring gains
(exo_verify/lyapunov/search/infeasibility.py, the map's refuters in synthesis/point_verdict.py).

* a failed search's states are few (at most n_free + 1) and the LP on them alone has no margin;
* soundness against an independent computation: on states where a proven certificate has V > 0
  and worst-case V-dot < 0 (evaluated directly), the test never says "no certificate";
* DIC never has singular V-dot monomials: the exact V-dot at random rational gains is the affine
  combination of the four V-dots the shortcut uses (exact), and 3-STA is not covered;
* a map point given a neighbour's states keeps its verdict and family.
"""

from fractions import Fraction as Fr

import numpy as np
import pytest

from exo_verify.lyapunov import (
    candidates,
    family_infeasible_on,
    infeasible_states,
    prove_certificate,
    search_coefficients,
)
from exo_verify.lyapunov.search.constraints import never_singular
from exo_verify.lyapunov.search.family import evaluate_rates, margins, prepare_family
from exo_verify.lyapunov.search.infeasibility import no_margin
from exo_verify.lyapunov.vdot import term_vdots
from exo_verify.synthesis.point_verdict import map_job

NC = {"k1": 0.7837160139451262, "k2": 3.331511044689649, "k3": 2.0}       # not certified by gf6
PROVEN = {"k1": 10.5, "k2": 8.0, "k3": 2.0}                                 # proven by gf6


def test_a_failed_search_leaves_few_states_that_carry_it():
    fam, res = search_coefficients("dic", "gf6", NC, 1.0)
    assert not res.feasible and res.lp_infeasible
    S = infeasible_states("dic", NC, 1.0, fam, res)
    assert S is not None and 0 < S.shape[0] <= fam.basis.shape[1] + 1 < res.working.shape[0]
    infeasible, again = family_infeasible_on("dic", "gf6", NC, 1.0, S)
    assert infeasible and again.shape[0] <= S.shape[0]


def test_both_ways_to_the_basic_support_give_states_without_margin(monkeypatch):
    """highspy's dual simplex (the default for paper..gf6) and scipy's (normalised families) each
    return a mask whose LP alone has no margin, of at most n_free + 1 points per vertex."""
    from exo_verify.lyapunov.search import infeasibility

    fam, res = search_coefficients("dic", "gf6", NC, 1.0)
    k = [NC["k1"], NC["k2"], NC["k3"]]
    rows = evaluate_rates(fam, res.working, k)
    masks = [infeasibility.basic_support(fam, res.working, rows, 1.0)]
    monkeypatch.setattr(infeasibility, "NORMALISED_FAMILIES", (fam.name,))
    masks.append(infeasibility.basic_support(fam, res.working, rows, 1.0))
    for mask in masks:
        assert mask is not None and 0 < mask.sum() <= fam.basis.shape[1] + 1
        assert no_margin(fam, tuple(r[mask] for r in rows), 1.0)


def test_states_where_a_proven_certificate_holds_never_refute_it():
    fam_p, res_p = search_coefficients("dic", "gf6", PROVEN, 1.0)
    assert res_p.feasible
    k = [PROVEN["k1"], PROVEN["k2"], PROVEN["k3"]]
    X = np.random.default_rng(3).uniform(-1, 1, (400, 3))
    X[:, 0] = np.abs(X[:, 0])
    V, W = margins(fam_p, X, k, 1.0, res_p.w)            # the found coefficients, evaluated directly
    good = X[(V > 0) & (W < 0)][:40] * fam_p.scale
    assert good.shape[0] >= 10
    assert not family_infeasible_on("dic", "gf6", PROVEN, 1.0, good)[0]
    fam_n, res_n = search_coefficients("dic", "gf6", NC, 1.0)   # and the failing point's states do refute it
    assert family_infeasible_on("dic", "gf6", NC, 1.0, infeasible_states("dic", NC, 1.0, fam_n, res_n))[0]


def test_dic_vdots_are_the_affine_combination_the_shortcut_uses():
    terms = candidates.family_terms("dic", "gf6")
    assert never_singular("dic", terms) and not never_singular("3sta", candidates.family_terms("3sta", "gf4"))
    units = [term_vdots("dic", terms, dict(zip(("k1", "k2", "k3"), u)))
             for u in ((0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1))]
    k = (Fr(7, 3), Fr(-5, 11), Fr(13, 4))
    direct = term_vdots("dic", terms, {"k1": float(k[0]), "k2": float(k[1]), "k3": float(k[2])})
    kf = [Fr(float(v)) for v in k]
    for i, p in enumerate(direct):
        keys = set(p.terms) | {key for u in units for key in u[i].terms}
        for key in keys:
            c = [u[i].terms.get(key, Fr(0)) for u in units]
            assert p.terms.get(key, Fr(0)) == c[0] + sum(kj * (cj - c[0]) for kj, cj in zip(kf, c[1:]))
    fam = prepare_family("3sta", "gf4", {"k1": 3.0, "k2": 2.0, "k3": 1.5})
    assert fam.basis.shape[1] < len(fam.terms)          # 3-STA keeps its exact singular constraints


@pytest.mark.parametrize("gains,verdict", [(NC, "not certified"), (PROVEN, "proven")])
def test_a_map_point_with_a_neighbours_states_keeps_its_verdict(gains, verdict):
    nb = map_job("dic", NC["k1"] * 1.1, NC["k2"] * 1.1, 2.0, 1.0, ("paper", "gf6"), True, False, None, None, True)
    assert nb["verdict"] == "not certified" and set(nb["infeasible_on"]) == {"paper", "gf6"}
    plain = map_job("dic", gains["k1"], gains["k2"], 2.0, 1.0, ("paper", "gf6"), True, False)
    given = map_job("dic", gains["k1"], gains["k2"], 2.0, 1.0, ("paper", "gf6"), True, False, None,
                    nb["infeasible_on"], True)
    assert plain["verdict"] == given["verdict"] == verdict
    assert plain["family"] == given["family"]
    assert "paper" in given["infeasible_on"]
    proof, _ = prove_certificate("dic", gains, 1.0, given["terms"], given["coefficients"]) if verdict == "proven" \
        else (None, None)
    assert verdict != "proven" or proof.proven


def test_the_sample_precheck_answers_as_the_whole_grid_does():
    """violated_at_samples (every 8th grid point first, then the rest) gives the answer of one pass
    over the whole grid, at the certificate's own gains (no violation) and at others."""
    from exo_verify.lyapunov import exact_coefficients, violated_at_samples
    from exo_verify.lyapunov.certify import SAMPLE_STEPS
    from exo_verify.lyapunov.search.sampling import cube_grid

    def whole_grid(g):          # one pass over every point, written out here
        fam = prepare_family("dic", "gf6", g, fam_n.terms)
        T, Td, G = evaluate_rates(fam, cube_grid("dic", SAMPLE_STEPS), [g["k1"], g["k2"], g["k3"]])
        V, W, aw = T @ w, Td @ w + np.abs(G @ w), np.abs(w)
        return bool(np.any(V < -1e-9 * (np.abs(T) @ aw)) or np.any(W > 1e-9 * (np.abs(Td) @ aw + np.abs(G) @ aw)))

    fam_n, res = search_coefficients("dic", "gf6", PROVEN, 1.0)
    coeffs, _, _ = exact_coefficients("dic", "gf6", fam_n.terms, PROVEN, 1.0, fam_n, res.w)
    w = np.array([float(c) for c in coeffs])
    answers = []
    for f1, f2 in ((1.0, 1.0), (1.1, 1.0), (0.8, 1.25), (0.4, 1.0), (0.2, 2.0), (3.0, 0.5)):
        g = dict(PROVEN, k1=PROVEN["k1"] * f1, k2=PROVEN["k2"] * f2)
        whole = whole_grid(g)
        assert violated_at_samples("dic", "gf6", g, 1.0, fam_n.terms, coeffs) == whole
        answers.append(whole)
    assert answers[0] is False and any(answers)

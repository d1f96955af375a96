"""The batched stencil refinement of the map's search (exo_verify/lyapunov/search/stencil.py).

* on a closed form (one term whose V is a quadratic bowl on each face) it lands on the bowl's
  minimum, to the stencil's final step, and respects the face's bounds (the switching coordinate
  >= 0, the negative switching face dropped);
* on a real family it never makes a state worse, and its worst V is within 1e-6 (relative) of
  what IPOPT finds from the same starts or below it;
* in a search it ends as the IPOPT refinement does at a point gf6 cannot certify, and at a point
  it can, with a proven certificate.
"""

import casadi as ca
import numpy as np
import pytest
from search_checks import assert_proven

from exo_verify.lyapunov.search.exchange import local_worst, search
from exo_verify.lyapunov.search.family import Family, evaluate_rates, prepare_family
from exo_verify.lyapunov.search.stencil import stencil_worst

INFEASIBLE = {"k1": 1.7208, "k2": 5.5012, "k3": 2.0}
FEASIBLE = {"k1": 13.004, "k2": 5.501, "k3": 2.0}


def _bowl_family(centre):
    """DIC-shaped family of one term: V = |x - centre|^2, Tdot = G = 0."""
    x, k, s = ca.SX.sym("x", 3), ca.SX.sym("k", 3), ca.SX.sym("s")
    c = ca.DM(centre)
    T = ca.sumsqr(x - c)
    f = ca.Function("bowl", [x, k, s], [T, ca.SX(0), ca.SX(0)], ["x", "k", "s"], ["T", "Tdot", "G"])
    return Family("dic", "bowl", ["bowl"], np.eye(1), [[1]], [], f, np.ones(3))


def test_the_stencil_finds_a_bowls_minimum_on_each_face():
    fam = _bowl_family([0.9, 0.3, -0.45])
    starts = np.array([[0.95, -0.8, 0.9], [0.2, 1.0, -0.1], [0.1, 0.2, -1.0], [-1.0, 0.5, 0.5]])
    X = stencil_worst(fam, [1.0, 1.0, 1.0], 1.0, np.ones(1), starts, "V")
    assert X.shape == (3, 3), "the start on the negative switching face (x1 = -1) is dropped"
    want = np.array([[1.0, 0.3, -0.45], [0.9, 1.0, -0.45], [0.9, 0.3, -1.0]])
    assert np.max(np.abs(X - want)) <= 1.0 / 4096
    fam = _bowl_family([-0.7, 0.3, 0.2])               # minimum beyond the bound x1 >= 0 on face x2 = 1
    X = stencil_worst(fam, [1.0, 1.0, 1.0], 1.0, np.ones(1), np.array([[0.5, 0.99, 0.0]]), "V")
    assert X[0, 0] == 0.0 and X[0, 1] == 1.0 and abs(X[0, 2] - 0.2) <= 1.0 / 4096


def _objective(fam, X, k, w, kind):
    """What the refinement minimises: V, or minus w.Tdot -+ Delta w.G (Delta = 1)."""
    T, Td, G = evaluate_rates(fam, X, k)
    return T @ w if kind == "V" else -(Td @ w + (1.0 if kind == "W+" else -1.0) * (G @ w))


@pytest.mark.parametrize("kind", ["V", "W+", "W-"])
def test_the_stencil_never_worsens_a_state_and_matches_ipopt(kind):
    fam = prepare_family("dic", "gf6", FEASIBLE)
    k = [FEASIBLE["k1"], FEASIBLE["k2"], FEASIBLE["k3"]]
    res = search(fam, k, 1.0, max_rounds=2, local_starts=0)
    rng = np.random.default_rng(5)
    starts = rng.uniform(-1, 1, (12, 3))
    starts[np.arange(12), rng.integers(0, 3, 12)] = 1.0
    starts[:, 0] = np.abs(starts[:, 0])                    # none on the negative switching face
    X = stencil_worst(fam, k, 1.0, res.w, starts, kind)
    ref = local_worst(fam, k, 1.0, res.w, starts, kind)
    assert X.shape == starts.shape
    on_face = starts.copy()
    on_face[np.arange(12), np.argmax(np.abs(starts), axis=1)] = 1.0
    f0, f1, f2 = (_objective(fam, Y, k, res.w, kind) for Y in (on_face, X, ref))
    size = np.max(np.abs(f0))
    assert np.all(f1 <= f0 + 1e-12 * size), "a refined state is never worse than its start"
    assert f1.min() <= f2.min() + 1e-6 * size, (f1.min(), f2.min())


def test_a_search_with_the_stencil_ends_as_with_ipopt():
    def run(gains, refine):
        fam = prepare_family("dic", "gf6", gains)
        return fam, search(fam, [gains["k1"], gains["k2"], gains["k3"]], 1.0, staged=True, lp="highs",
                           refine=refine)

    assert run(INFEASIBLE, "stencil")[1].lp_infeasible and run(INFEASIBLE, "ipopt")[1].lp_infeasible
    fam, res = run(FEASIBLE, "stencil")
    assert_proven("dic", "gf6", FEASIBLE, fam, res)
    with pytest.raises(ValueError, match="refine must be"):
        search(fam, [1.0, 1.0, 2.0], 1.0, refine="newton")

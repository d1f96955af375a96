"""Known-bad sets are never certified; certified coefficients survive an independent re-check."""

from fractions import Fraction as Fr

import numpy as np
import pytest

from exo_verify.lyapunov import candidates, exact_coefficients, search_coefficients, verify_joint
from exo_verify.lyapunov.search import dense_check
from exo_verify.lyapunov.search.constraints import satisfied, singular_constraints

QUICK = dict(use_proof=False, bisect=False, paper=False)


@pytest.mark.parametrize("k3", [0.6, 1.0])
def test_dic_k3_not_above_delta_never_certified(k3):
    rep = verify_joint("dic", {"k1": 37.3, "k2": 16.2, "k3": k3}, 1.0, **QUICK)
    assert rep.verdict == "refuted" and not rep.certified and not rep.necessary_ok


@pytest.mark.parametrize("fam", ["gf4", "gf6"])
def test_search_alone_does_not_certify_k3_below_delta(fam):
    """Without the necessary-condition shortcut the search + re-check still refuses: either the LP
    finds no coefficients, or the coefficients it finds fail the dense re-check."""
    g = {"k1": 37.3, "k2": 16.2, "k3": 0.9}
    fam_n, res = search_coefficients("dic", fam, g, 1.0)
    passed = False
    if res.feasible:
        coeffs, fam_o, _ = exact_coefficients("dic", fam, fam_n.terms, g, 1.0, fam_n, res.w)
        passed = dense_check(fam_o, [g["k1"], g["k2"], g["k3"]], 1.0, np.array([float(c) for c in coeffs])).passed
    assert not passed


def test_diverging_set_is_refuted_not_certified():
    """Small gains with k3 slightly above Delta diverge under an adversarial d f/dt; at
    Delta = 2 with the gains scaled by the exact law the same happens (state scaled by 2)."""
    for g, delta in (({"k1": 1.0, "k2": 1.0, "k3": 1.1}, 1.0),
                     ({"k1": 2 ** (2 / 3), "k2": 2 ** 0.5, "k3": 2.2}, 2.0)):
        rep = verify_joint("dic", g, delta, family="gf6", **QUICK)
        assert rep.verdict == "refuted" and "a divergent cycle" in rep.refutation and not rep.certified


def _recheck_independently(rep, n=60000, seed=2024):
    """V > 0 and worst-case V-dot < 0 by the CasADi V / V-dot builders (not the LP's rates
    path), at points sampled in e on the homogeneous sphere, for the reported exact rationals."""
    terms, w = rep.terms, np.array([float(c) for c in rep.coefficients])
    Vf = candidates.lyapunov_function(rep.controller, terms).map(n)
    Df = candidates.vdot_function(rep.controller, terms).map(n)
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(3, n))
    x /= np.max(np.abs(x), axis=0)
    x[0, : n // 3] *= 1e-3 * rng.random(n // 3)             # close to the e1 = 0 surface
    z = np.vstack([np.sign(x[0]) * np.abs(x[0]) ** 3, np.sign(x[1]) * x[1] ** 2, x[2]])
    z = z * np.array([[rep.delta], [rep.delta], [rep.delta]])
    k = np.tile([[rep.gains["k1"]], [rep.gains["k2"]], [rep.gains["k3"]]], (1, n))
    s = np.sign(z[0] if rep.controller == "dic" else z[1])
    V = np.array(Vf(z, np.tile(w[:, None], (1, n)))).ravel()
    Wp = np.array(Df(z, np.tile(w[:, None], (1, n)), k, s, rep.delta)).ravel()
    Wm = np.array(Df(z, np.tile(w[:, None], (1, n)), k, s, -rep.delta)).ravel()
    return V.min(), max(Wp.max(), Wm.max())


@pytest.mark.parametrize("controller,gains,family", [
    ("dic", {"k1": 37.3, "k2": 16.2, "k3": 28.2}, "gf5"),
    ("3sta", {"k1": 20.1, "k2": 5.5, "k3": 5.2}, "gf5")])
def test_reported_coefficients_recheck_on_unseen_points(controller, gains, family):
    rep = verify_joint(controller, gains, 1.0, family=family, **QUICK)
    assert rep.verdict == "numerically verified", rep.rests_on
    assert all(isinstance(c, Fr) for c in rep.coefficients)
    vmin, wmax = _recheck_independently(rep)
    assert vmin > 0 and wmax < 0
    if controller == "3sta":   # singular monomials vanish exactly for the reported rationals
        rows, _ = singular_constraints(controller, rep.terms, {k: Fr(v) for k, v in gains.items()})
        assert rows and satisfied(rows, rep.coefficients)


def test_numeric_verdict_says_not_a_proof():
    rep = verify_joint("dic", {"k1": 37.3, "k2": 16.2, "k3": 28.2}, 1.0, family="gf5", **QUICK)
    assert "NOT a proof" in rep.rests_on


def test_without_the_proof_the_verdict_stops_at_numeric():
    rep = verify_joint("dic", {"k1": 37.3, "k2": 16.2, "k3": 28.2}, 1.0, family="gf5",
                       use_proof=False, bisect=False, paper=False)
    assert rep.verdict == "numerically verified" and rep.proof is None and "not requested" in rep.proof_note


def test_a_proof_that_cannot_run_is_stated_never_proven(monkeypatch):
    import exo_verify.lyapunov.certify as certify

    def broken(*args, **kw):
        raise RuntimeError("simulated failure")

    monkeypatch.setattr(certify, "prove", broken)
    rep = verify_joint("dic", {"k1": 37.3, "k2": 16.2, "k3": 28.2}, 1.0, family="gf5", bisect=False, paper=False)
    assert rep.verdict == "numerically verified" and "failed to run" in rep.proof_note

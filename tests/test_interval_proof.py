"""The interval proof: a valid certificate is proven, tampered ones are not, bounds are right.

The valid DIC certificate (tests/fixtures/dic_gf6_certificate.json: gains (3, 3, 1.5), delta 1,
15 C^1 generalized-form terms of degree 6, integer coefficients) was found by the sampled LP and
exchange loop of tests/fixtures/find_proof_coefficients.py; what makes it valid is the proof
re-run here, not the search.
"""

from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest
from test_interval_field import casadi_functions

from exo_verify.errors import InputError
from exo_verify.lyapunov.certificate import read_certificate
from exo_verify.lyapunov.closed_loop import SWITCHING_INDEX
from exo_verify.lyapunov.proof import ProofBudget, enclose_boxes, prove
from exo_verify.lyapunov.terms import Term

FIXTURE = Path(__file__).parent / "fixtures" / "dic_gf6_certificate.json"
A, S = "abs", "sgn"


@pytest.fixture(scope="module")
def cert():
    return read_certificate(FIXTURE)[0]


@pytest.fixture(scope="module")
def valid_result(cert):
    return prove(cert["controller"], cert["gains"], cert["delta"], cert["terms"], cert["coefficients"])


def _prove(cert, **change):
    args = dict(controller=cert["controller"], gains=cert["gains"], delta=cert["delta"],
                terms=cert["terms"], coeffs=cert["coefficients"])
    args.update(change)
    return prove(args["controller"], args["gains"], args["delta"], args["terms"], args["coeffs"])


def _assert_fails_with_box(res):
    assert not res.proven
    assert res.margin <= 0
    assert res.failing_box is not None and len(res.failing_box) == 3
    assert all(lo <= hi for lo, hi in res.failing_box)


def test_valid_certificate_is_proven(valid_result):
    res = valid_result
    assert res.proven, res.reason
    assert res.v_min > 0 and res.vdot_max < 0
    assert res.margin == min(res.v_min, -res.vdot_max) > 0
    assert res.n_boxes > 12 and res.failing_box is None
    assert res.reason.startswith("proven by interval branch and bound")


def test_a_proof_without_its_tree_is_the_same_proof(cert, valid_result):
    bare = prove(cert["controller"], cert["gains"], cert["delta"], cert["terms"], cert["coefficients"], record=False)
    assert bare.proven and bare.tree is None and valid_result.tree is not None
    assert (bare.n_boxes, bare.v_min, bare.vdot_max) == (valid_result.n_boxes, valid_result.v_min,
                                                         valid_result.vdot_max)


def test_homogeneity_scaling_law_keeps_the_proof(cert):
    """(k1, k2, k3, delta) -> (L^(2/3) k1, L^(1/2) k2, L k3, L delta), V(e) -> V(e / L); L = 64 keeps
    everything exact (16, 8, 64) and the prover must agree."""
    L = F(64)
    g = cert["gains"]
    gains = {"k1": g["k1"] * 16, "k2": g["k2"] * 8, "k3": g["k3"] * 64}
    coeffs = [c / L ** sum(t.powers) for t, c in zip(cert["terms"], cert["coefficients"])]
    res = prove("dic", gains, cert["delta"] * 64, cert["terms"], coeffs)
    assert res.proven, res.reason


def test_coefficient_changed_by_one_percent_fails(cert):
    coeffs = list(cert["coefficients"])
    coeffs[0] = coeffs[0] * F(101, 100)
    res = _prove(cert, coeffs=coeffs)
    _assert_fails_with_box(res)
    assert "candidate fails" in res.reason


def test_delta_raised_fails(cert):
    # 1 % above the recorded delta is beyond what these coefficients can carry ...
    _assert_fails_with_box(_prove(cert, delta=cert["delta"] * 1.01))
    # ... and delta = k3 is above the largest certifiable value of any family (k3 > delta is necessary)
    _assert_fails_with_box(_prove(cert, delta=cert["gains"]["k3"]))


def test_k3_lowered_below_delta_fails(cert):
    gains = dict(cert["gains"], k3=0.99 * cert["delta"])
    _assert_fails_with_box(_prove(cert, gains=gains))


@pytest.mark.parametrize("drop", [0, 8, 14])
def test_term_removed_fails(cert, drop):
    terms = cert["terms"][:drop] + cert["terms"][drop + 1:]
    coeffs = cert["coefficients"][:drop] + cert["coefficients"][drop + 1:]
    _assert_fails_with_box(_prove(cert, terms=terms, coeffs=coeffs))


def test_refutation_box_contains_a_real_violation(cert):
    """Independent check (CasADi + controllers.py): the failing box holds a point with V-dot >= 0."""
    coeffs = list(cert["coefficients"])
    coeffs[3] = coeffs[3] * F(99, 100)
    res = _prove(cert, coeffs=coeffs)
    _assert_fails_with_box(res)
    fV, fW = casadi_functions("dic", cert["terms"], coeffs, cert["gains"])
    box = np.array(res.failing_box)
    x = np.sign(box) * np.abs(box) ** (1 / np.array([3, 2, 1]))[:, None]   # the box in x coordinates
    mid = x.mean(axis=1)
    e = np.sign(mid) * np.abs(mid) ** np.array([3, 2, 1])
    s = np.sign(e[0])
    d = cert["delta"]
    assert max(float(fW(e, s, d)), float(fW(e, s, -d))) >= 0


def test_closed_form_bounds():
    """V = e3^2 for DIC: worst-case V-dot = 2 e3 (-k3 sign(e1)) + 2 delta |e3| is known in closed form:
    on the face e3 = 1 it is 2 (delta - k3) for e1 > 0 and 2 (delta + k3) for e1 < 0, and a box
    touching e1 = 0 must be bounded with both sign values.  V = |e1|^(4/3) + e2^2 + e3^4 has minimum
    exactly 1 on the face |x1| = 1."""
    gains, delta = {"k1": 2.0, "k2": 1.0, "k3": 3.0}, 0.5
    terms = [Term((0, 0, 2), (A, A, A))]
    lo = np.array([[0.25, 0.0, 1.0], [-0.5, -0.25, 1.0], [0.0, 0.5, 1.0]])
    hi = np.array([[0.5, 0.5, 1.0], [-0.25, 0.0, 1.0], [0.25, 1.0, 1.0]])
    vlo, vhi, wlo, whi = enclose_boxes("dic", gains, delta, terms, [1], lo, hi)
    assert np.all(vlo <= 1) and np.all(vhi >= 1)
    np.testing.assert_allclose(np.r_[vlo, vhi], 1.0, rtol=1e-14)     # tight up to outward rounding
    exact = [2 * (delta - 3.0), 2 * (delta + 3.0), 2 * (delta + 3.0)]    # third box touches e1 = 0
    assert np.all(whi >= exact)
    np.testing.assert_allclose(whi, exact, rtol=1e-14)
    assert wlo[0] <= exact[0] <= whi[0] and wlo[1] <= exact[1] <= whi[1]
    res = prove("dic", gains, delta, terms, [1], ProofBudget(max_boxes=100_000))
    assert not res.proven and "candidate fails" in res.reason
    terms = [Term((F(4, 3), 0, 0), (A, A, A)), Term((0, 2, 0), (A, A, A)), Term((0, 0, 4), (A, A, A))]
    lo = np.array([[1.0, 0.0, 0.0], [1.0, 0.5, 0.5]])
    hi = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]])
    vlo, vhi, _, _ = enclose_boxes("dic", gains, delta, terms, [1, 1, 1], lo, hi)
    assert vlo[0] <= 1.0 and vhi[0] >= 3.0 and vlo[0] > 1 - 1e-14
    assert F(vlo[1]) <= 1 + F(1, 16) + F(1, 16) and vhi[1] >= 3.0


def test_structural_failures_are_reported_not_raised():
    gains = {"k1": 2.0, "k2": 1.0, "k3": 3.0}
    mixed = [Term((0, 0, 2), (A, A, A)), Term((0, 0, 4), (A, A, A))]
    res = prove("dic", gains, 1.0, mixed, [1, 1])
    assert not res.proven and "not homogeneous" in res.reason and res.margin <= 0
    jump = [Term((0, 0, 4), (A, A, A)), Term((0, 1, 2), (S, A, A))]        # sgn(e1) * |e2| |e3|^2
    res = prove("dic", gains, 1.0, jump, [1, 1])
    assert not res.proven and "discontinuous" in res.reason
    odd_power = [Term((F(1, 2), 0, F(5, 2)), (A, A, A))]                    # |e1|^(1/2): x1^(3/2)
    res = prove("dic", gains, 1.0, odd_power, [1])
    assert not res.proven and ("not a multiple" in res.reason or "singular" in res.reason)


def test_budget_exhausted_is_not_proven(cert):
    res = prove(cert["controller"], cert["gains"], cert["delta"], cert["terms"], cert["coefficients"],
                ProofBudget(max_boxes=2000))
    assert not res.proven and "budget exhausted" in res.reason and res.margin <= 0


@pytest.mark.parametrize("bad", [
    dict(controller="ntsmc"), dict(gains={"k1": 1.0, "k2": 1.0}), dict(gains={"k1": 1.0, "k2": -1.0, "k3": 2.0}),
    dict(delta=0.0), dict(delta=float("nan")), dict(coeffs=[1, 2]), dict(coeffs=["1"]), dict(split="longest"),
])
def test_bad_input_raises_input_error(bad):
    args = dict(controller="dic", gains={"k1": 2.0, "k2": 1.0, "k3": 3.0}, delta=1.0,
                terms=[Term((0, 0, 4), (A, A, A))], coeffs=[1], split="widest")
    args.update(bad)
    with pytest.raises(InputError):
        prove(args["controller"], args["gains"], args["delta"], args["terms"], args["coeffs"], split=args["split"])


STA_FIXTURE = Path(__file__).parent / "fixtures" / "sta_gf5_certificate.json"


@pytest.fixture(scope="module")
def sta_cert():
    return read_certificate(STA_FIXTURE)[0]


def test_valid_sta_certificate_is_proven_with_exact_cancellation(sta_cert):
    c = sta_cert
    res = prove(c["controller"], c["gains"], c["delta"], c["terms"], c["coefficients"])
    assert res.proven, res.reason
    assert "singular monomial(s)" in res.reason and "cancelled exactly" in res.reason


def test_sta_tampering_fails(sta_cert):
    c = sta_cert
    coeffs = list(c["coefficients"])
    k = next(i for i, t in enumerate(c["terms"]) if t.powers[0] == F(2, 3) and coeffs[i] != 0)
    coeffs[k] = coeffs[k] * F(101, 100)          # a coefficient that takes part in the cancellation
    res = _prove(c, coeffs=coeffs)
    assert not res.proven and "not cancelled" in res.reason
    coeffs = list(c["coefficients"])
    k = max(range(len(coeffs)), key=lambda i: abs(coeffs[i]))
    coeffs[k] = coeffs[k] * F(99, 100)
    _assert_fails_with_box(_prove(c, coeffs=coeffs))
    _assert_fails_with_box(_prove(c, gains=dict(c["gains"], k3=0.99 * c["delta"])))
    _assert_fails_with_box(_prove(c, delta=c["delta"] * 1.5))


@pytest.mark.parametrize("which", ["dic", "3sta"])
def test_proven_certificates_pass_an_independent_dense_check(cert, sta_cert, which):
    """CasADi (own V-dot from controllers.py) at 20,000 random cube points: V > 0, worst V-dot < 0."""
    c = cert if which == "dic" else sta_cert
    fV, fW = casadi_functions(which, c["terms"], c["coefficients"], c["gains"])
    rng = np.random.default_rng(5)
    n = 20000
    x = rng.uniform(-1, 1, (n, 3))
    k = rng.integers(0, 3, n)
    x[np.arange(n), k] = np.sign(x[np.arange(n), k])
    e = (np.sign(x) * np.abs(x) ** np.array([3, 2, 1])).T
    s = np.sign(e[SWITCHING_INDEX[which]])[None, :]
    v = np.array(fV.map(n)(e)).ravel()
    d = c["delta"]
    w = np.maximum(np.array(fW.map(n)(e, s, d * np.ones((1, n)))).ravel(),
                   np.array(fW.map(n)(e, s, -d * np.ones((1, n)))).ravel())
    assert v.min() > 0 and w.max() < 0


def test_verify_joint_proves_with_either_split_rule():
    """verify_joint's ``split`` reaches the proof: the same certificate, proven both ways, the smear
    rule on fewer boxes, and a rule it does not know is an InputError."""
    from exo_verify.lyapunov import verify_joint

    gains = {"k1": 28.5, "k2": 20.2, "k3": 25.3}
    kw = dict(bisect=False, paper=False, refute_sim=False)
    widest = verify_joint("dic", gains, 1.0, 3, "gf5", **kw)
    smear = verify_joint("dic", gains, 1.0, 3, "gf5", split="smear", **kw)
    assert widest.verdict == smear.verdict == "proven"
    assert list(widest.coefficients) == list(smear.coefficients)
    assert smear.proof.n_boxes < widest.proof.n_boxes
    with pytest.raises(InputError):
        verify_joint("dic", gains, 1.0, 3, "gf5", split="longest", **kw)

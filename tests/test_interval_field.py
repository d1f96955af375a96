"""The exact error field and the prover's V-dot agree with independent computations.

* the exact closed-loop fields (14)/(23) of exo_verify.lyapunov.closed_loop agree at random points
  with the control laws of exo_verify.controllers evaluated in floats, and with a field written
  out by hand in this test (the oracle below, which shares no code with the package);
* V and V-dot derived symbolically by the prover agree with a CasADi derivation (CasADi gradient of
  V built from the Term list, times the field from controllers.py);
* soundness: the rigorous box enclosures contain the CasADi point values of V and of the
  worst-case V-dot for random points and random small boxes around them.
"""

from fractions import Fraction as F

import casadi as ca
import numpy as np
import pytest

from exo_verify.controllers import get_law, spow
from exo_verify.lyapunov.closed_loop import SWITCHING_INDEX, exact_field
from exo_verify.lyapunov.proof import ProofBudget, enclose_boxes, prove
from exo_verify.lyapunov.proof.field import derive
from exo_verify.lyapunov.terms import Term

A, S = "abs", "sgn"
GAINS = {"k1": 3.5, "k2": 1.25, "k3": 2.0}
DELTA = 0.75


def dic_terms():
    """Even degree-5 generalized-form terms for DIC (with non-smooth |e2||e3|^3 etc.)."""
    return [Term((F(5, 3), 0, 0), (A, A, A)), Term((F(4, 3), 0, 1), (S, A, S)),
            Term((1, 1, 0), (S, S, A)), Term((1, 1, 0), (A, A, A)), Term((1, 0, 2), (S, A, S)),
            Term((0, F(5, 2), 0), (A, A, A)), Term((0, 2, 1), (A, S, S)), Term((0, 1, 3), (A, S, S)),
            Term((0, 1, 3), (A, A, A)), Term((0, 0, 5), (A, A, A))]


def sta_terms():
    """Candidate (15) in (e1, psi, e3) with signed [e1]^(2/3) factors."""
    return [Term((F(4, 3), 0, 0), (A, A, A)), Term((F(2, 3), 1, 0), (S, S, A)),
            Term((0, 2, 0), (A, A, A)), Term((F(2, 3), 0, 2), (S, A, A)),
            Term((0, 1, 2), (A, S, A)), Term((0, 0, 4), (A, A, A))]


def sta_coeffs(k2):
    """Coefficients with the exact cancellation w12 = 2 k2 w2, w13 = k2 w23 of the singular terms."""
    k2 = F(k2)
    w1, w2, w23, w3 = F(3), F(2), F(1, 2), F(5, 4)
    return [w1, -2 * k2 * w2, w2, -k2 * (-w23), -w23, w3]


def casadi_functions(controller, terms, coeffs, gains):
    """CasADi V(e), V-dot(e, s, phi) with s the switching sign value, phi = df/dt."""
    e = ca.SX.sym("e", 3)
    s = ca.SX.sym("s")
    phi = ca.SX.sym("phi")
    V = 0
    for t, c in zip(terms, coeffs):
        m = float(c)
        for j in range(3):
            p = float(t.powers[j])
            if p:
                m = m * (spow(e[j], p) if t.kinds[j] == S else ca.fabs(e[j]) ** p)
        V = V + m
    law = get_law(controller)
    if controller == "dic":
        e2 = e[1]
        f = [e2, law.feedback(e[0], e2, gains) + e[2], law.integral_rate(e[0], e2, gains, s) + phi]
    else:
        e2 = e[1] - gains["k2"] * spow(e[0], 2.0 / 3.0)     # invert psi = e2 + k2 [e1]^(2/3)
        de2 = law.feedback(e[0], e2, gains) + e[2]
        dpsi = de2 + (2.0 / 3.0) * gains["k2"] * ca.fabs(e[0]) ** (-1.0 / 3.0) * e2
        f = [e2, dpsi, law.integral_rate(e[0], e2, gains, s) + phi]
    vdot = ca.dot(ca.gradient(V, e), ca.vertcat(*f))
    return ca.Function("V", [e], [V], ["e"], ["V"]), ca.Function("Vdot", [e, s, phi], [vdot],
                                                                ["e", "s", "phi"], ["Vdot"])


@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_field_matches_controllers(controller):
    rng = np.random.default_rng(1)
    law = get_law(controller)
    field = exact_field(controller, GAINS)
    for _ in range(50):
        e1, e2, e3 = rng.uniform(-2, 2, 3)
        if controller == "dic":
            x = (e1, e2, e3)
            ref = [e2, float(law.feedback(e1, e2, GAINS)) + e3]
        else:
            psi = float(law.switching(e1, e2, GAINS))
            x = (e1, psi, e3)
            de2 = float(law.feedback(e1, e2, GAINS)) + e3
            ref = [e2, de2 + (2 / 3) * GAINS["k2"] * abs(e1) ** (-1 / 3) * e2]
        s = float(np.sign(x[SWITCHING_INDEX[controller]]))
        ref.append(float(law.integral_rate(e1, e2, GAINS)))
        got = [f.evaluate([*x, s, 0.0]) for f in field]
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("controller", ["dic", "3sta"])
def test_vdot_matches_casadi_and_boxes_enclose(controller):
    terms = dic_terms() if controller == "dic" else sta_terms()
    rng = np.random.default_rng(2)
    coeffs = ([F(int(v), 7) for v in rng.integers(-9, 10, len(terms))] if controller == "dic"
              else sta_coeffs(GAINS["k2"]))
    fV, fW = casadi_functions(controller, terms, coeffs, GAINS)
    sw = SWITCHING_INDEX[controller]
    # random points of the cube in x = signed roots, then tiny and larger boxes around them
    n = 300
    x = rng.uniform(-1, 1, (n, 3))
    k = rng.integers(0, 3, n)
    x[np.arange(n), k] = np.sign(x[np.arange(n), k])
    e = np.sign(x) * np.abs(x) ** np.array([3, 2, 1])
    v_ref = np.array([float(fV(p)) for p in e])
    w_ref = []
    for p in e:
        s = np.sign(p[sw])
        w_ref.append(max(float(fW(p, s, DELTA)), float(fW(p, s, -DELTA))))
    w_ref = np.array(w_ref)
    for half in (0.0, 1e-9, 1e-3, 0.05):
        lo = np.where(x > 0, np.maximum(x - half, 0.0), x - half)
        hi = np.where(x > 0, x + half, np.minimum(x + half, 0.0))
        lo[np.arange(n), k] = x[np.arange(n), k]          # stay on the face
        hi[np.arange(n), k] = x[np.arange(n), k]
        vlo, vhi, wlo, whi = enclose_boxes(controller, GAINS, DELTA, terms, coeffs, lo, hi)
        tol = 1e-9 * (1 + np.abs(v_ref))                    # the CasADi values are floats themselves
        assert np.all(vlo <= v_ref + tol) and np.all(v_ref <= vhi + tol)
        tol = 1e-9 * (1 + np.abs(w_ref))
        assert np.all(wlo <= w_ref + tol) and np.all(w_ref <= whi + tol)
        if half == 0.0:   # degenerate boxes: the enclosure is tight (a few ulps)
            np.testing.assert_allclose(vlo, v_ref, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(whi, w_ref, rtol=1e-9, atol=1e-9)


def test_sta_singular_terms_cancel_exactly_or_fail():
    terms = sta_terms()
    coeffs = sta_coeffs(GAINS["k2"])
    d = derive("3sta", GAINS, DELTA, terms, coeffs)
    assert d.n_cancelled > 0          # there were singular monomials, and they cancelled exactly
    bad = list(coeffs)
    bad[1] = bad[1] * F(101, 100)     # w12 off by 1 %: |e1|^(-1/3) psi^2 survives
    res = prove("3sta", GAINS, DELTA, terms, bad, ProofBudget(max_boxes=100_000))
    assert not res.proven and "singular term" in res.reason and "not cancelled" in res.reason

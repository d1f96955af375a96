"""The homogeneity scaling law (property tests over L)."""

import numpy as np
import pytest

from exo_verify.lyapunov import exact_coefficients, largest_delta, scaling, search_coefficients
from exo_verify.lyapunov.closed_loop import field_function
from exo_verify.lyapunov.search import dense_check

DIC4 = {"k1": 37.3, "k2": 16.2, "k3": 28.2}


@pytest.mark.parametrize("controller", ["dic", "3sta"])
@pytest.mark.parametrize("L", [0.2, 0.7, 3.0, 11.0])
def test_field_scales_exactly(controller, L):
    """e = L z: field(L z; scaled gains, s, L d) = L field(z; gains, s, d)."""
    f = field_function(controller)
    g = {"k1": 5.5, "k2": 1.7, "k3": 10.2}
    gs = scaling.scale_gains(controller, g, L)
    rng = np.random.default_rng(int(L * 10))
    for _ in range(20):
        z = rng.normal(size=3)
        s, d = rng.choice([-1.0, 1.0]), rng.uniform(-1, 1)
        lhs = np.array(f(L * z, [gs["k1"], gs["k2"], gs["k3"]], s, L * d)).ravel()
        rhs = L * np.array(f(z, [g["k1"], g["k2"], g["k3"]], s, d)).ravel()
        np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10)


def test_3sta_exponents_derived():
    assert scaling.EXPONENTS["3sta"] == (0.5, 1.0 / 3.0, 1.0)
    assert scaling.EXPONENTS["dic"] == (2.0 / 3.0, 0.5, 1.0)


@pytest.mark.parametrize("L", [0.4, 2.5])
def test_certificate_transfers_to_scaled_gains(L):
    """Coefficients found at Delta, mapped by V(e/L), pass the dense re-check for the scaled
    gains at L*Delta - evaluated directly at the un-normalised gains."""
    fam_n, res = search_coefficients("dic", "gf5", DIC4, 1.0)
    assert res.feasible
    gL = scaling.scale_gains("dic", DIC4, L)
    coeffs, fam_o, ok = exact_coefficients("dic", "gf5", fam_n.terms, gL, L, fam_n, res.w)
    dc = dense_check(fam_o, [gL["k1"], gL["k2"], gL["k3"]], L, np.array([float(c) for c in coeffs]),
                            n=31, n_random=4000, seed=7, local=False)
    assert ok and dc.passed


@pytest.mark.slow
def test_largest_delta_scales_by_L():
    L = 2.5
    d0 = largest_delta("dic", "gf5", DIC4, known_ok=1.0, rel_tol=0.03).value
    dL = largest_delta("dic", "gf5", scaling.scale_gains("dic", DIC4, L), known_ok=L, rel_tol=0.03).value
    assert d0 is not None and dL is not None
    assert dL / d0 == pytest.approx(L, rel=0.07)

"""The derived V-dot against the printed (16) and (25), term by term.

Readings (the text extraction confuses |x|^p and sign(x)|x|^p, written [x]^p here):
* (25): the first term prints [e1]^(2/3) e2; homogeneity (degree 3) and the derivation give
  [e1]^(1/3) e2.  "|e1|^0" in the last term is sign(e1) (the paper's own notation
  |y|^0 = sign(y)).  The print omits the d f/dt terms d*(4 w3 e3^3 + w13 e1 - 2 w23 e2 |e3|).
* (16): "l4bar" and "l5bar" contain "[w3]^0": read [e3]^0.  l5bar prints w12 where the
  derivation gives 2 w2.  The l6bar term prints |e3|^3; it is [e3]^3 = e3^3.
"""

import numpy as np
import pytest

from exo_verify.lyapunov import candidates as C


def sp(x, p):
    return np.sign(x) * np.abs(x) ** p


def printed_25(e1, e2, e3, w, k, d, literal=False):
    w1, w2, w3, w13, w23 = w
    k1, k2, k3 = k
    s = np.sign(e1)
    first = 4 / 3 * w1 * (sp(e1, 2 / 3) if literal else sp(e1, 1 / 3)) * e2
    v = (first - 2 * w2 * k1 * sp(e1, 1 / 3) * e2 - 2 * w2 * k2 * abs(e2) ** 1.5 + 2 * w2 * e2 * e3
         - 4 * w3 * k3 * s * e3 ** 3 + w13 * e3 * e2 - w13 * k3 * abs(e1) + w23 * k1 * sp(e1, 1 / 3) * sp(e3, 2)
         + w23 * k2 * sp(e2, 0.5) * sp(e3, 2) - w23 * abs(e3) ** 3 + 2 * w23 * k3 * s * e2 * abs(e3))
    if not literal:
        v += d * (4 * w3 * e3 ** 3 + w13 * e1 - 2 * w23 * e2 * abs(e3))
    return v


def printed_16(e1, psi, e3, w, k, d, literal=False):
    w1, w12, w2, w13, w23, w3 = w
    k1, k2, k3 = k
    e2 = psi - k2 * sp(e1, 2 / 3)
    sps, se3 = np.sign(psi), np.sign(e3)
    l1 = 4 * w1 / 3 - 4 * k2 * w12 / 3 + 4 * w2 * k2 ** 2 / 3
    l2 = 2 * w12 / 3 - 4 * w2 * k2 / 3
    l3 = 2 * w23 * k2 / 3 - 2 * w13 / 3
    l4 = w12 + 2 * w13 * k3 * sps * se3 - 2 * w13 * se3 * d
    l5 = (w12 if literal else 2 * w2) + 2 * w23 * k3 * sps * se3 - 2 * w23 * se3 * d
    l6 = 4 * k3 * w3 - 4 * w3 * d * sps
    return (l1 * sp(e1, 1 / 3) * e2 - l2 * abs(e1) ** (-1 / 3) * e2 ** 2 - 2 * k1 * w2 * abs(psi) ** 1.5
            - w23 * abs(e3) ** 3 - l3 * abs(e1) ** (-1 / 3) * e2 * sp(e3, 2) + k1 * w12 * sp(e1, 2 / 3) * sp(psi, 0.5)
            - l4 * sp(e1, 2 / 3) * e3 + l5 * e3 * psi + w23 * k1 * sp(psi, 0.5) * sp(e3, 2)
            - l6 * sp(e3, 3) * sps)


def _paper_w(controller, w):
    """LP coefficients of the paper family from the printed w's (signs as printed)."""
    if controller == "dic":
        w1, w2, w3, w13, w23 = w
        return [w1, w2, w3, w13, -w23]
    w1, w12, w2, w13, w23, w3 = w
    return [w1, -w12, w2, w13, -w23, w3]


@pytest.mark.parametrize("controller,printed,n", [("dic", printed_25, 5), ("3sta", printed_16, 6)])
def test_derived_vdot_equals_print_with_stated_readings(controller, printed, n):
    vf = C.vdot_function(controller, C.paper_terms(controller))
    rng = np.random.default_rng(0)
    k = [7.0, 2.5, 3.0]
    for _ in range(30):
        z = rng.normal(size=3)
        w = rng.uniform(0.2, 2.0, size=n)
        d = rng.uniform(-1, 1)
        s = np.sign(z[0] if controller == "dic" else z[1])
        derived = float(vf(z, _paper_w(controller, w), k, s, d))
        assert derived == pytest.approx(printed(*z, w, k, d), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("controller,printed,n", [("dic", printed_25, 5), ("3sta", printed_16, 6)])
def test_literal_print_differs_from_derivation(controller, printed, n):
    """Records where the print differs: the literal reading is not the derivative of V."""
    vf = C.vdot_function(controller, C.paper_terms(controller))
    rng = np.random.default_rng(1)
    k = [7.0, 2.5, 3.0]
    diffs = 0
    for _ in range(10):
        z = rng.normal(size=3)
        w = rng.uniform(0.2, 2.0, size=n)
        s = np.sign(z[0] if controller == "dic" else z[1])
        derived = float(vf(z, _paper_w(controller, w), k, s, 0.3))
        diffs += abs(derived - printed(*z, w, k, 0.3, literal=True)) > 1e-6
    assert diffs == 10

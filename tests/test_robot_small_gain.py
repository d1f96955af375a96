"""The small-gain condition (exact check) and the region of a level of W."""

from fractions import Fraction as F

import numpy as np
import pytest

from exo_verify.lyapunov.robot.region import box_from_rho, largest_level, rho_of_level, root_upper
from exo_verify.lyapunov.robot.small_gain import exact_constants, small_gain


@pytest.mark.parametrize("m", [4, 5, 6])
def test_two_joints_coupled_both_ways_need_the_cycle_gain(m):
    """For a pair the product of the two left sides is [theta^(m-2)(1-theta)]^2 (b12 b21)^(m-1)
    whatever the weights: the condition holds iff that is <= Gamma1 Gamma2."""
    th = F(m - 2, m - 1)
    b12, b21 = 0.23, 0.06
    need = float((th ** (m - 2) * (1 - th)) ** 2 * (F(b12) * F(b21)) ** (m - 1))
    for factor, expect in ((1.05, True), (0.95, False)):
        g = (need * factor) ** 0.5
        sg = small_gain([[0, b12], [b21, 0]], [g, g], m)
        assert sg.holds is expect, sg.reason
    sg = small_gain([[0, b12], [b21, 0]], [need ** 0.5 * 2, need ** 0.5 * 2], m)
    alpha, eta = exact_constants([[F(0), F(b12)], [F(b21), F(0)]], sg.lam, sg.eps, m)
    assert alpha == sg.alpha and eta == sg.eta
    assert all(a ** (m - 2) * e <= F(need ** 0.5 * 2) for a, e in zip(alpha, eta))     # exact


def test_a_cascade_always_closes():
    """No cycle (joint 1 drives 2, 2 drives 3): any positive capacities suffice."""
    beta = np.zeros((3, 3))
    beta[1, 0], beta[2, 1] = 0.8, 1.3
    assert small_gain(beta, [1e-12] * 3, 5).holds


def test_no_coupling_needs_nothing():
    sg = small_gain(np.zeros((5, 5)), [1e-30] * 5, 6)
    assert sg.holds and all(a == 0 and e == 0 for a, e in zip(sg.alpha, sg.eta))


def test_failure_says_by_how_much():
    sg = small_gain([[0, 0.5], [0.5, 0]], [1e-9, 1e-9], 5)
    assert not sg.holds and "capacities fall short by a factor" in sg.reason and sg.margin < 0
    assert max(sg.ratios) > 1


def test_root_upper_and_the_error_box_are_upper_bounds():
    rng = np.random.default_rng(0)
    for x in 10.0 ** rng.uniform(-30, 30, 200):
        for m in (2, 3, 5, 6):
            u = root_upper(x, m)
            assert F(u) ** m >= F(x) and u == pytest.approx(x ** (1 / m), rel=1e-14)
    gains = [{"k1": 20.0, "k2": 3.0, "k3": 8.0}] * 2
    for controller in ("dic", "3sta"):
        secs = [(2.0, 3.0, 5.0), (0.5, 0.25, 0.125)]
        box = box_from_rho(controller, gains, secs, [0.3, 1e-3])
        for j, ((a1, a2, a3), r) in enumerate(zip(secs, [0.3, 1e-3])):
            assert F(box.e1_max[j]) >= (F(a1) * F(r)) ** 3 and F(box.e3_max[j]) >= F(a3) * F(r)
            assert box.e2_max[j] >= box.x2_max[j] >= (a2 * r) ** 2 * (1 - 1e-15)
            assert box.u0_max[j] > 0
        bigger = box_from_rho(controller, gains, secs, [0.6, 2e-3])
        assert np.all(bigger.e1_max > box.e1_max) and np.all(bigger.u0_max > box.u0_max)


def test_rho_of_level_and_largest_level():
    rho = rho_of_level(F(8), [F(1), F(2)], [0.5, 0.25], 3)
    assert F(rho[0]) ** 3 >= F(16) and F(rho[1]) ** 3 >= F(16)
    calls = []

    def check(c):
        calls.append(c)
        return c <= 3.7

    lo, hi = largest_level(check, 1e-6)
    assert lo <= 3.7 < hi and hi / lo <= 1.1 and len(calls) <= 17
    assert len(calls) == len(set(calls))
    fine = largest_level(check, 1e-6, tolerance=1.01)
    assert fine[0] >= lo and fine[1] <= hi and fine[1] / fine[0] <= 1.01
    assert largest_level(lambda c: False, 1.0) == (None, 1.0)

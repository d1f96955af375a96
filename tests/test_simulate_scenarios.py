"""Scenarios: ranges of Table 5 and twice-differentiability; the disturbance of eq. 31."""

import math

import numpy as np
import pytest

from exo_verify.errors import InputError
from exo_verify.simulate.disturbance import disturbance_function
from exo_verify.simulate.scenarios import TABLE5_RAD, get_scenario

T = np.linspace(0.0, 12.0, 12001)


@pytest.mark.parametrize("name", ["shoulder-rotation", "reaching"])
def test_rehabilitation_scenarios_stay_inside_table5(name):
    q, _, _ = get_scenario(name).evaluate(T)
    assert np.all(q >= TABLE5_RAD[:, 0] - 1e-12) and np.all(q <= TABLE5_RAD[:, 1] + 1e-12)
    swinging = [2] if name == "shoulder-rotation" else [0, 3]
    assert np.all(np.ptp(q[:, swinging], axis=0) > 0.5)   # the exercise really moves these joints
    if name == "shoulder-rotation":
        np.testing.assert_allclose(q[:, 3], math.pi / 2)    # elbow held at 90 deg
    else:
        assert q[0, 3] == pytest.approx(math.pi / 2)         # elbow starts at 90 deg


def test_table5_matches_the_shipped_robot_limits():
    from exo_verify.symbolic_model import build_model
    np.testing.assert_allclose(build_model().robot.limits, TABLE5_RAD, atol=1e-8)


def test_tracking_is_eq30_and_leaves_table5():
    sc = get_scenario("tracking")
    q, dq, ddq = sc.evaluate(T)
    for j in range(5):
        np.testing.assert_allclose(q[:, j], np.sin(T + j * math.pi / 5), atol=1e-14)
        np.testing.assert_allclose(ddq[:, j], -np.sin(T + j * math.pi / 5), atol=1e-14)
    assert not sc.inside_table5
    assert np.any(q < TABLE5_RAD[:, 0])
    np.testing.assert_allclose(sc.q0, [-math.pi / 4, -math.pi / 5, math.pi / 6, math.pi / 4, math.pi / 5])


@pytest.mark.parametrize("name", ["tracking", "shoulder-rotation", "reaching"])
def test_scenarios_are_twice_continuously_differentiable(name):
    """dq_d, ddq_d are the derivatives of q_d, dq_d (central differences) and ddq_d has no jumps."""
    sc = get_scenario(name)
    h = 1e-5
    t = np.linspace(0.013, 11.0, 997)
    q_p, dq_p, _ = sc.evaluate(t + h)
    q_m, dq_m, _ = sc.evaluate(t - h)
    _, dq, ddq = sc.evaluate(t)
    np.testing.assert_allclose((q_p - q_m) / (2 * h), dq, atol=1e-6)
    np.testing.assert_allclose((dq_p - dq_m) / (2 * h), ddq, atol=1e-5)
    # continuity of ddq_d across the knots of the cubic segments (every 2 s / 2.5 s)
    knots = np.array([2.0, 2.5, 4.0, 5.0, 6.0, 7.5, 8.0, 10.0])
    _, _, a_l = sc.evaluate(knots - 1e-9)
    _, _, a_r = sc.evaluate(knots + 1e-9)
    np.testing.assert_allclose(a_l, a_r, atol=1e-6)


def test_cubic_segments_have_a_jerk_jump_but_bounded():
    sc = get_scenario("reaching")
    j = np.asarray(sc.jerk.map(3)(np.array([[1.0, 2.5 - 1e-9, 2.5 + 1e-9]])))
    assert np.all(np.isfinite(j))
    assert abs(j[0, 1] - j[0, 2]) > 1e-3  # the third derivative jumps at a knot: C2, not C3


def test_unknown_scenario_is_an_input_error():
    with pytest.raises(InputError, match="unknown scenario"):
        get_scenario("juggling")


def test_disturbance_eq31():
    f = disturbance_function(5)
    q = np.array([0.1, -0.2, 0.3, 0.4, -0.5])
    dq = np.array([1.0, 2.0, -1.0, 0.5, 0.0])
    t = 0.7
    want = 0.15 * dq + 0.1 * q + np.array([0.2 * math.sin(3 * t), 0.1 * math.cos(4 * t), 0.1 * math.sin(3 * t),
                                           0.1 * math.cos(4 * t), 0.15 * math.sin(4 * t)])
    np.testing.assert_allclose(np.asarray(f(t, q, dq)).ravel(), want, atol=1e-15)

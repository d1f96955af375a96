"""The subdivided bound of |B - I| (B = M^-1 M_nom) over the parameter box (lyapunov/robot/mass_ratio.py).

Soundness is checked against float evaluations of B from the robot's parameters (the map of
``parameters.perturbed``, M from the model's numeric function), at every vertex of the factor box
and at random interior factors, at random times of each time box and random |e1| <= E1: every
value lies inside that time box's bound.  Usefulness: with the stopping target switched off, more
sub-boxes give a bound that is no larger and strictly smaller somewhere.
"""

import itertools

import numpy as np
import pytest

from exo_verify.lyapunov.robot import mass_ratio as mr
from exo_verify.lyapunov.robot import model_bounds as mbm
from exo_verify.lyapunov.robot import model_plan as mp
from exo_verify.symbolic_model import build_model, parameters

TOL = 1e-11     # the float evaluation's own rounding (B - I of order 1)


@pytest.fixture(scope="module")
def robot2(two_joint):
    return build_model(str(two_joint[0]))


def _tight(model, scale, budget, monkeypatch):
    monkeypatch.setattr(mr, "RHO_TARGET", 0.0)
    ctx = mbm.context(model, "tracking", False, True)
    plan = mp.plan(ctx, scale, 32)
    return ctx, plan, mr.mass_ratio_bound(ctx, plan, scale, budget)


def _float_b(model, q, u):
    p = parameters.perturbed(model.robot, u)
    m = np.asarray(model.parametric.M(q, p))
    m_nom = np.asarray(model.parametric.M(q, model.p_nominal))
    return np.linalg.solve(m, m_nom)


def test_subdivided_bound_contains_b_at_every_vertex_and_random_factor(robot2, monkeypatch):
    ctx, plan, y = _tight(robot2, 1.0, 7, monkeypatch)
    assert y is not None and y.shape == (len(plan.t_lo), 2, 2) and np.all(np.isfinite(y))
    rng = np.random.default_rng(3)
    vertices = [np.array(v) for v in itertools.product((-1.0, 1.0), repeat=6)]
    inner = [rng.uniform(-1, 1, 6) for _ in range(16)]
    worst = 0.0
    for box in rng.choice(len(plan.t_lo), 12, replace=False):
        t = rng.uniform(plan.t_lo[box], plan.t_hi[box])
        q = _desired_q(ctx, t) + rng.uniform(-mr.E1, mr.E1, 2)
        for u in vertices + inner:
            excess = np.abs(_float_b(robot2, q, u) - np.eye(2)) - y[box]
            worst = max(worst, float(excess.max()))
    assert worst <= TOL


def _desired_q(ctx, t):
    """q_d(t) in floats from the context's trajectory Function (a point interval)."""
    q = ctx.trajectory((np.array([t]), np.array([t])))[0]
    return 0.5 * (q[0][0, :, 0] + q[1][0, :, 0])


def test_more_sub_boxes_tighten_the_bound(robot2, monkeypatch):
    _, _, one = _tight(robot2, 1.0, 1, monkeypatch)
    _, _, many = _tight(robot2, 1.0, 9, monkeypatch)
    hull_one, hull_many = one.max(axis=0), many.max(axis=0)
    assert np.all(hull_many <= hull_one * (1 + 1e-12))
    assert hull_many[1, 1] < 0.95 * hull_one[1, 1]      # |B_22 - 1|: 0.375 with one box, 0.256 with nine


def test_small_uncertainty_leaves_the_plain_bound_unchanged(robot2):
    """Below the small-gain target the subdivision is not used: the bounds are those of the plain
    enclosure bit for bit."""
    z = mbm.ModelRegion.uniform(2, 0.0, 0.0, 0.0, 0.0)
    plain = mbm.model_bounds(robot2, "tracking", z, uncertainty_scale=0.1, budget=32, parameter_budget=0, n_samples=0)
    used = mbm.model_bounds(robot2, "tracking", z, uncertainty_scale=0.1, budget=32, n_samples=0)
    assert np.array_equal(plain.coupling, used.coupling) and np.array_equal(plain.b_lo, used.b_lo)
    assert np.array_equal(plain.delta_rest, used.delta_rest)

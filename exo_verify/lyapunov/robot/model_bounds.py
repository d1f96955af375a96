"""Rigorous bounds of the robot-level error system's model quantities over a region.

**The quantities.**  Plant (eq. 1-2) M(q; p) ddq + h(q, dq; p) + F(t, q, dq) = tau, h = C dq + G
(``model.parametric.inverse_dynamics(q, dq, 0, p)``), F of eq. 31 (if ``disturbance``); torque
tau = M_nom u + c h_nom (c = 1 with ``compensation``).  So ddq = B u + a, B = M^-1 M_nom,
a = M^-1 (c h_nom - h - F).  With u_j = u0_j + L_j and e3 = B L + a - ddq_d: e2' = B u0 + e3 and
e3' = B L' + delta_rest, delta_rest = B' L + a' - dddq_d.  This module bounds B_jj, |B_ji| (i != j)
and |delta_rest_j|.

**Derivation of delta_rest** (X' = derivative along the motion).  (M^-1)' = -M^-1 M' M^-1 gives
B' = M^-1 (M_nom' - M' B) and a' = M^-1 (c h_nom' - h' - F' - M' a); so
B' L + a' = M^-1 [M_nom' L - M' (B L + a) + c h_nom' - h' - F'] and B L + a = e3 + ddq_d =: W.
From M_nom L = M B L = M (W - a) and M a = c h_nom - h - F: L = M_nom^-1 (M W - c h_nom + h + F).
Let g = h + F - c h_nom (so M a = -g, L = M_nom^-1 (M W + g), c h_nom' - h' - F' = -g'),
g' = g_s + g_v ddq with g_s = dg/dt_dist + (dg/dq) dq, g_v = dg/d(dq), ddq = B u0 + W, and
M = M_nom (I + E), E = M_nom^-1 Delta M, M' = M_nom' + Delta M'.  Then
M_nom' L - M' W = (M_nom' E - Delta M') W + M_nom' M_nom^-1 g, and with K = M_nom' E - Delta M':

    delta_rest = M^-1 (K - g_v) W  -  M^-1 g_v B u0  +  M^-1 (M_nom' M_nom^-1 g - g_s)  -  dddq_d.   (D)

(D) is what is enclosed: K is O(uncertainty) and exactly 0 without it, so the wide e3 enters only
through M^-1 g_v (in the printed form the two W terms cancel only in exact arithmetic, which
interval arithmetic does not see).  Both the printed identity and (D) are tested against CasADi's
derivative of the composed e3 and against finite differences along a rollout
(tests/test_model_bounds.py).

**Enclosures.**  The leaves are the model's own Functions (``model.parametric``) at
q = q_d + e1, dq = dq_d + e2 with the scenario's trajectory values (q_d, dq_d, ddq_d, dddq_d) as
inputs (:func:`.model_leaves.leaf_functions`), evaluated by
:class:`~exo_verify.symbolic_model.interval_eval.IntervalFunction`.  On a time slice with centre
t_c every nominal leaf X (M_nom, M_nom', (1 - c) h_nom + F and its rates) is a second-order
Taylor form in (tau = t - t_c, e1, e2) with interval coefficients: value and gradient at
(t_c, 0), the Hessian over the box as the integral remainder (:mod:`.model_plan`), so that the
errors enter signed to second order -- the first- and second-order terms of a composition (whose
parts vary much more than the whole: M_nom^-1 turns fast where a light joint is coupled to heavy
ones) cancel as the exact ones do, and only third-order terms are bounded by magnitudes
(:mod:`.taylor_forms`).  M_nom^-1 = Z R(d) with R(d) the float first-order inverse, affine in
(tau, e), so that R(d) M_nom - I is second-order small over the slice.  The uncertain parts are
mean-value forms in the factors u (p(u) = p_nom (1 + r u), the map of ``parameters.perturbed``,
|u_k| <= s = the scale): dM/du at u = 0 (a time form) plus the Hessian term, and the u-Jacobians
dM'/du, dh/du, d(dh/dq dq)/du, d(dh/ddq)/du over the box as first-order forms in time.  B and (D)
are composed in :mod:`.model_enclosure` (B = (I + E)^-1 by a weighted Neumann bound); e3 and u0
enter (D) linearly and are bounded by magnitudes; each bound is the maximum over the boxes; a box
where an inverse is not shown gives +inf (never a non-bound; ``established`` is then False).

**Boxes.**  Time: one variable over [0, 2 pi] when the trajectory period is 2 pi (eq. 30 and
eq. 31 share it), else the trajectory time over [0, period] and the disturbance time over
[0, 2 pi] as independent intervals (valid for all t >= 0); the first slice starts at -1e-15 so
that a full real period is covered despite the rounding of 2 pi.  The slices and the per-box
references are chosen once per (model, scenario, flags, scale, budget) within ``budget``
evaluated boxes (:func:`.model_plan.plan`: an initial partition narrow where M_nom turns fast,
then bisections driven by the zero region and a probe region).  Since they do not depend on the
region and every step is inclusion-isotone, a larger region never gives a smaller bound; repeated
calls (a fixed-point search) reuse them.

**Samples.**  ``sampled_*``: the same quantities in floats at random points of the region (half
of the coordinates at box vertices), from the printed formulas (solve, not (D)); they never exceed
the bounds beyond their own float rounding (at scale 0, B = I is sampled as 1 +- 1e-16; tested);
samples, not bounds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Optional

import casadi as ca
import numpy as np

from ...errors import InputError
from ...simulate.scenarios import Scenario, get_scenario
from ...symbolic_model.interval_eval import IntervalFunction
from . import mass_ratio as mr
from . import model_leaves as ml
from . import model_plan as mp
from . import taylor_forms as tf

#: Default work budget: time boxes evaluated to choose the slices (the proof-style budget: work, not time).
DEFAULT_BUDGET = 256
#: Default number of random sample points for the ``sampled_*`` fields.
DEFAULT_SAMPLES = 2000


@dataclass(frozen=True)
class ModelRegion:
    """The region: per joint j, |e1_j| <= e1_max[j] (rad), |e2_j| <= e2_max[j] (rad/s),
    |e3_j| <= e3_max[j] (rad/s^2), |u0_j| <= u0_max[j] (rad/s^2).  Each a sequence of n floats >= 0."""

    e1_max: tuple
    e2_max: tuple
    e3_max: tuple
    u0_max: tuple

    @classmethod
    def uniform(cls, n: int, e1: float, e2: float, e3: float, u0: float) -> "ModelRegion":
        """The same half-widths for every joint."""
        return cls(*((float(v),) * n for v in (e1, e2, e3, u0)))

    def arrays(self, n: int) -> tuple:
        """(e1, e2, e3, u0) as float arrays (n,); InputError (one line) for a bad entry."""
        out = []
        for name in ("e1_max", "e2_max", "e3_max", "u0_max"):
            try:
                a = np.array(getattr(self, name), dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise InputError(f"region {name}: expected {n} numbers, got {getattr(self, name)!r}") from None
            if a.size != n:
                raise InputError(f"region {name}: expected {n} numbers (one per joint), got {a.size}")
            if not np.all(np.isfinite(a)) or np.any(a < 0):
                raise InputError(f"region {name}: entries must be finite and >= 0, got {a.tolist()}")
            out.append(a)
        return tuple(out)


@dataclass
class ModelBounds:
    """Bounds of B = M^-1 M_nom and delta_rest over a region (per joint, n joints).

    Attributes
    ----------
    b_lo, b_hi : ndarray (n,)      b_lo[j] <= B_jj <= b_hi[j] (dimensionless), rigorous.
    coupling : ndarray (n, n)      coupling[j, i] >= |B_ji| for i != j, zero diagonal, rigorous.
    delta_rest : ndarray (n,)      delta_rest[j] >= |(B' L + a' - dddq_d)_j| (rad/s^3), rigorous.
    sampled_b_lo, sampled_b_hi, sampled_coupling, sampled_delta_rest : the smallest B_jj, largest
        B_jj, largest |B_ji| and largest |delta_rest_j| seen on ``n_samples`` random points of the
        same region: samples, not bounds.
    established : bool             False if some box could not be bounded (those entries are inf).
    n_boxes : int                  time boxes of the final partition; n_samples : int.
    basis : str                    what the bounds rest on.
    seconds : dict                 time split (s): build, plan, leaves, algebra, samples, total.
    velocity, sampled_velocity : ndarray (n, n) or None
        With ``velocity_in_e2``: velocity[j, i] >= |(M^-1 dg/d(dq))_ji| (1/s), rigorous, so that the
        e2 equation's velocity term satisfies |v_j| <= sum_i velocity[j, i] |e2_i|; and its sampled
        maxima.  None otherwise.
    """

    b_lo: np.ndarray
    b_hi: np.ndarray
    coupling: np.ndarray
    delta_rest: np.ndarray
    sampled_b_lo: np.ndarray
    sampled_b_hi: np.ndarray
    sampled_coupling: np.ndarray
    sampled_delta_rest: np.ndarray
    established: bool
    n_boxes: int
    n_samples: int
    basis: str
    seconds: dict = field(default_factory=dict)
    velocity: Optional[np.ndarray] = None
    sampled_velocity: Optional[np.ndarray] = None


@dataclass
class _Context:
    """Functions of one (model, scenario, flags), built once: the trajectory and the leaves as
    :class:`IntervalFunction` (names of :func:`.model_leaves.leaf_functions`), the sampler, the
    slot layout of the Taylor forms, and the plans (:func:`.model_plan.plan`) per (scale, budget)."""

    model: object
    scenario: Scenario
    key: tuple
    shared_time: bool
    trajectory: IntervalFunction
    leaves: dict
    sample: ca.Function
    layout: tf.Layout
    velocity_in_e2: bool = False
    plans: dict = field(default_factory=dict)


_CONTEXTS: list = []


def model_bounds(model, scenario, region: ModelRegion, uncertainty_scale: float = 1.0, compensation: bool = False,
                 disturbance: bool = True, budget: int = DEFAULT_BUDGET, n_samples: int = DEFAULT_SAMPLES,
                 seed: int = 0, velocity_in_e2: bool = False,
                 parameter_budget: int = mr.DEFAULT_BUDGET) -> ModelBounds:
    """Bounds of B_jj, |B_ji| and |delta_rest_j| over ``region`` (see the module docstring).

    model: :class:`~exo_verify.symbolic_model.Model`; scenario: a name (``tracking``,
    ``shoulder-rotation``, ``reaching``) or a :class:`Scenario`; uncertainty_scale in [0, 1] scales the
    robot file's half-widths; budget: time boxes evaluated to choose the slices (>= 8); n_samples,
    seed: the sampled maxima; velocity_in_e2: e3 takes a at the desired velocity and the velocity
    terms stay in the e2 equation (docs/robot_level.md, section 9).  Raises InputError (one line) for
    unusable input.
    """
    start = time.perf_counter()
    _check_smooth(model.robot)
    scale = _check_scalar(uncertainty_scale, "uncertainty_scale", 0.0, 1.0)
    budget = int(_check_scalar(budget, "budget", 8, 1e7))
    n_samples = int(_check_scalar(n_samples, "n_samples", 0, 1e7))
    if not isinstance(scenario, (str, Scenario)) or (isinstance(scenario, Scenario) and scenario.n != model.n):
        raise InputError(f"scenario: expected a scenario name or a Scenario for {model.n} joints, got {scenario!r}")
    region_arrays = region.arrays(model.n) if isinstance(region, ModelRegion) else \
        ModelRegion(*region).arrays(model.n)
    ctx = context(model, scenario, bool(compensation), bool(disturbance), bool(velocity_in_e2))
    built = time.perf_counter()
    plan = mp.plan(ctx, scale, budget)
    planned = time.perf_counter()
    seconds = {"build": built - start, "plan": planned - built, "leaves": 0.0, "algebra": 0.0}
    parameter_budget = int(_check_scalar(parameter_budget, "parameter_budget", 0, 1e6))
    y_cap = None
    if scale > 0 and parameter_budget > 0 and np.all(region_arrays[0] <= mr.E1):
        y_cap = mr.mass_ratio_bound(ctx, plan, scale, parameter_budget)
    seconds["parameters"] = time.perf_counter() - planned
    y, delta, _, g = mp.evaluate(ctx, plan, region_arrays, scale, plan, seconds, y_cap)
    sampled_at = time.perf_counter()
    samples = _samples(ctx, region_arrays, scale, n_samples, seed)
    done = time.perf_counter()
    seconds.update(samples=done - sampled_at, total=done - start)
    return _result(y, delta, g, samples, plan, scale, ctx, seconds, n_samples)


def _check_smooth(robot) -> None:
    """The Taylor forms differentiate the model: refuse Coulomb friction (a jump at dq = 0, whose
    derivative CasADi reports as 0 everywhere, so a box across the jump would be under-estimated)."""
    rough = [link.name for link in robot.links if link.coulomb or link.coulomb_negative]
    if rough:
        raise InputError(f"{robot.source}: joint '{rough[0]}': the robot-level enclosure needs a smooth model and "
                         f"Coulomb friction jumps at dq = 0; remove the coulomb entries for robot-level verification")


def _check_scalar(value, name: str, lo: float, hi: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number, got {value!r}") from None
    if not (lo <= v <= hi):
        raise InputError(f"{name}: expected a number in [{lo:g}, {hi:g}], got {value!r}")
    return v


def context(model, scenario, compensation: bool, disturbance: bool, velocity_in_e2: bool = False) -> _Context:
    """The cached functions for (model, scenario, flags); a scenario name is resolved once."""
    name_key = scenario if isinstance(scenario, str) else id(scenario)
    key = (name_key, compensation, disturbance, velocity_in_e2)
    for ctx in _CONTEXTS:
        if ctx.model is model and ctx.key == key and (isinstance(scenario, str) or ctx.scenario is scenario):
            return ctx
    if isinstance(scenario, str):
        scenario = get_scenario(scenario, model.n)
    shared = (scenario.period == 2 * math.pi) or not disturbance
    leaves = ml.leaf_functions(model, compensation, disturbance, shared, velocity_in_e2)
    ctx = _Context(model, scenario, key, shared, IntervalFunction(ml.trajectory_function(scenario)),
                   {k: IntervalFunction(f) for k, f in leaves.items()},
                   ml.sample_function(model, scenario, compensation, disturbance, shared, velocity_in_e2),
                   tf.Layout(1 + 2 * model.n), velocity_in_e2)
    _CONTEXTS.append(ctx)
    del _CONTEXTS[:-8]
    return ctx


def _samples(ctx: _Context, region, s: float, count: int, seed: int) -> tuple:
    """B (count, n, n), delta_rest (count, n) and, with the velocity terms in e2, M^-1 dg/d(dq)
    (count, n, n) (else None) in floats at random points of the region."""
    n = ctx.model.n
    if count <= 0:
        return np.zeros((0, n, n)), np.zeros((0, n)), (np.zeros((0, n, n)) if ctx.velocity_in_e2 else None)
    rng = np.random.default_rng(seed)

    def draw(half, size):
        x = rng.uniform(-1.0, 1.0, size)
        return np.where(rng.random(size) < 0.5, np.sign(x), x) * half

    t = rng.uniform(0.0, ctx.scenario.period, count)
    td = t if ctx.shared_time else rng.uniform(0.0, 2 * math.pi, count)
    e1, e2, e3, u0 = (draw(h, (count, n)) for h in region)
    out = ctx.sample.map(count)(t[None], td[None], e1.T, e2.T, e3.T, u0.T, draw(s, (count, 3 * n)).T)
    if not isinstance(out, (list, tuple)):
        out = [out]

    def matrices(x):
        return np.asarray(x).T.reshape(count, n, n).transpose(0, 2, 1)

    return matrices(out[0]), np.asarray(out[1]).T, (matrices(out[2]) if ctx.velocity_in_e2 else None)


def _result(y, delta, g, samples, plan: mp.Plan, s: float, ctx: _Context, seconds: dict, count: int) -> ModelBounds:
    n = ctx.model.n
    diag = np.diagonal(y, axis1=1, axis2=2).max(axis=0)
    b_lo = np.where(diag == 0, 1.0, np.nextafter(1.0 - diag, -np.inf))
    b_hi = np.where(diag == 0, 1.0, np.nextafter(1.0 + diag, np.inf))
    b_s, d_s, g_s = samples
    b_diag = np.diagonal(b_s, axis1=1, axis2=2)
    finite = bool(np.all(np.isfinite(y)) and np.all(np.isfinite(delta)) and (g is None or np.all(np.isfinite(g))))
    times = ("one time variable over [0, 2 pi]" if ctx.shared_time else
             f"trajectory time over [0, {ctx.scenario.period:g}] s and disturbance time over [0, 2 pi] independent")
    basis = (f"interval evaluation (outward rounding, Arb sin/cos) of the model's CasADi expressions on "
             f"{len(plan.t_lo)} time boxes ({times}) in second-order Taylor forms in (time, e1, e2); parameter "
             f"factors |u| <= {s:g} x the file's half-widths in mean-value form; inverse of M_nom preconditioned "
             "by its affine Taylor polynomial; B = (I + E)^-1 by a weighted Neumann bound"
             + ("; velocity terms in the e2 equation (e3 with a at the desired velocity)" if ctx.velocity_in_e2 else "")
             + ("" if finite else "; NOT established on some boxes (+inf)"))
    empty = count == 0
    off = ~np.eye(n, dtype=bool)
    return ModelBounds(b_lo, b_hi, np.where(off, y.max(axis=0), 0.0), delta.max(axis=0),
                       np.full(n, np.nan) if empty else b_diag.min(axis=0),
                       np.full(n, np.nan) if empty else b_diag.max(axis=0),
                       np.where(off, np.abs(b_s).max(axis=0, initial=0.0), 0.0),
                       np.abs(d_s).max(axis=0, initial=0.0), finite, len(plan.t_lo), count, basis, seconds,
                       None if g is None else g.max(axis=0),
                       None if g_s is None else np.abs(g_s).max(axis=0, initial=0.0))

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
inputs (:func:`.model_enclosure.leaf_functions`), evaluated by
:class:`~exo_verify.symbolic_model.interval_eval.IntervalFunction`.  On a time slice with centre
t_c and half-width r_t every nominal leaf X (M_nom, M_nom', (1 - c) h_nom + F and its rates) is a
first-order form: X(t, e) = X(t_c, e) + DX(t_c, e) tau + D^2X(xi, e) tau^2 / 2 (Taylor with the
Lagrange remainder in time, D = d/dt along the trajectory by the chain rule; DX is continuous and
D^2X bounded, enclosed on both sides of a knot of the piecewise trajectories) and
X(t_c, e) = X(t_c, 0) + sum dX/de(xi) e (mean value in the errors).  The uncertain parts are
mean-value forms in the factors u (p(u) = p_nom (1 + r u), the map of ``parameters.perturbed``,
|u_k| <= s = the scale): dM/du at u = 0 (a time form) plus the Hessian term, and the intervals of
dM'/du, dh/du, d(dh/dq dq)/du, d(dh/ddq)/du on the box.  B and (D) are composed in
:mod:`.model_enclosure` (M_nom^-1 by preconditioning, B = (I + E)^-1 by a weighted Neumann bound);
each bound is the maximum over the boxes; a box where an inverse is not shown gives +inf (never a
non-bound; ``established`` is then False).

**Boxes.**  Time: one variable over [0, 2 pi] when the trajectory period is 2 pi (eq. 30 and
eq. 31 share it), else the trajectory time over [0, period] and the disturbance time over
[0, 2 pi] as independent intervals (valid for all t >= 0); the first slice starts at -1e-15 so
that a full real period is covered despite the rounding of 2 pi.  The slices and the per-box
references (float preconditioner, Neumann weights, midpoints of the products) are chosen once per
(model, scenario, flags, scale, budget) on the zero region e = e3 = u0 = 0: the boxes within 5 %
of a quantity's maximum (worst first) are bisected while that maximum still drops by 0.1 % per
round, within ``budget`` evaluated boxes.  Since they do not depend on the region and every step
is inclusion-isotone (up to ties below 2^-79 between Arb's end values of sin/cos), a larger region
never gives a smaller bound; repeated calls (a fixed-point search) reuse them.

**Samples.**  ``sampled_*``: the same quantities in floats at random points of the region (half
of the coordinates at box vertices), from the printed formulas (solve, not (D)); they never exceed
the bounds beyond their own float rounding (at scale 0, B = I is sampled as 1 +- 1e-16; tested);
samples, not bounds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ... import intervals as iv
from ...errors import InputError
from ...simulate.scenarios import Scenario, get_scenario
from ...symbolic_model.interval_eval import IntervalFunction
from . import model_enclosure as me
from . import model_leaves as ml
from . import taylor_forms as tf

#: Default work budget: time boxes evaluated to choose the slices (the proof-style budget: work, not time).
DEFAULT_BUDGET = 256
#: Initial number of time slices.
INITIAL_SLICES = 64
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


@dataclass
class _Plan:
    """Time slices and region-independent data of every box: the references (preconditioner r,
    Neumann weights v_d of the inverse and v of B, midpoints mid of the E_k, the matmul midpoints
    mids) and ``cache``, the leaves at the slice centres (values and gradients at e = 0)."""

    t_lo: np.ndarray
    t_hi: np.ndarray
    r: np.ndarray
    v_d: np.ndarray
    mid: np.ndarray
    v: np.ndarray
    mids: list
    evaluated: int
    cache: dict = field(default_factory=dict)


@dataclass
class _Context:
    """Functions of one (model, scenario, flags), built once: the trajectory and the leaves as
    :class:`IntervalFunction` (names of :func:`.model_enclosure.leaf_functions`), the sampler."""

    model: object
    scenario: Scenario
    key: tuple
    shared_time: bool
    trajectory: IntervalFunction
    leaves: dict
    sample: ca.Function
    layout: tf.Layout
    plans: dict = field(default_factory=dict)


_CONTEXTS: list = []
_NOMINAL = ("Mn", "Mnd", "g0", "gs0", "gv0")
_UNCERTAIN = ("JMd", "Jg", "Jgs", "Jgv")
_REFS = ("t_lo", "t_hi", "r", "v_d", "mid", "v", "mids", "cache")


def model_bounds(model, scenario, region: ModelRegion, uncertainty_scale: float = 1.0, compensation: bool = False,
                 disturbance: bool = True, budget: int = DEFAULT_BUDGET, n_samples: int = DEFAULT_SAMPLES,
                 seed: int = 0) -> ModelBounds:
    """Bounds of B_jj, |B_ji| and |delta_rest_j| over ``region`` (see the module docstring).

    model: :class:`~exo_verify.symbolic_model.Model`; scenario: a name (``tracking``,
    ``shoulder-rotation``, ``reaching``) or a :class:`Scenario`; uncertainty_scale in [0, 1] scales the
    robot file's half-widths; budget: time boxes evaluated to choose the slices (>= 8); n_samples,
    seed: the sampled maxima.  Raises InputError (one line) for unusable input.
    """
    start = time.perf_counter()
    scale = _check_scalar(uncertainty_scale, "uncertainty_scale", 0.0, 1.0)
    budget = int(_check_scalar(budget, "budget", 8, 1e7))
    n_samples = int(_check_scalar(n_samples, "n_samples", 0, 1e7))
    if not isinstance(scenario, (str, Scenario)) or (isinstance(scenario, Scenario) and scenario.n != model.n):
        raise InputError(f"scenario: expected a scenario name or a Scenario for {model.n} joints, got {scenario!r}")
    region_arrays = region.arrays(model.n) if isinstance(region, ModelRegion) else \
        ModelRegion(*region).arrays(model.n)
    ctx = _context(model, scenario, bool(compensation), bool(disturbance))
    built = time.perf_counter()
    plan = _plan(ctx, scale, budget)
    planned = time.perf_counter()
    seconds = {"build": built - start, "plan": planned - built, "leaves": 0.0, "algebra": 0.0}
    y, delta, _ = _evaluate(ctx, plan, region_arrays, scale, plan, seconds)
    sampled_at = time.perf_counter()
    samples = _samples(ctx, region_arrays, scale, n_samples, seed)
    done = time.perf_counter()
    seconds.update(samples=done - sampled_at, total=done - start)
    return _result(y, delta, samples, plan, scale, ctx, seconds, n_samples)


def _check_scalar(value, name: str, lo: float, hi: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number, got {value!r}") from None
    if not (lo <= v <= hi):
        raise InputError(f"{name}: expected a number in [{lo:g}, {hi:g}], got {value!r}")
    return v


def _context(model, scenario, compensation: bool, disturbance: bool) -> _Context:
    """The cached functions for (model, scenario, flags); a scenario name is resolved once."""
    name_key = scenario if isinstance(scenario, str) else id(scenario)
    key = (name_key, compensation, disturbance)
    for ctx in _CONTEXTS:
        if ctx.model is model and ctx.key == key and (isinstance(scenario, str) or ctx.scenario is scenario):
            return ctx
    if isinstance(scenario, str):
        scenario = get_scenario(scenario, model.n)
    shared = (scenario.period == 2 * math.pi) or not disturbance
    leaves = ml.leaf_functions(model, compensation, disturbance, shared)
    ctx = _Context(model, scenario, key, shared, IntervalFunction(ml.trajectory_function(scenario)),
                   {k: IntervalFunction(f) for k, f in leaves.items()},
                   ml.sample_function(model, scenario, compensation, disturbance, shared), tf.Layout(1 + 2 * model.n))
    _CONTEXTS.append(ctx)
    del _CONTEXTS[:-8]
    return ctx


def _evaluate(ctx: _Context, boxes, region, s: float, refs, seconds=None) -> tuple:
    """Per box: |B - I| <= y (N, n, n) and |delta_rest| <= delta (N, n); with refs None, the refs.

    Nominal leaves as second-order forms in (tau, e1, e2) (Taylor with the integral remainder,
    module docstring): c = X(t_c, 0), g = (D X, dX/de)(t_c, 0) (region-independent, kept in the
    plan's cache), h = the Hessian over the box (diagonal halved).  dM/du: c = [dM/du](t_c, E),
    g_tau = [D dM/du](t_c, E), h_tautau = [D^2 dM/du / 2](box).  ddq_d: ddq_d(t_c) + [dddq_d] tau;
    dddq_d and the u-Jacobians (mean value in u): their intervals on the box.
    """
    e1, e2, e3, u0 = region
    n, t_lo, t_hi, lv, lay = ctx.model.n, boxes.t_lo, boxes.t_hi, ctx.leaves, ctx.layout
    tick = time.perf_counter()
    t_c = 0.5 * (t_lo + t_hi)
    rad = np.column_stack([np.maximum(iv.up_cheap(t_c - t_lo), iv.up_cheap(t_hi - t_c)),
                           np.broadcast_to(np.concatenate([e1, e2]), (len(t_c), 2 * n))])
    w = lay.weights(rad)
    wide_td = (np.full_like(t_c, -1e-15), np.full_like(t_c, 2 * math.pi))
    traj_c = [(x[0][..., 0], x[1][..., 0]) for x in ctx.trajectory((t_c, t_c))]
    traj = [(x[0][..., 0], x[1][..., 0]) for x in ctx.trajectory((t_lo, t_hi))]
    centre_args = (*traj_c, (t_c, t_c) if ctx.shared_time else wide_td)
    box = (*traj, (t_lo, t_hi) if ctx.shared_time else wide_td, (-e1, e1), (-e2, e2))
    zero, u_zero = (np.zeros(n), np.zeros(n)), (np.zeros(3 * n), np.zeros(3 * n))
    cache = _centre_leaves(ctx, centre_args) if refs is None else refs.cache
    halve = np.where(np.isin(lay.full[lay.V:], lay.diag), 0.5, 1.0)[None, :, None, None]
    nom = {}
    for k, c, g, h in zip(_NOMINAL, cache["c"], cache["g"], lv["hessian"](*box)):
        h = tuple(x * halve for x in _gradient(h, c[0].shape))
        nom[k] = tf.Form(c, lay.full, tuple(np.concatenate([a, b], axis=1) for a, b in zip(g, h)))
    nom["ddq_d"] = tf.Form((traj_c[2][0][..., None], traj_c[2][1][..., None]), np.array([0]),
                           (traj[3][0][:, None, :, None], traj[3][1][:, None, :, None]))
    nom["dddq_d"] = tf.constant((traj[3][0][..., None], traj[3][1][..., None]))
    unc = None
    if s > 0:
        u_box = (np.full(3 * n, -s), np.full(3 * n, s))
        unc = dict(zip(_UNCERTAIN, lv["uncertain"](*box, u_box)))
        jm_c, jm_t = lv["mass"](*centre_args, (-e1, e1), (-e2, e2), u_zero)
        jm_h = _half(lv["mass_second"](*box, u_zero)[0])
        jm = tf.Form(jm_c, np.array([0, lay.diag[0]]), tuple(np.stack(x, axis=1) for x in zip(jm_t, jm_h)))
        hess = lv["mass_hessian"](*box, u_box)[0]
    mid_tick = time.perf_counter()
    mids = iv.Mids(None if refs is None else refs.mids)
    if refs is None:
        r0 = np.linalg.inv(0.5 * (nom["Mn"].c[0] + nom["Mn"].c[1]))
        r = (r0, tf.preconditioner(r0, nom["Mn"], lay))
        v_d = me.perron_weights(tf.inverse_defect(nom["Mn"], *r, lay, w, iv.Mids())[1])
    else:
        r, v_d = refs.r, refs.v_d
    p = tf.inverse(nom["Mn"], *r, v_d, lay, w, mids)
    if s > 0:
        first, widening = me.mass_coefficients(p, jm, hess, s, lay, w, mids)
        unc["E"] = iv.widen(first, widening)
        e_first, e_wide = me.blocks(first, n), me.blocks(widening, n)
        mid = np.where(np.isfinite(e_first[0] + e_first[1]), 0.5 * (e_first[0] + e_first[1]), 0.0)
        v = me.perron_weights(iv.sum_up(iv.mul_up_nonneg(iv.mag(me.blocks(unc["E"], n)), s), axis=1))
    else:
        mid, v = np.zeros((len(t_c), 3 * n, n, n)), np.ones((len(t_c), n))
    if refs is None:
        refs = _Plan(t_lo, t_hi, r, v_d, mid, v, mids.stored, len(t_lo), cache)
    y = me.b_bound(e_first, e_wide, s, refs.mid, refs.v) if s > 0 else np.zeros((len(t_c), n, n))
    delta = me.delta_bound(nom, unc, p, y, s, e3, u0, lay, w, mids)
    if seconds is not None:
        seconds["leaves"] += mid_tick - tick
        seconds["algebra"] += time.perf_counter() - mid_tick
    return y, delta, refs


def _centre_leaves(ctx: _Context, centre_args) -> dict:
    """The nominal leaves and their gradients at the slice centres and e = 0 (region-independent)."""
    n = ctx.model.n
    zero = (np.zeros(n), np.zeros(n))
    values = ctx.leaves["nominal"](*centre_args, zero, zero)
    grads = ctx.leaves["jacobian"](*centre_args, zero, zero)
    return {"c": values, "g": [_gradient(g, c[0].shape) for g, c in zip(grads, values)]}


def _half(a):
    """a / 2 (exact in binary floating point)."""
    return 0.5 * a[0], 0.5 * a[1]


def _gradient(g, shape):
    """Jacobian output (N, r c, V) of vec(X) -> gradient (N, V, r, c)."""
    n_box, (r, c) = shape[0], shape[1:]
    return tuple(x.transpose(0, 2, 1).reshape(n_box, -1, c, r).transpose(0, 1, 3, 2) for x in g)


def _quantities(y: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Per box, the quantities whose maxima are the bounds (larger = worse), (N, n + n^2 + n)."""
    return np.concatenate([np.diagonal(y, axis1=1, axis2=2), y.reshape(len(y), -1), delta], axis=1)


def _critical(values: np.ndarray, best: np.ndarray, active: np.ndarray) -> tuple:
    """(rows x quantities mask, row scores): boxes within 5 % of an active quantity's maximum (or
    not established), scored by their largest ratio to that maximum (inf: not established)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        finite = np.isfinite(best) & (best > 0)
        near = np.where(finite, values >= best - 0.05 * np.abs(best), ~np.isfinite(values)) & active
        ratio = np.where(finite, values / np.where(finite, best, 1.0), np.where(np.isfinite(values), 0.0, np.inf))
    return near, np.where(near, ratio, -np.inf).max(axis=1)


def _plan(ctx: _Context, s: float, budget: int) -> _Plan:
    """Time slices and references for scale s (cached): refinement on the zero region."""
    key = (s, budget)
    if key in ctx.plans:
        return ctx.plans[key]
    n, period = ctx.model.n, ctx.scenario.period
    zero = (np.zeros(n),) * 4
    edges = np.linspace(0.0, period, min(INITIAL_SLICES, budget) + 1)
    edges[0] = -1e-15
    y, delta, plan = _evaluate(ctx, _Plan(edges[:-1], edges[1:], *(None,) * 5, 0), zero, s, None)
    values = _quantities(y, delta)
    best, active = values.max(axis=0), np.ones(values.shape[1], bool)
    while plan.evaluated < budget and active.any():
        near, score = _critical(values, best, active)
        split = np.flatnonzero(near.any(axis=1))
        split = np.sort(split[np.argsort(-score[split], kind="stable")][: (budget - plan.evaluated) // 2])
        if split.size == 0:
            break
        complete = ~np.any(near & ~np.isin(np.arange(len(values)), split)[:, None], axis=0)
        t_mid = 0.5 * (plan.t_lo[split] + plan.t_hi[split])
        children = _Plan(np.concatenate([plan.t_lo[split], t_mid]), np.concatenate([t_mid, plan.t_hi[split]]),
                         *(None,) * 5, 0)
        cy, cd, child = _evaluate(ctx, children, zero, s, None)
        keep = np.setdiff1d(np.arange(len(plan.t_lo)), split)
        merged = [_merge(getattr(plan, a), getattr(child, a), keep) for a in _REFS]
        plan = _Plan(*merged[:-1], plan.evaluated + len(children.t_lo), merged[-1])
        unbounded = (~np.isfinite(values)).sum(axis=0)
        values = np.concatenate([values[keep], _quantities(cy, cd)])
        new_best = values.max(axis=0)
        with np.errstate(invalid="ignore"):
            active &= ~complete | np.where(np.isfinite(best), new_best < best - 1e-3 * np.abs(best),
                                           (~np.isfinite(values)).sum(axis=0) < unbounded)
        best = new_best
    ctx.plans[key] = plan
    return plan


def _merge(old, new, keep):
    """The per-box data of the kept boxes of ``old`` followed by ``new`` (arrays with the box axis
    first, nested in lists, tuples and dicts)."""
    if isinstance(old, dict):
        return {k: _merge(old[k], new[k], keep) for k in old}
    if isinstance(old, (list, tuple)):
        return type(old)(_merge(a, b, keep) for a, b in zip(old, new))
    return np.concatenate([old[keep], new])


def _samples(ctx: _Context, region, s: float, count: int, seed: int) -> tuple:
    """B (count, n, n) and delta_rest (count, n) in floats at random points of the region."""
    n = ctx.model.n
    if count <= 0:
        return np.zeros((0, n, n)), np.zeros((0, n))
    rng = np.random.default_rng(seed)

    def draw(half, size):
        x = rng.uniform(-1.0, 1.0, size)
        return np.where(rng.random(size) < 0.5, np.sign(x), x) * half

    t = rng.uniform(0.0, ctx.scenario.period, count)
    td = t if ctx.shared_time else rng.uniform(0.0, 2 * math.pi, count)
    e1, e2, e3, u0 = (draw(h, (count, n)) for h in region)
    b, delta = ctx.sample.map(count)(t[None], td[None], e1.T, e2.T, e3.T, u0.T, draw(s, (count, 3 * n)).T)
    return np.asarray(b).T.reshape(count, n, n).transpose(0, 2, 1), np.asarray(delta).T


def _result(y, delta, samples, plan: _Plan, s: float, ctx: _Context, seconds: dict, count: int) -> ModelBounds:
    n = ctx.model.n
    diag = np.diagonal(y, axis1=1, axis2=2).max(axis=0)
    b_lo = np.where(diag == 0, 1.0, np.nextafter(1.0 - diag, -np.inf))
    b_hi = np.where(diag == 0, 1.0, np.nextafter(1.0 + diag, np.inf))
    b_s, d_s = samples
    b_diag = np.diagonal(b_s, axis1=1, axis2=2)
    finite = bool(np.all(np.isfinite(y)) and np.all(np.isfinite(delta)))
    times = ("one time variable over [0, 2 pi]" if ctx.shared_time else
             f"trajectory time over [0, {ctx.scenario.period:g}] s and disturbance time over [0, 2 pi] independent")
    basis = (f"interval evaluation (outward rounding, Arb sin/cos) of the model's CasADi expressions on "
             f"{len(plan.t_lo)} time boxes ({times}) in first-order mean-value forms; parameter factors "
             f"|u| <= {s:g} x the file's half-widths in mean-value form; preconditioned inverse of M_nom; "
             "B = (I + E)^-1 by a weighted Neumann bound"
             + ("" if finite else "; NOT established on some boxes (+inf)"))
    empty = count == 0
    off = ~np.eye(n, dtype=bool)
    return ModelBounds(b_lo, b_hi, np.where(off, y.max(axis=0), 0.0), delta.max(axis=0),
                       np.full(n, np.nan) if empty else b_diag.min(axis=0),
                       np.full(n, np.nan) if empty else b_diag.max(axis=0),
                       np.where(off, np.abs(b_s).max(axis=0, initial=0.0), 0.0),
                       np.abs(d_s).max(axis=0, initial=0.0), finite, len(plan.t_lo), count, basis, seconds)

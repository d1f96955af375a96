"""Time slices of :mod:`.model_bounds`: the evaluation of one partition, and its choice.

**Evaluation** (:func:`evaluate`).  On a slice [t_lo, t_hi] with centre t_c and half-width r_0
(rounded up), the directions of the Taylor forms are tau = t - t_c (|tau| <= r_0), e1, e2 (the
region's half-widths); e3, u0 enter linearly (:mod:`.model_enclosure`).  Every nominal leaf X is
the second-order form c = X(t_c, 0), g = (D X, dX/de)(t_c, 0), h = the Hessian of X in
(tau, e1, e2) over the box, halved on the diagonal (:mod:`.model_leaves`).  This is Taylor's
theorem with the integral remainder along the segment s -> (t_c + s tau, s e):
phi(1) = phi(0) + phi'(0) + int_0^1 (1 - s) phi''(s) ds with phi'' = sum_vw H_vw d_v d_w, whose
values lie in the interval sum_vw [H_vw](box) d_v d_w, and int (1 - s) = 1/2.  It needs phi in C^1
with phi' absolutely continuous: the leaves depend on (q_d, dq_d) (and t_dist), the trajectories
are C^2 (the jerk jumps at the knots of the rehabilitation exercises), so D X is continuous and
D^2 X bounded, and the interval evaluation encloses both sides of a knot.  The Hessian at the
centre is region-independent, the one over the box is not; c and g are kept in the plan (cache).
dM/du (for B): c = [dM/du](t_c, E), g_tau = [D dM/du](t_c, E), h_tautau = [D^2 dM/du / 2](box)
(first e, then tau: X(t_c + tau, e) = X(t_c, e) + D X(t_c, e) tau + int (1 - s) D^2 X tau^2).
The u-Jacobians (mean value in u, |u_k| <= s): c = their interval at (t_c, E, U), g_tau = the
interval of their D over (box, U) (mean value in time).  ddq_d: ddq_d(t_c) + [dddq_d](slice) tau
(ddq_d is absolutely continuous with derivative dddq_d); dddq_d: its interval on the slice.

**Choice** (:func:`plan`), once per (model, scenario, flags, scale, budget), on the zero region:
``INITIAL_SHARE`` of the budget goes to an initial partition whose widths equidistribute
speed + mean speed, speed(t) = max_ij |(M_nom^-1 dM_nom/dt)_ij| on a float grid: where the
preconditioned mass matrix turns fast (joints of small inertia coupled to heavy ones) a
second-order form in time converges slowly, so the slices are narrower there.  The rest of the
budget bisects boxes within 5 % of a quantity's maximum (worst first), the quantities being the
bounds on the zero region and on the probe region ``PROBE`` (e3 = u0 = 0), while that maximum
still drops by 0.1 % per round.  Any partition of the period is valid; the choice only spends the
boxes where they are needed.  The slices and the per-box references (float preconditioner and its
affine part, Neumann weights, midpoints of the products, the centre leaves) do not depend on the
region and every step is inclusion-isotone (up to ties below 2^-79 between Arb's end values of
sin/cos): a larger region never gives a smaller bound.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ... import intervals as iv
from . import model_enclosure as me
from . import model_leaves as ml
from . import taylor_forms as tf

#: Share of the budget spent on the initial partition (the rest on bisections).
INITIAL_SHARE = 0.75
#: Probe region of the refinement: |e1_j| <= PROBE[0] rad, |e2_j| <= PROBE[1] rad/s (e3 = u0 = 0).
PROBE = (3e-3, 3e-2)
NOMINAL = ("Mn", "Mnd", "g0", "gs0", "gv0")
UNCERTAIN = ("JMd", "Jg", "Jgs", "Jgv")
_REFS = ("t_lo", "t_hi", "r", "v_d", "mid", "v", "mids", "cache")


@dataclass
class Plan:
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



def evaluate(ctx, boxes, region, s: float, refs, seconds=None, y_cap=None) -> tuple:
    """Per box: |B - I| <= y (N, n, n), |delta_rest| <= delta (N, n), the refs (made when refs is None)
    and, when the context keeps the velocity terms in e2, G (N, n, n) >= |M^-1 dg/d(dq)| (else None).
    ``y_cap`` (N, n, n): another bound of |B - I| on the same boxes and region (:mod:`.mass_ratio`);
    the elementwise minimum of both is used.

    Nominal leaves as second-order forms in (tau, e1, e2) (Taylor with the integral remainder,
    module docstring): c = X(t_c, 0), g = (D X, dX/de)(t_c, 0) (region-independent, kept in the
    plan's cache), h = the Hessian over the box (diagonal halved).  dM/du: c = [dM/du](t_c, E),
    g_tau = [D dM/du](t_c, E), h_tautau = [D^2 dM/du / 2](box).  ddq_d: ddq_d(t_c) + [dddq_d] tau;
    dddq_d and the u-Jacobians (mean value in u): their intervals on the box.
    """
    e1, e2, e3, u0 = region
    n, lv, lay = ctx.model.n, ctx.leaves, ctx.layout
    tick = time.perf_counter()
    t_c, w, traj_c, traj, centre_args, box = arguments(ctx, boxes, e1, e2)
    u_zero = (np.zeros(3 * n), np.zeros(3 * n))
    cache = _centre_leaves(ctx, centre_args) if refs is None else refs.cache
    nom = nominal_forms(ctx, cache, box)
    nom["ddq_d"] = tf.Form((traj_c[2][0][..., None], traj_c[2][1][..., None]), np.array([0]),
                           (traj[3][0][:, None, :, None], traj[3][1][:, None, :, None]))
    nom["dddq_d"] = tf.constant((traj[3][0][..., None], traj[3][1][..., None]))
    unc = None
    if s > 0:
        u_box = (np.full(3 * n, -s), np.full(3 * n, s))
        unc = {k: tf.Form(c, np.array([0]), (g[0][:, None], g[1][:, None])) for k, c, g in
               zip(UNCERTAIN, lv["uncertain"](*centre_args, (-e1, e1), (-e2, e2), u_box),
                   lv["uncertain_rate"](*box, u_box))}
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
        refs = Plan(boxes.t_lo, boxes.t_hi, r, v_d, mid, v, mids.stored, len(t_c), cache)
    y = me.b_bound(e_first, e_wide, s, refs.mid, refs.v) if s > 0 else np.zeros((len(t_c), n, n))
    if y_cap is not None:
        y = np.minimum(y, y_cap)
    split = ctx.velocity_in_e2
    delta = me.delta_bound(nom, unc, p, y, s, e3, u0, lay, w, mids, split)
    g = me.velocity_bound(nom, unc, p, y, s, lay, w, mids) if split else None
    if seconds is not None:
        seconds["leaves"] += mid_tick - tick
        seconds["algebra"] += time.perf_counter() - mid_tick
    return y, delta, refs, g


def arguments(ctx, boxes, e1, e2) -> tuple:
    """(t_c, weights w, trajectory at the centres, on the slices, the leaves' centre arguments and box
    arguments) of the time slices of ``boxes`` and the half-widths e1, e2 (n,)."""
    n, t_lo, t_hi = ctx.model.n, boxes.t_lo, boxes.t_hi
    t_c = 0.5 * (t_lo + t_hi)
    rad = np.column_stack([np.maximum(iv.up_cheap(t_c - t_lo), iv.up_cheap(t_hi - t_c)),
                           np.broadcast_to(np.concatenate([e1, e2]), (len(t_c), 2 * n))])
    w = ctx.layout.weights(rad)
    wide_td = (np.full_like(t_c, -1e-15), np.full_like(t_c, 2 * math.pi))
    traj_c = [(x[0][..., 0], x[1][..., 0]) for x in ctx.trajectory((t_c, t_c))]
    traj = [(x[0][..., 0], x[1][..., 0]) for x in ctx.trajectory((t_lo, t_hi))]
    centre_args = (*traj_c, (t_c, t_c) if ctx.shared_time else wide_td)
    box = (*traj, (t_lo, t_hi) if ctx.shared_time else wide_td, (-e1, e1), (-e2, e2))
    return t_c, w, traj_c, traj, centre_args, box


def nominal_forms(ctx, cache, box) -> dict:
    """The second-order forms of the nominal leaves (``NOMINAL``) on the boxes: centre values and
    gradients from ``cache``, the Hessian over ``box`` (diagonal halved)."""
    lay = ctx.layout
    halve = np.where(np.isin(lay.full[lay.V:], lay.diag), 0.5, 1.0)[None, :, None, None]
    nom = {}
    for k, c, g, h in zip(NOMINAL, cache["c"], cache["g"], ctx.leaves["hessian"](*box)):
        h = tuple(x * halve for x in _gradient(h, c[0].shape))
        nom[k] = tf.Form(c, lay.full, tuple(np.concatenate([a, b], axis=1) for a, b in zip(g, h)))
    return nom


def _centre_leaves(ctx, centre_args) -> dict:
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



def _initial_edges(ctx, count: int) -> np.ndarray:
    """``count`` slices of [0, period] (the first edge at -1e-15) whose widths equidistribute
    speed + its mean (:func:`.model_leaves.speed_function` on a float grid): narrow where M_nom
    turns fast.  Any partition is valid; this one only spends the slices where they are needed."""
    period = ctx.scenario.period
    grid = np.linspace(0.0, period, 64 * count + 1)
    speed = np.asarray(ml.speed_function(ctx.model, ctx.scenario).map(len(grid))(grid[None])).ravel()
    speed = np.where(np.isfinite(speed), speed, 0.0)
    weight = speed + speed.mean() + 1e-12
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (weight[1:] + weight[:-1]))])
    edges = np.interp(np.linspace(0.0, cum[-1], count + 1), cum, grid)
    edges[0], edges[-1] = -1e-15, period
    return edges


def _probe(n: int) -> tuple:
    """The probe region of the refinement (module docstring)."""
    return (np.full(n, PROBE[0]), np.full(n, PROBE[1]), np.zeros(n), np.zeros(n))


def _plan_values(ctx, boxes: Plan, s: float) -> tuple:
    """(quantities on the zero region and on the probe region (N, 2 Q), refs of the boxes)."""
    n = ctx.model.n
    y, delta, refs, _ = evaluate(ctx, boxes, (np.zeros(n),) * 4, s, None)
    yp, dp, _, _ = evaluate(ctx, refs, _probe(n), s, refs)
    return np.concatenate([_quantities(y, delta), _quantities(yp, dp)], axis=1), refs


def plan(ctx, s: float, budget: int) -> Plan:
    """Time slices and references for scale s (cached): refinement on the zero and probe regions."""
    key = (s, budget)
    if key in ctx.plans:
        return ctx.plans[key]
    edges = _initial_edges(ctx, max(8, int(INITIAL_SHARE * budget)))
    values, plan = _plan_values(ctx, Plan(edges[:-1], edges[1:], *(None,) * 5, 0), s)
    best, active = values.max(axis=0), np.ones(values.shape[1], bool)
    while plan.evaluated < budget and active.any():
        near, score = _critical(values, best, active)
        split = np.flatnonzero(near.any(axis=1))
        split = np.sort(split[np.argsort(-score[split], kind="stable")][: (budget - plan.evaluated) // 2])
        if split.size == 0:
            break
        complete = ~np.any(near & ~np.isin(np.arange(len(values)), split)[:, None], axis=0)
        t_mid = 0.5 * (plan.t_lo[split] + plan.t_hi[split])
        children = Plan(np.concatenate([plan.t_lo[split], t_mid]), np.concatenate([t_mid, plan.t_hi[split]]),
                         *(None,) * 5, 0)
        child_values, child = _plan_values(ctx, children, s)
        keep = np.setdiff1d(np.arange(len(plan.t_lo)), split)
        merged = [_merge(getattr(plan, a), getattr(child, a), keep) for a in _REFS]
        plan = Plan(*merged[:-1], plan.evaluated + len(children.t_lo), merged[-1])
        unbounded = (~np.isfinite(values)).sum(axis=0)
        values = np.concatenate([values[keep], child_values])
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



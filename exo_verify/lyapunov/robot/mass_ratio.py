"""Tight bounds of B = M^-1 M_nom by subdividing the parameter box (docs/robot_level.md, section 10).

B depends on the joint angles and the parameter factors u only.  On a sub-box U of the factors
with centre c and half-widths h (|u_k - c_k| <= h_k), let M_c = M(q; p(c)) and
B_c = M_c^-1 M_nom.  M(u) - M_c = sum_k J_k(xi) (u - c)_k (mean value in u, xi in U), so with
F = M_c^-1 (M(u) - M_c):  B = (I + F)^-1 B_c and

    B - I = (B_c - I) + ((I + F)^-1 - I) B_c,   |B - I| <= |B_c - I| + Yf |B_c|,

where Yf >= |(I + F)^-1 - I| is the bound of :func:`.model_enclosure.b_bound` for E = F, whose
first-order coefficients are M_c^-1 J_k(c) h_k and whose widening comes from the Hessian
d2M/du du over U (:func:`.model_enclosure.mass_coefficients` with the factors rescaled to
|w_k| <= 1, u = c + h w).  M_c is the nominal form of :mod:`.model_plan` plus the form of
M(q; p(c)) - M(q; p_nom); B_c is enclosed by the Taylor-form inverse of M_c.  The union of the
sub-boxes is the whole box |u_k| <= s, so the elementwise maximum over the sub-boxes bounds
|B - I| for every admissible parameter; it is computed once per (model, scenario, flags, scale,
budget) on the probe region |e1| <= ``E1``, and used for every region inside it.

**Subdivision.**  ``budget`` sub-box evaluations, deterministic: the sub-box with the largest
score (its bound weighted by the sensitivity of the small-gain spectral radius, the product of
the left and right Perron vectors of |B_ji| / b-_j) is bisected along the factor whose
first-order term weighs most in that score.
"""

from __future__ import annotations

import math

import numpy as np

from ... import intervals as iv
from . import model_enclosure as me
from . import model_plan as mp
from . import taylor_forms as tf

#: Probe half-width of e1 (rad) on which the tight bound is computed and below which it is used.
E1 = 1e-6
#: Default number of sub-box evaluations.
DEFAULT_BUDGET = 16
#: The bisection stops once the small-gain radius of the hull is below this.
RHO_TARGET = 0.5


def _scale_blocks(x, factors, n: int):
    """Interval (N, n, K n) with block k multiplied by factors[k] >= 0 (outward)."""
    f = np.repeat(np.asarray(factors, float), n)[None, None, :]
    return iv.down_cheap(x[0] * f), iv.up_cheap(x[1] * f)


def _sub_box(ctx, args, nom_mn, lo, hi, lay, w):
    """(|B - I| bound (N, n, n), per-factor first-order weights (N, K, n, n)) on the sub-box
    [lo, hi] of the factors: centre c its float midpoint, half-widths h >= |u - c| (rounded up)."""
    lv, n = ctx.leaves, ctx.model.n
    c = 0.5 * lo + 0.5 * hi
    h = np.maximum(iv.up_cheap(hi - c), iv.up_cheap(c - lo))
    centre_args, box, e_box = args
    cc = (c, c)
    s_c, s_t = lv["mass_shift"](*centre_args, *e_box, cc)
    s_h = lv["mass_shift_second"](*box, cc)[0]
    shift = tf.Form(s_c, np.array([0, lay.diag[0]]),
                    tuple(np.stack(x, axis=1) for x in zip(s_t, (0.5 * s_h[0], 0.5 * s_h[1]))))
    m_c = tf.add(nom_mn, shift)
    mids = iv.Mids()
    r0 = np.linalg.inv(0.5 * (m_c.c[0] + m_c.c[1]))
    rv = tf.preconditioner(r0, m_c, lay)
    v_d = me.perron_weights(tf.inverse_defect(m_c, r0, rv, lay, w, iv.Mids())[1])
    p_c = tf.inverse(m_c, r0, rv, v_d, lay, w, mids)
    b_c = tf.enclose(tf.solve(p_c, nom_mn, lay, w, mids), lay, w)
    jm_c, jm_t = lv["mass"](*centre_args, *e_box, cc)
    jm_h = lv["mass_second"](*box, cc)[0]
    jm_c, jm_t = _scale_blocks(jm_c, h, n), _scale_blocks(jm_t, h, n)
    jm_h = _scale_blocks((0.5 * jm_h[0], 0.5 * jm_h[1]), h, n)
    jm = tf.Form(jm_c, np.array([0, lay.diag[0]]), tuple(np.stack(x, axis=1) for x in zip(jm_t, jm_h)))
    k = len(h)
    hess = lv["mass_hessian"](*box, (lo, hi))[0]
    outer = np.repeat(np.outer(h, h).ravel(), n)[None, None, :]
    hess = (iv.down_cheap(hess[0] * outer), iv.up_cheap(hess[1] * outer)) if k else hess
    first, widening = me.mass_coefficients(p_c, jm, hess, 1.0, lay, w, mids)
    e_first, e_wide = me.blocks(first, n), me.blocks(widening, n)
    mid = np.where(np.isfinite(e_first[0] + e_first[1]), 0.5 * (e_first[0] + e_first[1]), 0.0)
    v = me.perron_weights(iv.sum_up(iv.mag(e_first), axis=1))
    y_f = me.b_bound(e_first, e_wide, 1.0, mid, v)
    eye = iv.eye_like(b_c[0])
    b_mag = iv.mag(b_c)
    lin = tf.sum_up_fast(iv.mag(tf.matmul((e_first[0], e_first[1]), (b_c[0][:, None], b_c[1][:, None]), mids)),
                         axis=1)
    f_bc = iv.add_up_nonneg(lin, iv.matmul_up(tf.sum_up_fast(e_wide, axis=1), b_mag))
    y = iv.add_up_nonneg(iv.mag(iv.sub(b_c, (eye, eye))), iv.add_up_nonneg(f_bc, iv.matmul_up(y_f, f_bc)))
    y = np.minimum(y, iv.add_up_nonneg(iv.mag(iv.sub(b_c, (eye, eye))), iv.matmul_up(y_f, b_mag)))
    return np.where(np.isnan(y), np.inf, y), iv.mag(e_first)


def _sensitivity(y: np.ndarray) -> np.ndarray:
    """(n, n) weights: l_j r_i of the Perron vectors of A = Y_off / (1 - Y_diag), plus the diagonal
    (through b-: dA_ji / dY_jj = A_ji / (1 - Y_jj))."""
    n = y.shape[0]
    d = np.diagonal(y)
    off = np.where(np.eye(n, dtype=bool), 0.0, y)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = off / np.maximum(1.0 - d, 1e-12)[:, None]
    a = np.where(np.isfinite(a), a, 1e6) + 1e-9
    r, left = me.perron_weights(a[None])[0], me.perron_weights(a.T[None])[0]
    sens = np.outer(left, r) / np.maximum(1.0 - d, 1e-12)[:, None]
    sens[np.diag_indices(n)] = (left * (a @ r)) / np.maximum(1.0 - d, 1e-12)
    return sens


def spectral_radius(y: np.ndarray) -> float:
    """rho(A), A_ji = Y_ji / (1 - Y_jj) (i != j), for a bound Y (n, n) of |B - I|: the small-gain
    matrix of the b- and |B_ji| bounds (inf where some Y_jj >= 1 or an entry is not finite)."""
    n = y.shape[0]
    d = np.diagonal(y)
    if not (np.all(np.isfinite(y)) and np.all(d < 1.0)):
        return math.inf
    a = np.where(np.eye(n, dtype=bool), 0.0, y) / (1.0 - d)[:, None]
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def mass_ratio_bound(ctx, plan, s: float, budget: int = DEFAULT_BUDGET):
    """Y (N, n, n) >= |B - I| on every time box of ``plan``, for |e1| <= ``E1`` and every |u_k| <= s
    (module docstring), or None when the whole factor box already gives a small-gain radius below
    ``RHO_TARGET`` (then the bounds of :mod:`.model_plan` are used unchanged); cached in the
    context per (s, budget)."""
    key = ("mass_ratio", s, budget)
    if key not in ctx.plans:
        whole = _evaluator(ctx, plan)
        k = 3 * ctx.model.n
        root = (np.full(k, -float(s)), np.full(k, float(s)))
        y, first = whole(*root)
        if spectral_radius(y.max(axis=0)) < RHO_TARGET:
            ctx.plans[key] = None
        else:
            ctx.plans[key] = _subdivide(whole, root, (y, first), budget)
    return ctx.plans[key]


def _evaluator(ctx, plan):
    """(lo, hi) -> :func:`_sub_box` on the plan's time slices at the probe region |e1| <= E1, e2 = 0."""
    n = ctx.model.n
    e1, e2 = np.full(n, E1), np.zeros(n)
    _, w, _, _, centre_args, box = mp.arguments(ctx, plan, e1, e2)
    nom_mn = mp.nominal_forms(ctx, plan.cache, box)["Mn"]
    args = (centre_args, box, ((-e1, e1), (-e2, e2)))

    def evaluate(lo, hi):
        return _sub_box(ctx, args, nom_mn, lo, hi, ctx.layout, w)

    return evaluate


def _subdivide(evaluate, root, root_result, budget: int) -> np.ndarray:
    """The bisection of the factor box ``root`` (module docstring): at most ``budget`` sub-boxes
    evaluated (the root's result given), stopping once the hull's small-gain radius is below
    ``RHO_TARGET``; returns the hull (N, n, n) over the sub-boxes."""
    boxes, results = [root], [root_result]
    while len(results) + 2 <= budget:
        worst = np.array([r[0].max(axis=0) for r in results])
        hull = worst.max(axis=0)
        if spectral_radius(hull) < RHO_TARGET:
            break
        sens = _sensitivity(np.where(np.isfinite(hull), hull, 1e6))
        score = [float(np.sum(sens * np.where(np.isfinite(q), q, 1e6))) for q in worst]
        i = int(np.argmax(score))
        lo, hi = boxes.pop(i)
        _, first = results.pop(i)
        j = int(np.argmax(np.einsum("nkab,ab->k", np.where(np.isfinite(first), first, 1e6), sens)))
        cut = 0.5 * lo[j] + 0.5 * hi[j]
        for a, b in ((lo[j], cut), (cut, hi[j])):
            lo2, hi2 = lo.copy(), hi.copy()
            lo2[j], hi2[j] = a, b
            boxes.append((lo2, hi2))
            results.append(evaluate(lo2, hi2))
    return np.max([r[0] for r in results], axis=0)

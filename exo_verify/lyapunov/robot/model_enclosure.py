"""Interval matrix algebra of :mod:`.model_bounds`: M_nom^-1, B and delta_rest from the leaf forms.

Interval matrices are pairs ``(lo, hi)`` of arrays (N, r, c), one per box; magnitude bounds are
arrays >= 0.  All arithmetic is outward-rounded (:mod:`exo_verify.intervals`); sums and products
of magnitude bounds are rounded up and keep exact zeros (zero uncertainty gives zero coupling).
The quantities of the region's state are second-order Taylor forms in (time, e1, e2) with
interval coefficients (:mod:`.taylor_forms`: products, ranges, the inverse M_nom^-1 = Z R);
products are midpoint-radius with midpoints recorded on a box's region-independent reference
evaluation (:class:`~exo_verify.intervals.Mids`), which makes every bound isotone in the region.

**Neumann bound with weights** (``intervals.neumann_upper``).  For T >= 0, v > 0 and
lam >= max_a (T v)_a / v_a, lam < 1: T^m v <= lam^m v, so (T^m)_bi <= lam^m v_b / v_i and
sum_{m>=2} T^m <= (T^2 v)_j / (v_i (1 - lam)) elementwise; with T = A^K,
sum_m A^m = (sum_{m<K} A^m)(I + T + sum_{m>=2} T^m).  Fixed weights make X non-decreasing in A.

**B** (:func:`b_bound`).  Delta M = M(q; p(u)) - M(q; p_nom) = sum_k J_k(xi) u_k (mean-value
theorem in u, |u_k| <= s) and J_k(xi) = J_k(0) + sum_l H_kl(xi') xi_l (H = d2M/du du), so
E = M_nom^-1 Delta M = E1 + E2, E1 = sum_k E_k u_k, E_k = M_nom^-1 J_k(0) (enclosed by the range
of the form Z (R J_k), J_k a form in time), |E2| <= E2h = sum_kl |M_nom^-1 H_kl| s^2
(:func:`mass_coefficients`).  M = M_nom (I + E), B = M^-1 M_nom = (I + E)^-1.
Eh = sum_k |E_k| s + E2h >= |E|; X >= sum_m Eh^m gives |B| <= X.
B = I - E + E^2 B gives |B - (I - E)| <= Q |B|, Q >= |E^2|: Q = min(Eh Eh, s^2 Qb + the E2 terms),
Qb = sum_k |E_k^2| + sum_{k<l} |E_k E_l + E_l E_k| (:func:`quadratic_bracket`: E1^2 = sum_k E_k^2
u_k^2 + sum_{k<l} (E_k E_l + E_l E_k) u_k u_l, signs kept).  R1 = Q X, R2 = Q (I + Eh + R1)
(|B| <= I + |E| + R1): |B - I| <= Y = Eh + min(R1, R2), so B_jj in [1 - Y_jj, 1 + Y_jj],
|B_ji| <= Y_ji.  This is the suggested ||B - (I - E)|| <= rho^2 / (1 - rho) made elementwise with a
weighted norm; it holds when rho(Eh) < 1 although ||E||_inf reaches 3 on the shipped robot at
the file's +-10 %.

**Midpoint-radius products** (``intervals.matmul``, :func:`quadratic_bracket`): a in <ma, ra>,
b in <mb, rb>: |ab - ma mb| <= |ma| rb + ra (|mb| + rb); |fl(ma mb) - ma mb| <= gamma_k |ma||mb|
(any order, FMA or not, gamma_k = k u / (1 - k u), u = 2^-53); sums of non-negative floats
(< 300 roundings deep) are covered by the factor 1 + 1e-12 and 1e-300 (underflow).

**delta_rest** (:func:`delta_bound`), formula (D) of :mod:`.model_bounds` as a nominal part plus a
perturbation.  P = M_nom^-1, A = P g_v,nom, a = P g_nom, q0 = P (M_nom' a - g_s,nom - g_v,nom ddq_d)
and f0 = q0 - dddq_d are forms (q0 = c1 - A ddq_d with c1 = P (M_nom' P g_nom - g_s,nom) in one
solve, so that the second-order terms of the whole nominal part cancel as the exact ones do;
ddq_d is the form ddq_d(t_c) + [dddq_d](slice) tau, dddq_d its interval on the slice).  O(s):
dKA = sum_k |P (M_nom' E_k - J'_k - Jv_k)| s (>= |M_nom^-1 (K - Delta g_v)|),
dA = sum_k |P Jv_k| s, dc2 = sum_k |P (M_nom' P Jg_k - Js_k)| s (>= |c2|,
c2 = P (M_nom' P Delta g - Delta g_s)), with the u-Jacobians J'_k, Jv_k, Jg_k, Js_k intervals
over the box and |u| <= s; Bm = B - I (|Bm| <= Y), W = ddq_d + e3:
delta_rest = f0 - A (e3 + u0) + pert, pert = c2 + (dK - dA) W - dA B u0 - A Bm u0 + Bm bracket,
bracket = (f0 + dddq_d) - A e3 + c2 + (dK - dA) W - (A + dA) B u0.  Hence
|delta_rest| <= |f0| + |A| (e3 + u0) + dc2 + dKA |W| + dA (I + Y) u0 + |A| Y u0 + Y |bracket|
(at s = 0: |f0| + |A| (e3 + u0), and Y = 0).
"""

from __future__ import annotations

import numpy as np

from ... import intervals as iv
from . import taylor_forms as tf


def perron_weights(a: np.ndarray) -> np.ndarray:
    """Positive weights v (N, n) near the Perron vector of a >= 0 (float; any v > 0 is valid)."""
    v = np.ones(a.shape[:-1])
    m = np.where(np.isfinite(a), a, 0.0)
    m = m + 1e-6 * (m.max(axis=(-2, -1), keepdims=True) + 1e-300)
    for _ in range(60):
        w = (m @ v[..., None])[..., 0]
        v = w / w.max(axis=-1, keepdims=True)
    return np.maximum(np.where(np.isfinite(v) & (v > 0), v, 1.0), 1e-3)



# --- B and delta_rest -----------------------------------------------------------------------------

def blocks(a, n: int):
    """(N, n, K n) horizontal blocks -> (N, K, n, n) (an interval pair or one array)."""
    if isinstance(a, tuple):
        return tuple(blocks(x, n) for x in a)
    return a.reshape(a.shape[0], n, -1, n).transpose(0, 2, 1, 3)


def block_spread(x, s: float, n: int) -> np.ndarray:
    """sum_k |X_k| s (N, n, n), X_k the blocks of x (N, n, K n): half-width of sum_k X_k u_k."""
    return tf.sum_up_fast(iv.mul_up_nonneg(iv.mag(blocks(x, n)), s), axis=1)


def quadratic_bracket(mid: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """Upper bound of sum_k |E_k^2| + sum_{k<l} |E_k E_l + E_l E_k| for E_k in <mid_k, rad_k>
    (mid, rad: (N, K, n, n); returns (N, n, n)); see the module docstring."""
    n_box, k, n, _ = mid.shape

    def pairs(x, y):            # [N, k, a, l, c] = (x_k y_l)_ac
        left = x.reshape(n_box, k * n, n)
        right = y.transpose(0, 2, 1, 3).reshape(n_box, n, k * n)
        return (left @ right).reshape(n_box, k, n, k, n)

    def swap(b):
        return b.transpose(0, 3, 2, 1, 4)

    am = np.abs(mid)
    prod, absprod = pairs(mid, mid), pairs(am, am)
    rad_terms = pairs(am, rad) + pairs(rad, am + rad)
    gamma = 2 * n * 2.0 ** -53 / (1 - 2 * n * 2.0 ** -53) * 1.01
    total = np.abs(prod + swap(prod)) + gamma * (absprod + swap(absprod)) + rad_terms + swap(rad_terms)
    return iv.up_cheap(0.5 * total.sum(axis=(1, 3)) * (1.0 + 1e-12) + 1e-300)


def mass_coefficients(p, jm: tf.Form, hess, s: float, lay: tf.Layout, w: np.ndarray, mids: iv.Mids) -> tuple:
    """(first, widening), both (N, n, K n): M_nom^-1 dM/du_k(xi) lies in first_k +- widening_k
    with first_k = M_nom^-1 dM/du_k(0) and widening_k = |Z| sum_l |R(d) H_kl| s, where
    |R(d) H| <= |R0 H| + (sum_v |R_v| r_v) |H|.  jm: form of dM/du
    at u = 0; hess: interval (N, n, K K n) of H_kl = d2M/du_k du_l over the box and |u| <= s."""
    n, k = jm.c[0].shape[1], jm.c[0].shape[2] // jm.c[0].shape[1]
    z, r, _ = p
    first = tf.solve_range(p, jm, lay, w, mids)
    r0, r_lin = r.c[0], tf.spread(r, w)
    rh = iv.add_up_nonneg(iv.mag(tf.matmul((r0, r0), hess, mids)), tf.matmul_up_fast(r_lin, iv.mag(hess)))
    rh = rh.reshape(len(r0), n, k, k * n)
    return first, tf.matmul_up_fast(tf.magnitude(z, lay, w), tf.sum_up_fast(iv.mul_up_nonneg(rh, s), axis=2))


def b_bound(first, widening: np.ndarray, s: float, mid: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Y (N, n, n) with |B - I| <= Y (module docstring) from the blocks (N, K, n, n) of
    :func:`mass_coefficients`; mid: region-independent midpoints of first; +inf where rho(Eh) < 1
    is not shown.  |E1 E2 + E2 E1 + E2^2| <= Eh1 E2h + E2h (Eh1 + E2h)."""
    eh1 = iv.sum_up(iv.mul_up_nonneg(iv.mag(first), s), axis=1)
    e2h = iv.sum_up(iv.mul_up_nonneg(widening, s), axis=1)
    eh = iv.add_up_nonneg(eh1, e2h)
    x = iv.neumann_upper(eh, v)
    radius = np.maximum(iv.up_cheap(first[1] - mid), iv.up_cheap(mid - first[0]))
    q1 = iv.mul_up_nonneg(quadratic_bracket(mid, radius), iv.mul_up_nonneg(s, s))
    q12 = iv.add_up_nonneg(iv.matmul_up(eh1, e2h), iv.matmul_up(e2h, iv.add_up_nonneg(eh1, e2h)))
    q = np.minimum(iv.matmul_up(eh, eh), iv.add_up_nonneg(q1, q12))
    r1 = iv.matmul_up(q, x)
    r2 = iv.matmul_up(q, iv.add_up_nonneg(iv.add_up_nonneg(iv.eye_like(eh), eh), r1))
    y = iv.add_up_nonneg(eh, np.minimum(r1, r2))
    return np.where(np.isnan(y), np.inf, y)


def delta_bound(nom: dict, unc, p, y: np.ndarray, s: float, e3, u0, lay: tf.Layout, w: np.ndarray,
                mids: iv.Mids, velocity_in_e2: bool = False) -> np.ndarray:
    """Upper bound (N, n) of |delta_rest| (module docstring).  nom: forms of the nominal leaves and
    of ddq_d, dddq_d; unc: intervals of the u-Jacobian leaves and E (None at s = 0);
    p: M_nom^-1 from :func:`.taylor_forms.inverse`; y: |B - I| <= y; e3, u0: half-widths (n,).
    With ``velocity_in_e2`` the leaves g, g_s are those at the desired velocity (g_s the whole
    derivative of g^) and the g_v terms are absent: (D) with g_v = 0 (docs/robot_level.md, 9)."""
    if velocity_in_e2:
        return _delta_bound_velocity(nom, unc, p, y, s, e3, lay, w, mids)
    n = y.shape[-1]
    mnd = nom["Mnd"]

    def mul(a, b):
        return tf.mul(a, b, lay, w, mids)

    def inv(b):
        return tf.solve(p, b, lay, w, mids)

    def mag(f):
        return tf.magnitude(f, lay, w)

    def mv(a, x):
        return iv.matmul_up(a, np.broadcast_to(x, y.shape[:-1])[..., None])[..., 0]

    a_nom = inv(nom["gv0"])
    y2 = tf.sub(tf.sub(mul(mnd, inv(nom["g0"])), nom["gs0"]), mul(nom["gv0"], nom["ddq_d"]))
    q0 = inv(y2)
    f0 = mag(tf.sub(q0, nom["dddq_d"]))[..., 0]
    a_mag = mag(a_nom)
    bound = iv.add_up_nonneg(f0, mv(a_mag, iv.add_up_nonneg(e3, u0)))
    if unc is not None:
        q0 = mag(q0)[..., 0]
        mnd_r = tf.enclose(mnd, lay, w)

        def sr(x):
            return tf.solve_range(p, x if isinstance(x, tf.Form) else tf.constant(x), lay, w, mids)

        jmd, jgv, jgs = (tf.enclose(unc[k], lay, w) for k in ("JMd", "Jgv", "Jgs"))
        k_part = iv.sub(iv.sub(tf.matmul(mnd_r, unc["E"], mids), jmd), jgv)
        d_ka = block_spread(sr(k_part), s, n)
        d_a = block_spread(sr(unc["Jgv"]), s, n)
        c2 = iv.sub(tf.matmul(mnd_r, sr(unc["Jg"]), mids), jgs)
        d_c2 = tf.sum_up_fast(iv.mul_up_nonneg(iv.mag(sr(c2)), s), axis=2)
        w_mag = iv.add_up_nonneg(mag(nom["ddq_d"])[..., 0], e3)
        b_abs = iv.add_up_nonneg(iv.eye_like(y), y)
        first = iv.add_up_nonneg(d_c2, iv.add_up_nonneg(mv(d_ka, w_mag), mv(iv.matmul_up(d_a, b_abs), u0)))
        bracket = iv.add_up_nonneg(iv.add_up_nonneg(q0, mv(a_mag, e3)),
                                   iv.add_up_nonneg(first, mv(iv.matmul_up(a_mag, b_abs), u0)))
        pert = iv.add_up_nonneg(first, iv.add_up_nonneg(mv(iv.matmul_up(a_mag, y), u0), mv(y, bracket)))
        bound = iv.add_up_nonneg(bound, pert)
    return np.where(np.isnan(bound), np.inf, bound)


def _delta_bound_velocity(nom: dict, unc, p, y: np.ndarray, s: float, e3, lay: tf.Layout, w: np.ndarray,
                          mids: iv.Mids) -> np.ndarray:
    """(D) with g_v = 0 and g, g_s at the desired velocity: delta_rest = f0 + pert, f0 = q0 - dddq_d,
    q0 = P (M_nom' P g^ - g^'), pert = c2 + dK W + Bm (q0 + c2 + dK W), dK = M_nom' E - Delta M'."""
    n = y.shape[-1]
    mnd = nom["Mnd"]

    def inv(b):
        return tf.solve(p, b, lay, w, mids)

    q0 = inv(tf.sub(tf.mul(mnd, inv(nom["g0"]), lay, w, mids), nom["gs0"]))
    bound = tf.magnitude(tf.sub(q0, nom["dddq_d"]), lay, w)[..., 0]
    if unc is not None:
        q0 = tf.magnitude(q0, lay, w)[..., 0]
        mnd_r = tf.enclose(mnd, lay, w)

        def sr(x):
            return tf.solve_range(p, x if isinstance(x, tf.Form) else tf.constant(x), lay, w, mids)

        jmd, jgs = (tf.enclose(unc[k], lay, w) for k in ("JMd", "Jgs"))
        d_k = block_spread(sr(iv.sub(tf.matmul(mnd_r, unc["E"], mids), jmd)), s, n)
        c2 = iv.sub(tf.matmul(mnd_r, sr(unc["Jg"]), mids), jgs)
        d_c2 = tf.sum_up_fast(iv.mul_up_nonneg(iv.mag(sr(c2)), s), axis=2)
        w_mag = iv.add_up_nonneg(tf.magnitude(nom["ddq_d"], lay, w)[..., 0], e3)
        first = iv.add_up_nonneg(d_c2, iv.matmul_up(d_k, w_mag[..., None])[..., 0])
        bracket = iv.add_up_nonneg(q0, first)
        pert = iv.add_up_nonneg(first, iv.matmul_up(y, bracket[..., None])[..., 0])
        bound = iv.add_up_nonneg(bound, pert)
    return np.where(np.isnan(bound), np.inf, bound)


def velocity_bound(nom: dict, unc, p, y: np.ndarray, s: float, lay: tf.Layout, w: np.ndarray,
                   mids: iv.Mids) -> np.ndarray:
    """G (N, n, n) >= |M^-1 dg/d(dq)| over the box: M^-1 = B M_nom^-1, dg/d(dq) = g_v,nom + Delta g_v,
    so |M^-1 g_v| <= (I + |B - I|) (|M_nom^-1 g_v,nom| + sum_k |M_nom^-1 Jv_k| s)."""
    n = y.shape[-1]
    g = tf.magnitude(tf.solve(p, nom["gv0"], lay, w, mids), lay, w)
    if unc is not None:
        d_a = block_spread(tf.solve_range(p, unc["Jgv"], lay, w, mids), s, n)
        g = iv.add_up_nonneg(g, d_a)
    out = iv.matmul_up(iv.add_up_nonneg(iv.eye_like(y), y), g)
    return np.where(np.isnan(out), np.inf, out)

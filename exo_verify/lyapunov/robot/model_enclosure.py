"""Interval matrix algebra of :mod:`.model_bounds`: first-order forms, inverses, B, delta_rest.

Interval matrices are pairs ``(lo, hi)`` of arrays (N, r, c), one per box; magnitude bounds are
arrays >= 0.  All arithmetic is outward-rounded (:mod:`exo_verify.intervals`); sums and products
of magnitude bounds are rounded up and keep exact zeros (zero uncertainty gives zero coupling).
Products are in midpoint-radius form (:func:`matmul`) with midpoints recorded on a box's
region-independent reference evaluation (:class:`Mids`), which makes every bound isotone in the
region.

**Forms.**  On a box with centre x_c and radii r_v (v = 0 the time, then e1_1..e1_n, e2_1..e2_n) a
quantity X is enclosed as X(x) in c + sum_v g_v d_v, |d_v| <= r_v (c, g_v intervals, each valid
for every x with coefficients chosen inside them; the leaves come from Taylor's theorem, see
:mod:`.model_bounds`).  Product: (a + sum a_v d_v)(b + sum b_v d_v) = ab + sum (a b_v + a_v b) d_v
+ S, S = (sum a_v d_v)(sum b_v d_v) in [a_0 b_0][0, r_0^2] + sum_e |a_0 b_e + a_e b_0| r_0 r_e
+- (sum_e |a_e| r_e)(sum_e |b_e| r_e) (:func:`second_order`; signed products keep the
cancellations that make M_nom^-1 well-behaved over a time slice).  The range of a form is
c + sum_v g_v [-r_v, r_v].

**Inverse** (:func:`form_inverse`).  R a float matrix, R M = I + G, G = sum_v G_v d_v - D0
(D0 = I - R m_c, G_v = R m_v), |G| <= Gh = |D0| + sum_v |G_v| r_v.  If X >= sum_k Gh^k
(:func:`neumann_upper`; this proves rho(G) < 1, so R M is invertible),
(I + G)^-1 = I - G + G^2 - G^3 (I + G)^-1 with G^2 enclosed by S plus the D0 terms, and
|G^3 (I + G)^-1| <= |G^2| |G (I + G)^-1| <= |G^2| Gh X.  M^-1 = Z R with Z = (I + G)^-1 kept
apart, so that Z's remainders act on the well-scaled R X (:func:`apply_inverse`).

**Neumann bound with weights** (:func:`neumann_upper`).  For T >= 0, v > 0 and
lam >= max_a (T v)_a / v_a, lam < 1: T^m v <= lam^m v, so (T^m)_bi <= lam^m v_b / v_i and
sum_{m>=2} T^m <= (T^2 v)_j / (v_i (1 - lam)) elementwise; with T = A^K,
sum_m A^m = (sum_{m<K} A^m)(I + T + sum_{m>=2} T^m).  Fixed weights make X non-decreasing in A.

**B** (:func:`b_bound`).  Delta M = M(q; p(u)) - M(q; p_nom) = sum_k J_k(xi) u_k (mean-value
theorem in u, |u_k| <= s) and J_k(xi) = J_k(0) + sum_l H_kl(xi') xi_l (H = d2M/du du), so
E = M_nom^-1 Delta M = E1 + E2, E1 = sum_k E_k u_k, E_k = M_nom^-1 J_k(0) (first-order forms in
time), |E2| <= E2h = sum_kl |M_nom^-1 H_kl| s^2 (:func:`mass_coefficients`).  M = M_nom (I + E),
B = M^-1 M_nom = (I + E)^-1.  Eh = sum_k |E_k| s + E2h >= |E|; X >= sum_m Eh^m gives |B| <= X.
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
perturbation.  P = M_nom^-1, A = P g_v,nom, c1 = P (M_nom' P g_nom - g_s,nom),
f0 = c1 - dddq_d - A ddq_d (forms); O(s): dKA = sum_k |P (M_nom' E_k - J'_k - Jv_k)| s
(>= |M_nom^-1 (K - Delta g_v)|), dA = sum_k |P Jv_k| s, dc2 = sum_k |P (M_nom' P Jg_k - Js_k)| s
(>= |c2|, c2 = P (M_nom' P Delta g - Delta g_s)), Bm = B - I (|Bm| <= Y), W = ddq_d + e3:
delta_rest = f0 - A (e3 + u0) + pert, pert = c2 + (dK - dA) W - dA B u0 - A Bm u0 + Bm bracket,
bracket = (f0 + dddq_d) - A e3 + c2 + (dK - dA) W - (A + dA) B u0.  Hence
|delta_rest| <= |f0| + |A| (e3 + u0) + dc2 + dKA |W| + dA (I + Y) u0 + |A| Y u0 + Y |bracket|.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ... import intervals as iv
from ...simulate.disturbance import disturbance_expr
from ...simulate.scenarios import Scenario
from ...symbolic_model import parameters


def perron_weights(a: np.ndarray) -> np.ndarray:
    """Positive weights v (N, n) near the Perron vector of a >= 0 (float; any v > 0 is valid)."""
    v = np.ones(a.shape[:-1])
    m = np.where(np.isfinite(a), a, 0.0)
    m = m + 1e-6 * (m.max(axis=(-2, -1), keepdims=True) + 1e-300)
    for _ in range(60):
        w = (m @ v[..., None])[..., 0]
        v = w / w.max(axis=-1, keepdims=True)
    return np.maximum(np.where(np.isfinite(v) & (v > 0), v, 1.0), 1e-3)


# --- first-order forms: (c, g), c interval (N, r, k), g interval (N, V, r, k) or None -------------

def spread(g, rad: np.ndarray) -> np.ndarray:
    """sum_v |g_v| r_v (N, r, k) for a gradient g (N, V', r, k) and radii rad (N, V), V' <= V
    (a gradient may stop after the time direction: the others are then 0)."""
    if g[0].shape[1] == 0:
        return np.zeros(g[0].shape[:1] + g[0].shape[2:])
    return iv.sum_up(iv.mul_up_nonneg(iv.mag(g), rad[:, :g[0].shape[1], None, None]), axis=1)


def form_range(f, rad: np.ndarray):
    """Interval enclosure c + sum_v g_v [-r_v, r_v] of a form."""
    c, g = f
    return c if g is None else iv.widen(c, spread(g, rad))


def _padded(a, b) -> tuple:
    """Two gradients padded with zeros to the same number of directions."""
    va, vb = a[0].shape[1], b[0].shape[1]
    if va == vb:
        return a, b

    def pad(g, extra):
        z = np.zeros(g[0].shape[:1] + (extra,) + g[0].shape[2:])
        return tuple(np.concatenate([x, z], axis=1) for x in g)
    return (pad(a, vb - va), b) if va < vb else (a, pad(b, va - vb))


def form_sub(a, b):
    """a - b for forms (either gradient may be None)."""
    g = a[1] if b[1] is None else (iv.neg(b[1]) if a[1] is None else iv.sub(*_padded(a[1], b[1])))
    return iv.sub(a[0], b[0]), g


def _batch(c):
    return c[0][:, None], c[1][:, None]     # (N, r, k) -> (N, 1, r, k): one for every direction


def _parts(g):
    """(time gradient (N, r, k), the other gradients (N, V-1, r, k)) of a gradient (intervals)."""
    return (g[0][:, 0], g[1][:, 0]), (g[0][:, 1:], g[1][:, 1:])


def times_square(a, rad: np.ndarray):
    """a tau^2 for |tau| <= r_0: a [0, H] with H >= r_0^2."""
    h2 = iv.mul_up_nonneg(rad[:, 0], rad[:, 0])[:, None, None]
    return np.minimum(iv.down_cheap(a[0] * h2), 0.0), np.maximum(iv.up_cheap(a[1] * h2), 0.0)


def second_order(a, b, rad: np.ndarray, mids: iv.Mids):
    """Enclosure of (sum_v a_v d_v)(sum_w b_w d_w) for gradients a, b (v = 0 the time, |d_v| <= r_v):
    [a_0 b_0] [0, r_0^2] + sum_e |a_0 b_e + a_e b_0| r_0 r_e  (signed products where the time enters)
    +- (sum_e |a_e| r_e)(sum_e |b_e| r_e)."""
    (at, ae), (bt, be) = _parts(a), _parts(b)
    tt = times_square(iv.matmul(at, bt, mids), rad)
    crosses = ([iv.matmul(_batch(at), be, mids)] if be[0].shape[1] else []) + \
              ([iv.matmul(ae, _batch(bt), mids)] if ae[0].shape[1] else [])
    if not crosses:
        return tt
    cross = crosses[0] if len(crosses) == 1 else iv.add_cheap(*_padded(*crosses))
    rest = iv.add_up_nonneg(spread(cross, iv.mul_up_nonneg(rad[:, :1], rad[:, 1:])),
                            iv.matmul_up(spread(ae, rad[:, 1:]), spread(be, rad[:, 1:])))
    return iv.widen(tt, rest)


def form_matmul(a, b, rad: np.ndarray, mids: iv.Mids):
    """Product of forms a (N, r, k), b (N, k, m) (module docstring); the second-order term by
    :func:`second_order` (signed where the time direction is involved)."""
    c = iv.matmul(a[0], b[0], mids)
    if a[1] is None and b[1] is None:
        return c, None
    terms = []
    if b[1] is not None:
        terms.append(iv.matmul(_batch(a[0]), b[1], mids))
    if a[1] is not None:
        terms.append(iv.matmul(a[1], _batch(b[0]), mids))
    g = terms[0] if len(terms) == 1 else iv.clean(iv.add_cheap(*_padded(*terms)))
    if a[1] is not None and b[1] is not None:
        c = iv.add_cheap(c, second_order(a[1], b[1], rad, mids))
    return c, g


def _inverse_parts(m, r: np.ndarray, rad: np.ndarray, mids: iv.Mids) -> tuple:
    """(D0, G_v, |D0|, sum_v |G_v| r_v, Gh) of :func:`form_inverse`."""
    eye = iv.eye_like(r)
    d0 = iv.sub((eye, eye), iv.matmul((r, r), m[0], mids))
    gv = iv.matmul((r[:, None], r[:, None]), m[1], mids)
    d0_mag, g_mag = iv.mag(d0), spread(gv, rad)
    return d0, gv, d0_mag, g_mag, iv.add_up_nonneg(g_mag, d0_mag)


def form_inverse(m, r: np.ndarray, v: np.ndarray, rad: np.ndarray, mids: iv.Mids) -> tuple:
    """M^-1 = Z R for a form m (N, n, n), float preconditioner r, Neumann weights v (N, n) (module
    docstring): returns (Z, R), Z = (R m)^-1 as a form; apply it with :func:`apply_inverse`."""
    d0, gv, d0_mag, g_mag, gh = _inverse_parts(m, r, rad, mids)
    eye = iv.eye_like(r)
    square = iv.widen(second_order(gv, gv, rad, mids),
                   iv.add_up_nonneg(iv.matmul_up(g_mag, d0_mag), iv.matmul_up(d0_mag, gh)))
    rem = iv.matmul_up(iv.mag(square), iv.matmul_up(gh, iv.neumann_upper(gh, v)))
    return (iv.widen(iv.add_cheap(iv.add_cheap((eye, eye), d0), square), rem), iv.neg(gv)), r


def apply_inverse(pinv: tuple, x, rad: np.ndarray, mids: iv.Mids):
    """M^-1 X = Z (R X) for the (Z, R) of :func:`form_inverse` and a form X."""
    z, r = pinv
    rx = iv.matmul((r, r), x[0], mids), None if x[1] is None else iv.matmul((r[:, None], r[:, None]), x[1], mids)
    return form_matmul(z, rx, rad, mids)


def inverse_defect(m, r: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """Gh of :func:`form_inverse` (the reference for its Neumann weights)."""
    return _inverse_parts(m, r, rad, iv.Mids())[-1]


# --- B and delta_rest -----------------------------------------------------------------------------

def blocks(a, n: int):
    """(N, n, K n) horizontal blocks -> (N, K, n, n) (an interval pair or one array)."""
    if isinstance(a, tuple):
        return tuple(blocks(x, n) for x in a)
    return a.reshape(a.shape[0], n, -1, n).transpose(0, 2, 1, 3)


def block_spread(x, s: float, n: int) -> np.ndarray:
    """sum_k |X_k| s (N, n, n), X_k the blocks of x (N, n, K n): half-width of sum_k X_k u_k."""
    return iv.sum_up(iv.mul_up_nonneg(iv.mag(blocks(x, n)), s), axis=1)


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


def mass_coefficients(p, jm, hess, s: float, rad: np.ndarray, mids: iv.Mids) -> tuple:
    """(first, widening), both (N, n, K n): M_nom^-1 dM/du_k(xi) lies in first_k +- widening_k
    with first_k = M_nom^-1 dM/du_k(0) and widening_k = |Z| sum_l |R H_kl| s.  jm: form of dM/du
    at u = 0; hess: interval (N, n, K K n) of H_kl = d2M/du_k du_l over the box and |u| <= s."""
    n, k = jm[0][0].shape[1], jm[0][0].shape[2] // jm[0][0].shape[1]
    z, r = p
    first = form_range(apply_inverse(p, jm, rad, mids), rad)
    rh = iv.mag(iv.matmul((r, r), hess, mids)).reshape(len(r), n, k, k * n)
    return first, iv.matmul_up(iv.mag(form_range(z, rad)), iv.sum_up(iv.mul_up_nonneg(rh, s), axis=2))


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


def delta_bound(nom: dict, unc: dict, p, y: np.ndarray, s: float, e3, u0, rad, mids: iv.Mids) -> np.ndarray:
    """Upper bound (N, n) of |delta_rest| (module docstring).  nom: forms of the nominal leaves;
    unc: intervals of the u-Jacobian leaves and E; p: M_nom^-1 from :func:`form_inverse`;
    y: |B - I| <= y; e3, u0: region half-widths (n,)."""
    n = y.shape[-1]
    mnd = nom["Mnd"]

    def mul(a, b):
        return form_matmul(a, b, rad, mids)

    def inv(b):
        return apply_inverse(p, b, rad, mids)

    def mag_range(f):
        return iv.mag(form_range(f, rad))

    a_nom = inv(nom["gv0"])
    c1 = inv(form_sub(mul(mnd, inv(nom["g0"])), nom["gs0"]))
    q0 = form_sub(c1, mul(a_nom, nom["ddq_d"]))
    f0 = mag_range(form_sub(q0, nom["dddq_d"]))[..., 0]
    q0 = mag_range(q0)[..., 0]
    a_mag = mag_range(a_nom)
    k_part = iv.sub(iv.sub(form_range(mul(mnd, (unc["E"], None)), rad), unc["JMd"]), unc["Jgv"])
    d_ka = block_spread(form_range(inv((k_part, None)), rad), s, n)
    d_a = block_spread(form_range(inv((unc["Jgv"], None)), rad), s, n)
    c2 = form_sub(mul(mnd, inv((unc["Jg"], None))), (unc["Jgs"], None))
    d_c2 = iv.sum_up(iv.mul_up_nonneg(mag_range(inv(c2)), s), axis=2)
    w = iv.add_up_nonneg(iv.mag(form_range(nom["ddq_d"], rad))[..., 0], e3)
    b_abs = iv.add_up_nonneg(iv.eye_like(y), y)

    def mv(a, x):
        return iv.matmul_up(a, np.broadcast_to(x, y.shape[:-1])[..., None])[..., 0]

    first = iv.add_up_nonneg(d_c2, iv.add_up_nonneg(mv(d_ka, w), mv(iv.matmul_up(d_a, b_abs), u0)))
    bracket = iv.add_up_nonneg(iv.add_up_nonneg(q0, mv(a_mag, e3)),
                               iv.add_up_nonneg(first, mv(iv.matmul_up(a_mag, b_abs), u0)))
    pert = iv.add_up_nonneg(first, iv.add_up_nonneg(mv(iv.matmul_up(a_mag, y), u0), mv(y, bracket)))
    bound = iv.add_up_nonneg(iv.add_up_nonneg(f0, mv(a_mag, iv.add_up_nonneg(e3, u0))), pert)
    return np.where(np.isnan(bound), np.inf, bound)


# --- the leaves: CasADi expressions from the model's own Functions --------------------------------

def parameter_expr(robot, u):
    """p(u) of ``parameters.perturbed`` with the factors u (3n, SX) as symbols: per link
    m (1 + r_m u_m), com (1 + r_c u_c), inertia (1 + r_I u_I), the same float operations."""
    p0 = np.asarray(parameters.nominal(robot)).reshape(robot.n, parameters.PER_LINK)
    rel = np.column_stack([robot.uncertainty[k] for k in ("mass", "com", "inertia")])
    entries = []
    for i in range(robot.n):
        factor = [1.0 + rel[i, c] * u[3 * i + c] for c in range(3)]
        entries += [p0[i, 0] * factor[0]] + [p0[i, k] * factor[1] for k in (1, 2, 3)]
        entries += [p0[i, k] * factor[2] for k in range(4, 10)]
    return ca.vertcat(*entries)


def _plant(model, disturbance: bool) -> tuple:
    """Symbols (q, dq, td, u) and (M(p(u)), M_nom, h(p(u)), h_nom, F) at them."""
    n, par = model.n, model.parametric
    q, dq, td, u = (ca.SX.sym(name, k) for name, k in (("q", n), ("dq", n), ("td", 1), ("u", 3 * n)))
    p_u, p0, zero = parameter_expr(model.robot, u), ca.DM(model.p_nominal), ca.DM.zeros(n)
    F = disturbance_expr(td, q, dq) if disturbance else ca.SX.zeros(n)
    return (q, dq, td, u), (par.M(q, p_u), par.M(q, p0), par.inverse_dynamics(q, dq, zero, p_u),
                            par.inverse_dynamics(q, dq, zero, p0), F)


def _u_blocks(x, u):
    """[dX/du_0, ..., dX/du_K-1] side by side (n x K n) for a square X."""
    jac = ca.jacobian(ca.vec(x), u)
    return ca.horzcat(*[ca.reshape(jac[:, k], x.shape[0], x.shape[1]) for k in range(u.shape[0])])


def _u_blocks_wide(x, u):
    """[dX/du_0, ..., dX/du_K-1] side by side for a wide X (n x K n): n x K (K n)."""
    return ca.horzcat(*[ca.reshape(ca.jacobian(ca.vec(x), u[k]), x.shape[0], x.shape[1]) for k in range(u.shape[0])])


def trajectory_function(scenario: Scenario) -> ca.Function:
    """Dense SX Function t -> (q_d, dq_d, ddq_d, dddq_d), each (n, 1), from the scenario."""
    t = ca.SX.sym("t")
    return ca.Function("trajectory", [t], [ca.densify(v) for v in (*scenario.desired(t), scenario.jerk(t))])


def leaf_functions(model, compensation: bool, disturbance: bool, shared: bool) -> tuple:
    """SX Functions of the trajectory values (q_d, dq_d, ddq_d, dddq_d), t_dist, e1, e2 [, u].

    With q = q_d + e1, dq = dq_d + e2, the time derivative along the trajectory is
    D = d/dq_d . dq_d + d/ddq_d . ddq_d + d/dddq_d . dddq_d (+ d/dt_dist when the disturbance shares
    the time).  Returns (nominal leaves X , their Jacobians [D X, dX/de1, dX/de2]
    ((r c) x (1 + 2n) each), D^2 X; the u-leaves ; dM/du (n x K n) with D dM/du;
    D^2 dM/du; d2M/du2 (n x K K n))."""
    n, c = model.n, float(compensation)
    (q, dq, td, u), (M, Mn, h, hn, F) = _plant(model, disturbance)
    nominal = [Mn, ca.jtimes(Mn, q, dq), (1 - c) * hn + F,
               (1 - c) * ca.jtimes(hn, q, dq) + ca.jacobian(F, td) + ca.jtimes(F, q, dq),
               (1 - c) * ca.jacobian(hn, dq) + ca.jacobian(F, dq)]
    uncertain = [_u_blocks(ca.jtimes(M, q, dq), u), ca.jacobian(h, u),
                 ca.jacobian(ca.jtimes(h, q, dq), u), _u_blocks(ca.jacobian(h, dq), u)]
    qd, dqd, ddqd, jd, e1, e2 = (ca.SX.sym(name, n) for name in ("q_d", "dq_d", "ddq_d", "dddq_d", "e1", "e2"))
    t_d = ca.SX.sym("t_dist")
    args = (qd + e1, dqd + e2, t_d)
    z = ca.vertcat(qd, dqd, ddqd, t_d)
    v = ca.vertcat(dqd, ddqd, jd, ca.DM(1.0 if shared else 0.0))

    def rate(x):
        return ca.jtimes(x, z, v)

    nom = ca.Function("nominal_inner", [q, dq, td], nominal)(*args)
    unc = ca.Function("uncertain_inner", [q, dq, td, u], uncertain)(*args, u)
    jm = ca.Function("mass_inner", [q, u], [_u_blocks(M, u)])(args[0], u)
    ins, opts = [qd, dqd, ddqd, jd, t_d, e1, e2], {"cse": True}

    def fn(name, extra, outs):
        return ca.Function(name, ins + extra, [ca.densify(x) for x in outs], opts)

    jac = [ca.horzcat(ca.vec(rate(x)), ca.jacobian(ca.vec(x), e1), ca.jacobian(ca.vec(x), e2)) for x in nom]
    return (fn("nominal_leaves", [], nom), fn("nominal_jacobian", [], jac),
            fn("nominal_second", [], [rate(rate(x)) for x in nom]), fn("uncertain_leaves", [u], unc),
            fn("mass_u_jacobian", [u], [jm, rate(jm)]), fn("mass_u_second", [u], [rate(rate(jm))]),
            fn("mass_u_hessian", [u], [_u_blocks_wide(jm, u)]))


def sample_function(model, scenario: Scenario, compensation: bool, disturbance: bool, shared: bool) -> ca.Function:
    """Float Function (t, t_dist, e1, e2, e3, u0, u) -> (B, delta_rest) from the printed formulas
    (solve, not formula (D)): the independent float path of the sampled maxima."""
    n, c = model.n, float(compensation)
    (q, dq, td, u), (M, Mn, h, hn, F) = _plant(model, disturbance)
    W, u0 = ca.SX.sym("W", n), ca.SX.sym("u0", n)
    B = ca.solve(M, Mn)
    L = ca.solve(Mn, M @ W - c * hn + h + F)
    ddq = B @ u0 + W

    def rate(x):
        return ca.jtimes(x, q, dq) + ca.jtimes(x, dq, ddq) + ca.jacobian(x, td)

    inner = ca.Function("printed", [q, dq, td, u, W, u0], [B, ca.solve(
        M, ca.jtimes(Mn, q, dq) @ L - ca.jtimes(M, q, dq) @ W + c * rate(hn) - rate(h) - rate(F))])
    t, t_d, e1, e2, e3 = ca.SX.sym("t"), ca.SX.sym("t_dist"), ca.SX.sym("e1", n), ca.SX.sym("e2", n), ca.SX.sym("e3", n)
    q_d, dq_d, ddq_d = scenario.desired(t)
    b, d = inner(q_d + e1, dq_d + e2, t if shared else t_d, u, e3 + ddq_d, u0)
    return ca.Function("printed_bounds", [t, t_d, e1, e2, e3, u0, u], [b, d - scenario.jerk(t)])

"""Second-order Taylor forms with interval coefficients: the algebra of :mod:`.model_enclosure`.

**Forms.**  On N boxes, each with radii r_v >= 0 in V directions (|d_v| <= r_v; in
:mod:`.model_bounds` v = 0 is the time offset tau, then e1_1..e1_n, e2_1..e2_n), a quantity X
(matrices (N, a, b)) is enclosed as

    X(x) = c + sum_v g_v d_v + sum_{v <= w} h_vw d_v d_w           (F)

for every point x of the box with some coefficients c in [c], g_v in [g_v], h_vw in [h_vw]
(they may depend on x; only their intervals are known).  The coefficients are stored in slots:
slot v < V is g_v, slot V + p is h_vw for the p-th pair v <= w (row-major); a form stores only
the slots it uses (a constant has none).  Leaves come from Taylor's theorem with the integral
remainder, which gives (F) with c, g at the centre and h = the Hessian over the box, halved on
the diagonal (:mod:`.model_bounds`).

**Range** (:func:`enclose`).  sum_v (g_v d_v + h_vv d_v^2) + sum_{v < w} h_vw d_v d_w + c.  Per
direction, sup_{|d| <= r} (g d + h d^2) <= S(|g|, sup h, r) with S(G, h, r) = G r + h r^2 for
h >= 0 and min(G r, G^2 / (4 |h|)) for h < 0 (the vertex of the parabola); the infimum is
-S(|g|, -inf h, r).  A mixed term lies in +- |h_vw| r_v r_w.  S is non-decreasing in G, h, r,
and so is every rounded quantity here: the range is isotone in the coefficients and radii.

**Product** (:func:`mul`).  For A = a + L_A + Q_A and B = b + L_B + Q_B (L linear, Q quadratic
in d): AB = ab + (a L_B + L_A b) + (a Q_B + Q_A b + L_A L_B) + R, R = L_A Q_B + Q_A L_B + Q_A Q_B.
L_A L_B = sum_{v, w} a_v b_w d_v d_w goes to the pair slots (a_v b_w + a_w b_v for v < w,
a_v b_v for v = w): the second-order terms of a composition stay signed, so they cancel where
the exact quantity's do.  |R| <= Lam_A Th_B + Th_A Lam_B + Th_A Th_B elementwise, with
Lam = sum_v |g_v| r_v, Th = sum_p |h_p| r_v r_w (magnitude products rounded up), added to c
as +- R.  Interval products are midpoint-radius (``intervals.matmul``) with midpoints recorded
on a reference evaluation and replayed (:class:`~exo_verify.intervals.Mids`), so every product
is isotone in its operands.

**Inverse** (:func:`inverse`).  For a form m of a square matrix, R0 a float inverse of its
centre and R_v = -R0 m_v R0 (floats, from the midpoints of the centre gradient on the reference
evaluation; :func:`preconditioner`), R(d) = R0 + sum_v R_v d_v is a form (the first-order
Taylor polynomial of m^-1), so G = R(d) m - I is a form whose linear part is zero up to rounding
and the intervals' widths: over a time slice where R0 m varies by O(1) (rows of joints with a
small inertia coupled to heavy ones), G stays second-order small.
(I + G)^-1 = I - G + G^2 - G^2 G (I + G)^-1.  With Gh >= |G| over the box (its range) and
X >= sum_k Gh^k (``intervals.neumann_upper`` with fixed weights; it proves rho(Gh) < 1, hence
that R m is invertible on the box), |G^2 G (I + G)^-1| <= |G^2| Gh X, |G^2| from the range of
the product form G G.  So Z = (R(d) m)^-1 is the form I - G + G G widened by |G^2| Gh X, and
m^-1 Y = Z (R(d) Y) (:func:`solve`): the remainders act on the well-scaled R(d) Y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import intervals as iv

# --- one-pass upper bounds of non-negative sums and products ------------------------------------
# The loops of sum_up / matmul_up round every partial sum; these round once: a float sum of m
# non-negative terms in any order has fl >= exact (1 - u)^(m - 1) (each partial sum is the exact
# one times 1 + delta, |delta| <= u = 2^-53), so exact <= fl (1 + 1e-12) for m <= 4000; a float
# product of non-negative floats is within u relative, or below 2^-1022 when it underflows.
# Both are non-decreasing in their arguments (a fixed sequence of rounded non-negative additions
# and multiplications), keep exact zeros, and give inf (never NaN) where an argument is inf.

_ONE_PASS = 1.0 + 1e-12


def sum_up_fast(x: np.ndarray, axis: int) -> np.ndarray:
    """Upper bound of the sum of non-negative upper bounds along ``axis`` (<= 4000 terms), one pass.
    A float sum of non-negative terms is 0 only when every term is 0 (then it is exact)."""
    s = np.sum(x, axis=axis)
    with np.errstate(over="ignore"):
        return np.where(s == 0, 0.0, iv.up_cheap(s * _ONE_PASS))


def matmul_up_fast(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Upper bound of a @ b for non-negative matrices of upper bounds (inner size <= 4000), one pass:
    fl(a @ b) (1 + 1e-12) + 2^-1021 where some product a_ik b_kj is positive (products that
    underflow lose at most 2^-1074 each), exactly 0 elsewhere; inf where an argument is inf."""
    with np.errstate(invalid="ignore", over="ignore"):
        p = a @ b
        support = (a > 0).astype(float) @ (b > 0).astype(float) > 0
        up = iv.up_cheap(p * _ONE_PASS) + 2.0 ** -1021
    return np.where(np.isnan(p), np.inf, np.where(support, up, 0.0))


class Layout:
    """Slots of forms in V directions: v < V the linear ones, V + p the pair (pv[p], pw[p])."""

    def __init__(self, n_dir: int):
        self.V = n_dir
        self.pv, self.pw = np.triu_indices(n_dir)
        self.P = len(self.pv)
        self.pair = np.empty((n_dir, n_dir), dtype=np.intp)
        self.pair[self.pv, self.pw] = n_dir + np.arange(self.P)
        self.pair[self.pw, self.pv] = n_dir + np.arange(self.P)
        self.diag = self.pair[np.arange(n_dir), np.arange(n_dir)]
        self.full = np.arange(n_dir + self.P)

    def weights(self, rad: np.ndarray) -> np.ndarray:
        """(N, V + P): r_v for the linear slots, r_v r_w (rounded up) for the pair slots."""
        return np.concatenate([rad, iv.mul_up_nonneg(rad[:, self.pv], rad[:, self.pw])], axis=1)


@dataclass
class Form:
    """c + sum over ``slots`` of d_s x (monomial of slot s); d None for a constant."""

    c: tuple
    slots: np.ndarray
    d: tuple | None = None


def matmul(a, b, mids: iv.Mids):
    """Interval product of interval matrices in midpoint-radius form: ``intervals.matmul`` (the
    same enclosure argument) with the radius summed as ra (|mb| + rb) + |ma| (rb + gamma_k |mb|)
    and fewer temporaries."""
    ma, mb = mids(a), mids(b)
    point = a[0] is a[1] and np.array_equal(ma, a[0])        # a float matrix, its own midpoint
    ra, rb = None if point else iv.radius(a, ma), iv.radius(b, mb)
    k = ma.shape[-1]
    gamma = k * 2.0 ** -53 / (1 - k * 2.0 ** -53) * 1.01
    with np.errstate(invalid="ignore", over="ignore"):
        centre = ma @ mb
        ab = np.abs(mb)
        rad = np.zeros(centre.shape) if point else ra @ (ab + rb)
        ab *= gamma
        ab += rb
        rad += np.abs(ma) @ ab
        rad *= 1.0 + 1e-12
        rad += 1e-300
        rad = iv.up_cheap(rad)
        lo, hi = iv.down_cheap(centre - rad), iv.up_cheap(centre + rad)
    return np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)


def constant(c) -> Form:
    """The form of an interval (no slots)."""
    return Form(c, np.zeros(0, dtype=np.intp), None)


def _take(x, idx):
    if x[0] is x[1]:
        t = x[0][:, idx]
        return t, t
    return x[0][:, idx], x[1][:, idx]


def _slot_axis(x):
    """x (N, a, b) -> (N, 1, a, b), keeping a point interval a point (one array)."""
    if x[0] is x[1]:
        t = x[0][:, None]
        return t, t
    return x[0][:, None], x[1][:, None]


def _accumulate(c, parts) -> Form:
    """c plus parts [(slots, interval (N, k, a, b))], slots possibly repeated: sums per slot."""
    parts = [(np.asarray(s, dtype=np.intp), v) for s, v in parts if len(s)]
    if not parts:
        return constant(c)
    slots = np.unique(np.concatenate([s for s, _ in parts]))
    lo = hi = None
    owned = False                   # lo, hi may be a part's arrays (then never written in place)
    for s, (vlo, vhi) in parts:
        pos, rows = np.searchsorted(slots, s), np.arange(len(s))
        if lo is None and len(s) == len(slots) and np.array_equal(pos, rows):
            lo, hi = vlo, vhi
            continue
        if lo is None:
            shape = (c[0].shape[0], len(slots)) + c[0].shape[1:]
            lo, hi, owned = np.zeros(shape), np.zeros(shape), True
        while rows.size:
            first, at = np.unique(pos[rows], return_index=True)
            take = rows[at]
            if first.size == len(slots):
                lo, hi, owned = iv.down_cheap(lo + vlo[:, take]), iv.up_cheap(hi + vhi[:, take]), True
            else:
                if not owned:
                    lo, hi, owned = lo.copy(), hi.copy(), True
                lo[:, first] = iv.down_cheap(lo[:, first] + vlo[:, take])
                hi[:, first] = iv.up_cheap(hi[:, first] + vhi[:, take])
            rows = np.delete(rows, at)
    return Form(c, slots, (lo, hi))


def _pairs(x, y, sx: np.ndarray, sy: np.ndarray, lay: Layout, mids: iv.Mids) -> tuple:
    """(slots, interval) of sum_{v, w} x_v y_w d_v d_w for the linear coefficients x (slots sx),
    y (slots sy): one entry per pair when sx = sy = 0..V-1 (x_v y_w + x_w y_v folded), else
    one per product (slots repeated)."""
    xs = (x[0][:, :, None],) * 2 if x[0] is x[1] else (x[0][:, :, None], x[1][:, :, None])
    q = matmul(xs, (y[0][:, None], y[1][:, None]), mids)
    if len(sx) == lay.V and len(sy) == lay.V and np.array_equal(sx, sy):
        off = lay.pv != lay.pw
        lo, hi = q[0][:, lay.pv, lay.pw], q[1][:, lay.pv, lay.pw]
        lo[:, off] = iv.down_cheap(lo[:, off] + q[0][:, lay.pw[off], lay.pv[off]])
        hi[:, off] = iv.up_cheap(hi[:, off] + q[1][:, lay.pw[off], lay.pv[off]])
        return lay.full[lay.V:], (lo, hi)
    q = tuple(v.reshape((v.shape[0], -1) + v.shape[3:]) for v in q)
    return lay.pair[sx[:, None], sy[None, :]].ravel(), q


def add(a: Form, b: Form) -> Form:
    return _accumulate(iv.add_cheap(a.c, b.c), [(f.slots, f.d) for f in (a, b) if f.d is not None])


def neg(a: Form) -> Form:
    return Form(iv.neg(a.c), a.slots, None if a.d is None else iv.neg(a.d))


def sub(a: Form, b: Form) -> Form:
    return add(a, neg(b))


def identity_plus(a: Form) -> Form:
    """I + a for a square form."""
    eye = iv.eye_like(a.c[0])
    return Form(iv.add_cheap((eye, eye), a.c), a.slots, a.d)


def widen(a: Form, half: np.ndarray) -> Form:
    """a + [-half, half] in the constant coefficient."""
    return Form(iv.widen(a.c, half), a.slots, a.d)


def _spreads(f: Form, lay: Layout, w: np.ndarray) -> tuple:
    """(Lam, Th): sum |g_v| r_v and sum |h_p| r_v r_w of f (N, a, b), zeros where absent."""
    zero = np.zeros(f.c[0].shape)
    if f.d is None:
        return zero, zero
    m = iv.mul_up_nonneg(iv.mag(f.d), w[:, f.slots, None, None])
    linear = f.slots < lay.V
    return (sum_up_fast(m[:, linear], axis=1) if linear.any() else zero,
            sum_up_fast(m[:, ~linear], axis=1) if (~linear).any() else zero)


def spread(f: Form, w: np.ndarray) -> np.ndarray:
    """sum_s |d_s| w_s (N, a, b): |f - c| <= this over the box (zeros for a constant)."""
    if f.d is None:
        return np.zeros(f.c[0].shape)
    return sum_up_fast(iv.mul_up_nonneg(iv.mag(f.d), w[:, f.slots, None, None]), axis=1)


def mul(a: Form, b: Form, lay: Layout, w: np.ndarray, mids: iv.Mids) -> Form:
    """The product form of a (N, r, k) and b (N, k, m) (module docstring)."""
    c = matmul(a.c, b.c, mids)
    parts = []
    if b.d is not None:
        parts.append((b.slots, matmul(_slot_axis(a.c), b.d, mids)))
    if a.d is not None:
        parts.append((a.slots, matmul(a.d, _slot_axis(b.c), mids)))
    if a.d is not None and b.d is not None:
        ia, ib = np.flatnonzero(a.slots < lay.V), np.flatnonzero(b.slots < lay.V)
        if ia.size and ib.size:
            parts.append(_pairs(_take(a.d, ia), _take(b.d, ib), a.slots[ia], b.slots[ib], lay, mids))
        lam_a, th_a = _spreads(a, lay, w)
        lam_b, th_b = _spreads(b, lay, w)
        rem = iv.add_up_nonneg(iv.add_up_nonneg(matmul_up_fast(lam_a, th_b), matmul_up_fast(th_a, lam_b)),
                               matmul_up_fast(th_a, th_b))
        c = iv.widen(c, rem)
    return _accumulate(c, parts)


def _parabola_sup(g: np.ndarray, h: np.ndarray, r: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """Upper bound of sup_{|d| <= r} (G |d| + h d^2) for G >= 0 (module docstring), isotone."""
    gr = iv.mul_up_nonneg(g, r)
    pos = iv.add_up_nonneg(gr, iv.mul_up_nonneg(np.maximum(h, 0.0), r2))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        vertex = np.where(g == 0, 0.0, iv.up_cheap(iv.mul_up_nonneg(g, g) / iv.down_cheap(4.0 * -h)))
    return np.where(h >= 0, pos, np.minimum(gr, np.where(np.isnan(vertex), np.inf, vertex)))


def enclose(f: Form, lay: Layout, w: np.ndarray):
    """Interval enclosure (N, a, b) of the values of f on the box (module docstring)."""
    if f.d is None:
        return f.c
    lin, diag = f.slots < lay.V, np.isin(f.slots, lay.diag)
    both = np.intersect1d(f.slots[lin], np.searchsorted(lay.diag, f.slots[diag]))
    with_g = lin & ~np.isin(f.slots, both)
    with_h = diag & ~np.isin(f.slots, lay.diag[both])
    plain = with_g | (~lin & ~diag)         # |coefficient| times its weight, both ways
    zero = np.zeros(f.c[0].shape)
    m = _weighted(f, plain, w) if plain.any() else zero
    lo_sum, hi_sum = m, m
    if with_h.any():
        h = _take(f.d, with_h)
        r2 = w[:, f.slots[with_h], None, None]
        hi_sum = iv.add_up_nonneg(hi_sum, sum_up_fast(iv.mul_up_nonneg(np.maximum(h[1], 0.0), r2), axis=1))
        lo_sum = iv.add_up_nonneg(lo_sum, sum_up_fast(iv.mul_up_nonneg(np.maximum(-h[0], 0.0), r2), axis=1))
    if both.size:
        gi = np.searchsorted(f.slots, both)
        hi_idx = np.searchsorted(f.slots, lay.diag[both])
        g = iv.mag(_take(f.d, gi))
        h = _take(f.d, hi_idx)
        r, r2 = w[:, both, None, None], w[:, lay.diag[both], None, None]
        hi_sum = iv.add_up_nonneg(hi_sum, sum_up_fast(_parabola_sup(g, h[1], r, r2), axis=1))
        lo_sum = iv.add_up_nonneg(lo_sum, sum_up_fast(_parabola_sup(g, -h[0], r, r2), axis=1))
    lo = iv.down_cheap(f.c[0] - lo_sum)
    hi = iv.up_cheap(f.c[1] + hi_sum)
    return np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)


def _weighted(f: Form, mask: np.ndarray, w: np.ndarray) -> np.ndarray:
    """sum over the masked slots of |d_s| w_s (N, a, b)."""
    return sum_up_fast(iv.mul_up_nonneg(iv.mag(_take(f.d, mask)), w[:, f.slots[mask], None, None]), axis=1)


def magnitude(f: Form, lay: Layout, w: np.ndarray) -> np.ndarray:
    """Upper bound of |X| over the box (elementwise)."""
    return iv.mag(enclose(f, lay, w))


def preconditioner(r0: np.ndarray, m: Form, lay: Layout) -> np.ndarray:
    """Float coefficients (N, V, n, n) R_v = -R0 mid(m_v) R0 of the affine approximate inverse
    R(d) = R0 + sum_v R_v d_v of m (its first-order Taylor polynomial at the centre)."""
    lin = np.flatnonzero(m.slots < lay.V)
    rv = np.zeros((r0.shape[0], lay.V) + r0.shape[1:])
    mv = 0.5 * m.d[0][:, lin] + 0.5 * m.d[1][:, lin]
    rv[:, m.slots[lin]] = -(r0[:, None] @ np.where(np.isfinite(mv), mv, 0.0) @ r0[:, None])
    return rv


def _affine(r0: np.ndarray, rv: np.ndarray) -> Form:
    """R(d) as a form with point coefficients (the same array as both ends)."""
    return Form((r0, r0), np.arange(rv.shape[1]), (rv, rv))


def inverse_defect(m: Form, r0: np.ndarray, rv: np.ndarray, lay: Layout, w: np.ndarray, mids: iv.Mids) -> tuple:
    """(G, Gh): the form G = R(d) m - I and Gh >= |G| over the box.  Its linear coefficients are
    zero up to rounding (R(d) is the first-order inverse): they are folded into the constant one
    (g_v d_v in +- |g_v| r_v), so that G and Z have only pair slots."""
    eye = iv.eye_like(r0)
    g = mul(_affine(r0, rv), m, lay, w, mids)
    quad = np.flatnonzero(g.slots >= lay.V)
    lin = Form(g.c, g.slots[g.slots < lay.V], _take(g.d, np.flatnonzero(g.slots < lay.V)))
    c = iv.widen(iv.sub(g.c, (eye, eye)), spread(lin, w))
    g = Form(c, g.slots[quad], _take(g.d, quad))
    return g, magnitude(g, lay, w)


def inverse(m: Form, r0: np.ndarray, rv: np.ndarray, v: np.ndarray, lay: Layout, w: np.ndarray,
            mids: iv.Mids) -> tuple:
    """(Z, R(d), |Z - I|) with m^-1 = Z R(d) on the box (module docstring); v: Neumann weights
    (N, n).  Where rho(Gh) < 1 is not shown, Z has infinite ends."""
    g, gh = inverse_defect(m, r0, rv, lay, w, mids)
    gg = mul(g, g, lay, w, mids)
    x = iv.neumann_upper(gh, v)
    rem = matmul_up_fast(matmul_up_fast(magnitude(gg, lay, w), gh), x)
    z = widen(identity_plus(sub(gg, g)), np.where(np.isnan(rem), np.inf, rem))
    eye = iv.eye_like(r0)
    return z, _affine(r0, rv), iv.mag(iv.sub(enclose(z, lay, w), (eye, eye)))


def solve(pinv: tuple, y: Form, lay: Layout, w: np.ndarray, mids: iv.Mids) -> Form:
    """m^-1 y = Z (R(d) y) for the (Z, R(d), |Z - I|) of :func:`inverse`."""
    z, r, _ = pinv
    return mul(z, mul(r, y, lay, w, mids), lay, w, mids)


def solve_range(pinv: tuple, y: Form, lay: Layout, w: np.ndarray, mids: iv.Mids):
    """Interval enclosure of m^-1 y = R(d) y + (Z - I) R(d) y: the range of the form R(d) y
    widened by |Z - I| |R(d) y| (cheaper than :func:`solve`; Z - I is second-order small)."""
    _, r, zi = pinv
    ry = enclose(mul(r, y, lay, w, mids), lay, w)
    return iv.widen(ry, matmul_up_fast(zi, iv.mag(ry)))

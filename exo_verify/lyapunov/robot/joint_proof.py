"""Interval proof of one joint's robot-level condition (docs/robot_level.md, section 3).

:func:`prove_joint` proves, for exact rational coefficients of V, on the homogeneous section of
scale D = ``delta`` (the per-joint proof's section, :func:`exo_verify.lyapunov.proof.section`):

    V >= v_min > 0,   V <= v_max,   Phi <= phi_max < 0

with Phi over both vertices of b in [b-, b+], both signs of the d term (|d| <= delta), and
every value of the zero-power signs on the coordinate planes.  The branch and bound is the
per-joint prover's (:func:`exo_verify.lyapunov.proof.branch_and_bound.search_section`) with the
evaluator of :mod:`.joint_enclosure`; v_max comes from a uniform subdivision of the section's
faces.  kappa with Phi <= -kappa V^((m-1)/m) is taken box by box: on a proven box Phi <= w < 0 and
V <= v, so Phi <= -(|w| / v^((m-1)/m)) V^((m-1)/m) there, and kappa is the smallest such ratio
over the boxes (the power bounded from above without trusting ``pow``, :func:`.joint_enclosure.pow_upper`);
by homogeneity the inequality then holds everywhere.  This is usually far larger than
-phi_max / v_max^((m-1)/m), which pairs the extremes of two different places.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Optional, Sequence

import numpy as np

from ... import intervals as iv
from ..proof import ProofBudget
from ..proof.branch_and_bound import initial_boxes, is_even, search_section, section, validate
from ..proof.field import NotProvable
from ..terms import Term
from .joint_condition import derive_joint
from .joint_enclosure import JointEvaluator, pow_lower, pow_upper

#: faces are cut into this many pieces per free coordinate to bound V from below and above
V_MAX_GRID = 48
#: face grid of the sampled rate, and the shares of it tried as the proof's rate target (then 0)
RATE_GRID, RATE_SHARES = 16, (0.5, 0.05)


@dataclass
class JointProof:
    """Outcome of :func:`prove_joint` (bounds NaN when the proof stopped before them)."""

    proven: bool
    b_range: tuple
    delta: Fraction
    alpha: Fraction
    eta: Fraction
    degree: Fraction
    v_min: float
    v_max: float
    phi_max: float
    kappa: float
    n_boxes: int
    seconds: float
    reason: str
    failing_box: Optional[list] = None
    section: tuple = field(default_factory=tuple)
    #: box-wise ratios (psi, psi_D, psi_Y) of :class:`_VelocityRatios` (section 9; () unless asked for)
    velocity_ratios: tuple = ()
    #: the rate target kappa* the proof was made at (Phi <= -kappa* V^((m-1)/m) on every box; 0: none)
    rate_target: float = 0.0


def kappa_lower(phi: float, v_max: float, m: int) -> float:
    """The largest float kappa with kappa^m v_max^(m-1) <= phi^m (exact check): kappa <= phi / v_max^((m-1)/m)."""
    if not (phi > 0 and v_max > 0 and math.isfinite(v_max)):
        return 0.0
    k = phi / v_max ** ((m - 1) / m)
    bound = Fraction(phi) ** m
    for _ in range(64):
        if Fraction(k) ** m * Fraction(v_max) ** (m - 1) <= bound:
            return k
        k = float(np.nextafter(k, 0.0))
    return 0.0


def velocity_weights(controller: str, gains, sec) -> tuple:
    """(w1, w2), floats rounded up, with |e2| <= rho (w1 |x1| + w2 |x2|) at section norm rho on the
    section of x half-widths sec: DIC |e2| = x2^2 <= a2 rho |x2|; 3-STA |e2| <= x2^2 + k2 x1^2."""
    a1, a2 = float(sec[0]), float(sec[1])
    w1 = float(iv.up(float(gains["k2"]) * a1)) if controller == "3sta" else 0.0
    return w1, a2


def face_grid(even: bool, sec, grid: int = V_MAX_GRID) -> tuple:
    """(lo, hi, signs) of the section's initial face boxes, each cut into grid x grid sub-boxes."""
    lo, hi, sg = initial_boxes(half=even, section_box=sec)
    parts_lo, parts_hi, parts_sg = [], [], []
    steps = np.arange(grid + 1) / grid
    for a, b, s in zip(lo, hi, sg):
        free = [j for j in range(3) if a[j] != b[j]]
        cuts = [a[j] + steps * (b[j] - a[j]) for j in free]
        for i in range(grid):
            for k in range(grid):
                box_lo, box_hi = a.copy(), b.copy()
                box_lo[free[0]], box_hi[free[0]] = cuts[0][i], cuts[0][i + 1]
                box_lo[free[1]], box_hi[free[1]] = cuts[1][k], cuts[1][k + 1]
                parts_lo.append(box_lo)
                parts_hi.append(box_hi)
                parts_sg.append(s)
    return np.array(parts_lo), np.array(parts_hi), np.array(parts_sg)


def v_range_on_section(ev: JointEvaluator, even: bool, sec, grid: int = V_MAX_GRID) -> tuple:
    """(lower, upper) bounds of V on the section: every initial face box cut into grid x grid
    sub-boxes (the proof's own v_min is only what its coarse boxes needed)."""
    lo, hi, sg = face_grid(even, sec, grid)
    lower = ev.bounds_v(lo, hi, sg)
    return float(np.min(lower)), float(np.max(ev.v_upper(lo, hi, sg)))


class _KappaRatio:
    """Accumulates min over proven boxes of |w| / v^((m-1)/m) (rigorous: lower bounds throughout)."""

    def __init__(self, ev: JointEvaluator, m: int):
        self.ev, self.m, self.kappa = ev, m, np.inf

    def __call__(self, lo, hi, sg, vlo, wup) -> None:
        # wup bounds Phi + kappa* V^((m-1)/m) from above: Phi <= -(|wup| / v^((m-1)/m) + kappa*) V^((m-1)/m)
        vup = self.ev.v_upper(lo, hi, sg)
        powered = pow_upper(vup, self.m - 1, self.m)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(powered > 0, iv.down(-wup / powered), 0.0)
        target = self.ev.rate_target
        self.kappa = min(self.kappa, float(np.min(iv.down(r + target) if target > 0 else r)))


class _VelocityRatios:
    """Upper bounds of the maxima over the proven boxes of Y H / |w|, H^((m-1)/(m-2)) / |w| and
    Y^(m-1) / |w| (Y = a2 |x2| + k2 a1 |x1| with k2 = 0 for DIC, at its largest on the box; H the
    box's bound of |dV/dx2|; w < 0 its bound of Phi): the box-wise shares of the velocity terms of
    the e2 equation, where |e2| <= rho^ Y at section norm rho <= rho^ (docs/robot_level.md, section 9)."""

    def __init__(self, ev: JointEvaluator, m: int, y_weights):
        self.ev, self.m, self.values = ev, m, np.zeros(3)
        self.w1, self.w2 = (float(v) for v in y_weights)

    def __call__(self, lo, hi, sg, vlo, wup) -> None:
        h = self.ev.dvdx2_upper(lo, hi, sg)
        x1, x2 = (np.maximum(np.abs(lo[:, k]), np.abs(hi[:, k])) for k in (0, 1))
        x = iv.up(iv.up(self.w2 * x2) + iv.up(self.w1 * x1))
        den = -np.asarray(wup, float)          # |Phi| >= -w > 0 on a proven box (negation is exact)
        if self.ev.rate_target > 0:            # ... and >= -w + kappa* V^((m-1)/m) >= -w + kappa* vlo^((m-1)/m)
            den = iv.down(den + iv.down(self.ev.rate_target * pow_lower(np.maximum(vlo, 0.0), self.m - 1, self.m)))
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            nums = (iv.up(x * h), pow_upper(h, self.m - 1, self.m - 2), iv.powers_nonneg((x, x), self.m - 1)[1][-1])
            ratios = [np.where(den > 0, iv.up(v / den), np.inf) for v in nums]
        self.values = np.maximum(self.values, [float(np.max(r)) for r in ratios])


class _All:
    """One ``on_proven`` callback feeding every accumulator given."""

    def __init__(self, *parts):
        self.parts = parts

    def __call__(self, *args) -> None:
        for part in self.parts:
            part(*args)


def sampled_rate(ev: JointEvaluator, even: bool, sec, grid: int = RATE_GRID) -> float:
    """min over the centres of the face grid of -Phi / V^((m-1)/m) (floats from rigorous point values:
    a target for the proof, not a bound; <= 0 when Phi >= 0 somewhere there)."""
    lo, hi, sg = face_grid(even, sec, grid)
    vhi, wlo = ev.point_values(0.5 * (lo + hi), sg)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = -wlo / np.power(vhi, (ev.m - 1) / ev.m)
    r = r[np.isfinite(r)]
    return float(np.min(r)) if r.size else 0.0


def rate_targets(rate_target, ev: JointEvaluator, even: bool, sec) -> tuple:
    """The targets kappa* tried in order: ``"auto"`` gives RATE_SHARES x the sampled rate, then 0; a
    number gives itself (the re-proof of a certificate uses the recorded target)."""
    if rate_target != "auto":
        return (float(rate_target),)
    s = sampled_rate(ev, even, sec)
    return tuple(float(f * s) for f in RATE_SHARES if f * s > 0) + (0.0,)


def prove_joint(controller: str, gains, terms: Sequence[Term], coeffs, b_range, delta, alpha=0, eta=0,
                budget: ProofBudget = ProofBudget(), section_box=None, rate_target=0.0,
                velocity_ratios: bool = False) -> JointProof:
    """Prove the robot-level condition of one joint (see the module docstring).

    b_range: (b-, b+) exact or float (their exact binary values); delta: the bound D of |delta_j|
    (rad/s^3); alpha, eta: the coupling constants (>= 0); section_box: the x half-widths of the
    section (any positive numbers are valid; default the per-joint proof's, D^(1/3), D^(1/2), D);
    rate_target: kappa* >= 0, the proof shows Phi <= -kappa* V^((m-1)/m) box by box (0: Phi < 0), or
    ``"auto"`` (:func:`rate_targets`, the first target proven within the budget is kept);
    velocity_ratios: also record the box-wise ratios of :class:`_VelocityRatios` (``--velocity-terms e2``).
    """
    t0 = time.perf_counter()
    coeffs = validate(controller, gains, float(delta), terms, coeffs)
    b_vals = tuple(Fraction(b) for b in b_range)
    nums = dict(delta=Fraction(delta), alpha=Fraction(alpha), eta=Fraction(eta))
    nan = float("nan")
    try:
        jp = derive_joint(controller, gains, list(terms), coeffs, sorted(set(b_vals)))
    except NotProvable as exc:
        return JointProof(False, b_vals, nums["delta"], nums["alpha"], nums["eta"], Fraction(0), nan, nan, nan, 0.0,
                          0, time.perf_counter() - t0, f"not provable: {exc}")
    even = is_even(terms, coeffs)
    sec = section(float(delta)) if section_box is None else tuple(float(v) for v in section_box)
    res = None
    for target in rate_targets(rate_target, JointEvaluator(jp, nums["delta"], nums["alpha"], nums["eta"]), even, sec):
        res = _prove_at(controller, gains, jp, nums, b_vals, even, sec, budget, target, t0, velocity_ratios)
        if res.proven:
            break
    return res


def _prove_at(controller, gains, jp, nums, b_vals, even, sec, budget, target, t0, velocity_ratios) -> JointProof:
    """One branch and bound of :func:`prove_joint` at the rate target ``target``."""
    m, nan = int(jp.degree), float("nan")
    ev = JointEvaluator(jp, nums["delta"], nums["alpha"], nums["eta"], target)
    ratio = _KappaRatio(ev, m)
    vel = _VelocityRatios(ev, m, velocity_weights(controller, gains, sec)) if velocity_ratios else None
    out = search_section(ev, jp, even, sec, budget, ratio if vel is None else _All(ratio, vel))

    def result(proven, v_min, v_max, reason, box=None, kappa=0.0, vel_ratios=()):
        return JointProof(bool(proven), b_vals, nums["delta"], nums["alpha"], nums["eta"], Fraction(jp.degree),
                          float(v_min), float(v_max), float(out.w_max), kappa, int(out.n_boxes),
                          time.perf_counter() - t0, reason, box, tuple(sec), tuple(vel_ratios), target)

    if not out.proven:
        return result(False, out.v_min, nan, out.reason + (f" (rate target {target:.6g})" if target else ""),
                      out.box)
    v_low, v_max = v_range_on_section(ev, even, sec)
    v_min = max(out.v_min, v_low)
    kappa = max(kappa_lower(-out.w_max, v_max, m), ratio.kappa)
    reason = (f"proven by interval branch and bound on {out.n_boxes} boxes of the section with x half-widths "
              + ", ".join(f"{v:.6g}" for v in sec)
              + f": V in [{v_min:.6g}, {v_max:.6g}], Phi"
              + (f" + {target:.6g} V^((m-1)/m)" if target else "")
              + f" <= {out.w_max:.6g} for b in "
                f"[{float(min(b_vals)):g}, {float(max(b_vals)):g}], |delta| <= {float(nums['delta']):g}, alpha = "
                f"{float(nums['alpha']):.6g}, eta = {float(nums['eta']):.6g}; both sign values on the switching "
                f"surface")
    return result(True, v_min, v_max, reason, None, kappa, () if vel is None else vel.values)


def v_upper_on_box(controller: str, gains, terms, coeffs, radii, grid: int = 8) -> float:
    """Upper bound of V on the box |x_k| <= radii[k] of signed roots (all 8 sign orthants, each cut
    into grid^3 sub-boxes)."""
    jp = derive_joint(controller, gains, list(terms), [Fraction(c) for c in coeffs], [Fraction(1)])
    ev = JointEvaluator(jp, 1, 0, 0)
    steps = np.arange(grid + 1) / grid
    cells = np.array([(i, j, k) for i in range(grid) for j in range(grid) for k in range(grid)])
    r = np.asarray(radii, float)
    lo = steps[cells] * r
    hi = steps[cells + 1] * r
    best = 0.0
    for signs in ((a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)):
        sg = np.tile(np.array(signs, dtype=np.int64), (lo.shape[0], 1))
        best = max(best, float(np.max(ev.v_upper(lo, hi, sg))))
    return best

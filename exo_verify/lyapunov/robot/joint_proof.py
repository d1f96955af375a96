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
from .joint_enclosure import JointEvaluator, pow_upper

#: faces are cut into this many pieces per free coordinate to bound V from below and above
V_MAX_GRID = 48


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


def v_range_on_section(ev: JointEvaluator, even: bool, sec, grid: int = V_MAX_GRID) -> tuple:
    """(lower, upper) bounds of V on the section: every initial face box cut into grid x grid
    sub-boxes (the proof's own v_min is only what its coarse boxes needed)."""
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
    lo, hi, sg = np.array(parts_lo), np.array(parts_hi), np.array(parts_sg)
    lower = ev.bounds_v(lo, hi, sg)
    return float(np.min(lower)), float(np.max(ev.v_upper(lo, hi, sg)))


class _KappaRatio:
    """Accumulates min over proven boxes of |w| / v^((m-1)/m) (rigorous: lower bounds throughout)."""

    def __init__(self, ev: JointEvaluator, m: int):
        self.ev, self.m, self.kappa = ev, m, np.inf

    def __call__(self, lo, hi, sg, vlo, wup) -> None:
        vup = self.ev.v_upper(lo, hi, sg)
        powered = pow_upper(vup, self.m - 1, self.m)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(powered > 0, iv.down(-wup / powered), 0.0)
        self.kappa = min(self.kappa, float(np.min(r)))


def prove_joint(controller: str, gains, terms: Sequence[Term], coeffs, b_range, delta, alpha=0, eta=0,
                budget: ProofBudget = ProofBudget(), section_box=None) -> JointProof:
    """Prove the robot-level condition of one joint (see the module docstring).

    b_range: (b-, b+) exact or float (their exact binary values); delta: the bound D of |delta_j|
    (rad/s^3); alpha, eta: the coupling constants (>= 0); section_box: the x half-widths of the
    section (any positive numbers are valid; default the per-joint proof's, D^(1/3), D^(1/2), D).
    """
    t0 = time.perf_counter()
    coeffs = validate(controller, gains, float(delta), terms, coeffs)
    b_vals = tuple(Fraction(b) for b in b_range)
    nums = dict(delta=Fraction(delta), alpha=Fraction(alpha), eta=Fraction(eta))
    nan = float("nan")

    kappa_box = 0.0

    def result(proven, v_min, v_max, w, n, reason, box=None, sec=()):
        m = int(jp_degree) if jp_degree is not None else 0
        kappa = max(kappa_lower(-w, v_max, m), kappa_box) if proven else 0.0
        return JointProof(bool(proven), b_vals, nums["delta"], nums["alpha"], nums["eta"],
                          Fraction(jp_degree or 0), float(v_min), float(v_max), float(w), kappa, int(n),
                          time.perf_counter() - t0, reason, box, tuple(sec))

    jp_degree = None
    try:
        jp = derive_joint(controller, gains, list(terms), coeffs, sorted(set(b_vals)))
    except NotProvable as exc:
        return result(False, nan, nan, nan, 0, f"not provable: {exc}")
    jp_degree = jp.degree
    ev = JointEvaluator(jp, nums["delta"], nums["alpha"], nums["eta"])
    even = is_even(terms, coeffs)
    sec = section(float(delta)) if section_box is None else tuple(float(v) for v in section_box)
    ratio = _KappaRatio(ev, int(jp.degree))
    out = search_section(ev, jp, even, sec, budget, ratio)
    if not out.proven:
        return result(False, out.v_min, nan, out.w_max, out.n_boxes, out.reason, out.box, sec)
    v_low, v_max = v_range_on_section(ev, even, sec)
    v_min = max(out.v_min, v_low)
    kappa_box = ratio.kappa
    reason = (f"proven by interval branch and bound on {out.n_boxes} boxes of the section with x half-widths "
              + ", ".join(f"{v:.6g}" for v in sec)
              + f": V in [{v_min:.6g}, {v_max:.6g}], Phi <= {out.w_max:.6g} for b in "
                f"[{float(min(b_vals)):g}, {float(max(b_vals)):g}], |delta| <= {float(delta):g}, alpha = "
                f"{float(alpha):.6g}, eta = {float(eta):.6g}; both sign values on the switching surface")
    return result(True, v_min, v_max, out.w_max, out.n_boxes, reason, None, sec)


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

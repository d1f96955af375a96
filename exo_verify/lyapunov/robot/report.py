"""Typed results of the robot-level verdict, their JSON and their table."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import List, Optional

import numpy as np

from ..terms import COORDINATES


def _num(x):
    if x is None:
        return None
    if isinstance(x, Fraction):
        x = float(x)
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass
class RobotJoint:
    """One joint's part of the robot-level verdict.

    verdict: "proven" when every premise of this joint holds, else "not certified" (``failing`` says
    which and by how much); b_range: the vertices the proof covers, b_bounds: the bounds on the
    region; delta_bound: the bound D_j of |delta_j| on the region, delta_cap: the D the proof covers;
    coupling: bounds of |B_ji| (row j); small_gain_ratio: alpha_j^(m-2) eta_j / Gamma_j (<= 1 holds);
    capacity: Gamma_j proven; proof: the JointProof.
    """

    joint: int
    verdict: str = "not certified"
    failing: str = ""
    family: Optional[str] = None
    b_range: Optional[tuple] = None
    b_bounds: Optional[tuple] = None
    b_sampled: Optional[tuple] = None
    delta_bound: Optional[float] = None
    delta_rest: Optional[float] = None      # bound of |(B' L + a' - dddq_d)_j|, the part without the k3 coupling
    delta_sampled: Optional[float] = None
    delta_cap: Optional[float] = None
    coupling: Optional[list] = None
    coupling_sampled: Optional[list] = None
    small_gain_ratio: Optional[float] = None
    capacity: Optional[Fraction] = None
    alpha: Optional[Fraction] = None
    eta: Optional[Fraction] = None
    scale: Optional[Fraction] = None
    proof: Optional[object] = None
    terms: list = field(default_factory=list)
    coefficients: list = field(default_factory=list)

    def to_json(self, controller: str) -> dict:
        p = self.proof
        return {"joint": self.joint, "verdict": self.verdict, "failing": self.failing or None,
                "family": self.family,
                "b_range": None if self.b_range is None else [_num(b) for b in self.b_range],
                "b_bounds": None if self.b_bounds is None else [_num(b) for b in self.b_bounds],
                "b_sampled": None if self.b_sampled is None else [_num(b) for b in self.b_sampled],
                "delta_bound": _num(self.delta_bound), "delta_rest": _num(self.delta_rest),
                "delta_sampled": _num(self.delta_sampled),
                "delta_cap": _num(self.delta_cap),
                "coupling": None if self.coupling is None else [_num(v) for v in self.coupling],
                "coupling_sampled": None if self.coupling_sampled is None else [_num(v) for v in self.coupling_sampled],
                "small_gain_ratio": _num(self.small_gain_ratio), "capacity": _num(self.capacity),
                "alpha": _num(self.alpha), "eta": _num(self.eta), "scale": _num(self.scale),
                "proof": None if p is None else {"proven": p.proven, "v_min": _num(p.v_min), "v_max": _num(p.v_max),
                                                 "phi_max": _num(p.phi_max), "kappa": _num(p.kappa),
                                                 "n_boxes": p.n_boxes, "reason": p.reason},
                "terms": [t.to_json(COORDINATES[controller]) for t in self.terms],
                "coefficients": [str(c) for c in self.coefficients]}


@dataclass
class RobotReport:
    """The robot-level verdict for one uncertainty scale (a rung of the ladder)."""

    controller: str
    scenario: str
    uncertainty_scale: float
    compensation: bool
    verdict: str
    reason: str
    joints: List[RobotJoint]
    degree: Optional[int] = None
    level: Optional[float] = None
    level_refused: Optional[float] = None
    region: Optional[dict] = None        # the box that contains W <= level (what the bounds cover)
    initial_box: Optional[dict] = None   # the region of attraction reported: initial errors inside W <= level
    region_bracket: Optional[object] = None   # .region_bracket.RegionBracket (Monte Carlo evidence) when asked
    settling_time_bound: Optional[float] = None
    kappa: Optional[float] = None
    weights: Optional[list] = None
    rests_on: str = ""
    witness: Optional[dict] = None
    seconds: dict = field(default_factory=dict)
    lam: Optional[list] = None             # exact weights lambda_j of W
    small_gain_eps: Optional[list] = None  # exact Young splits eps_ji (None where beta_ji = 0)
    beta_cap: Optional[object] = None      # the coupling bounds the small-gain check used (n x n)
    disturbance: bool = True               # eq. 31 applied
    families: Optional[tuple] = None       # (the --family option, the families it tries in order)
    velocity_in_e2: bool = False           # velocity terms kept in the e2 equation (docs/robot_level.md, 9)
    velocity_shares: Optional[list] = None  # per joint the share r_j of the decrease margin they take

    @property
    def proven(self) -> bool:
        return self.verdict == "proven"

    def to_json(self) -> dict:
        return {"verdict": self.verdict, "reason": self.reason, "controller": self.controller,
                "scenario": self.scenario, "uncertainty_scale": self.uncertainty_scale,
                "compensation": self.compensation, "disturbance": self.disturbance,
                "velocity_terms": "e2" if self.velocity_in_e2 else "delta",
                "velocity_shares": self.velocity_shares, "degree": self.degree,
                "settling_time_bound": _num(self.settling_time_bound), "kappa": _num(self.kappa),
                "level": _num(self.level), "level_refused": _num(self.level_refused),
                "region": self.initial_box, "invariant_box": self.region,
                "weights": None if self.weights is None else [_num(w) for w in self.weights],
                "rests_on": self.rests_on, "witness": self.witness, "seconds": self.seconds,
                "region_bracket": None if self.region_bracket is None else self.region_bracket.to_json(),
                "joints": [j.to_json(self.controller) for j in self.joints]}


def _fmt(x, spec=".3g") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(float(x), spec)


def format_report(rep: RobotReport) -> str:
    """The rung as a table: per joint the premises with the sampled values beside the bounds."""
    lines = [f"uncertainty scale {rep.uncertainty_scale:g} x the robot file's block: {rep.verdict.upper()} -- "
             f"{rep.reason}",
             f"{'joint':>5} {'verdict':<14} {'b range (proof)':<17} {'b bounds [sampled]':<27} "
             f"{'|delta| bound [sampled] / cap':<32} {'max |B_ji| [sampled]':<22} {'small gain':>10}"]
    for j in rep.joints:
        br = "-" if j.b_range is None else f"[{_fmt(j.b_range[0], '.4g')}, {_fmt(j.b_range[1], '.4g')}]"
        bb = "-" if j.b_bounds is None else (f"[{_fmt(j.b_bounds[0], '.4g')}, {_fmt(j.b_bounds[1], '.4g')}] "
                                            f"[{_fmt(j.b_sampled[0], '.4g') if j.b_sampled else '-'}, "
                                            f"{_fmt(j.b_sampled[1], '.4g') if j.b_sampled else '-'}]")
        db = f"{_fmt(j.delta_bound)} [{_fmt(j.delta_sampled)}] / {_fmt(j.delta_cap)}"
        cp = "-" if j.coupling is None else f"{_fmt(max(j.coupling) if j.coupling else 0)} " \
            f"[{_fmt(max(j.coupling_sampled) if j.coupling_sampled else None)}]"
        lines.append(f"{j.joint:>5} {j.verdict:<14} {br:<17} {bb:<27} {db:<32} {cp:<22} "
                     f"{_fmt(j.small_gain_ratio):>10}")
    for j in rep.joints:
        if j.failing:
            lines.append(f"  joint {j.joint}: {j.failing}")
    if rep.proven:
        lines.append("  region of attraction (initial errors): " + _box_text(rep.initial_box))
        if rep.velocity_shares is not None:
            lines.append("  velocity terms in the e2 equation: share of each joint's decrease margin "
                         + ", ".join(f"{r:.3g}" for r in rep.velocity_shares) + " (the rates keep 1 - share)")
        lines.append(f"  settling time bound T <= {_fmt(rep.settling_time_bound, '.4g')} s (continuous-time loop; "
                     f"the 1 kHz hold is measured by `exo-verify simulate --accuracy`)")
        if rep.region_bracket is not None:
            lines.append("  " + rep.region_bracket.summary())
    if rep.rests_on:
        lines.append(f"  rests on: {rep.rests_on}")
    if rep.witness:
        lines.append(f"  witness: {rep.witness.get('summary')}")
    return "\n".join(lines)


def _box_text(box) -> str:
    if not box:
        return "-"
    parts = []
    for j, (a, b, c) in enumerate(zip(box["e1_max"], box["e2_max"], box["e3_max"])):
        parts.append(f"joint {j + 1}: |e1| <= {a:.3g} rad, |e2| <= {b:.3g} rad/s, |e3| <= {c:.3g} rad/s^2")
    return "; ".join(parts)


def region_json(box, names=("e1_max", "e2_max", "e3_max")) -> dict:
    return {k: [float(v) for v in np.asarray(getattr(box, k))] for k in names}

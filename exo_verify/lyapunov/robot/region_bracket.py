"""The region bracket of a proven robot-level verdict: the proven region of attraction beside the largest
dilation of it from which a Monte Carlo of the closed loop still converges (evidence, not a proof).

The proven region is the box of initial errors ``|e1_j| <= e1_max_j``, ``|e2_j| <= e2_max_j``,
``|e3_j| <= e3_max_j`` of :attr:`.report.RobotReport.initial_box`.  Its dilation by r > 0 is the box
``(r^3 e1_max, r^2 e2_max, r e3_max)`` (the weights (3, 2, 1) of the homogeneous error system, so the
box keeps its own shape).  For a dilation r, ``runs`` plants are drawn from the uncertainty block at the
verdict's scale, each started at a point on the boundary of the dilated box (one coordinate of every
joint at its bound, the others uniform; e3(0) set through L(0) on the simulated plant, as
:mod:`.evidence` does) and simulated at 10 kHz for 2 s; the dilation *converges* when every run's
position error is inside the sampling-accuracy band of :mod:`.evidence` over the last ``SETTLED_SHARE``
of the run (0.2 s), every value finite.

The search doubles r from 1 until a dilation does not converge or the dilated e1 bound reaches
``E1_CAP`` rad on some joint, then bisects in log r until the bracket of r is within ``REL_TOL``.  Every
dilation uses the same seed, so the result is deterministic.  A dilation that does not converge within
2 s is *not* a refutation: the loop may converge later or from other points; the upper end says only
where this Monte Carlo stopped converging.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the largest |e1| (rad) the search dilates to: the tracking scenario's initial error is 0.8-1.2 rad
E1_CAP = 1.2
#: relative width of the final bracket of the dilation factor
REL_TOL = 0.1
#: a run has settled when its position error is inside the band over this last share of the run
SETTLED_SHARE = 0.1


@dataclass
class RegionBracket:
    """The proven region (``proven_e1``, rad per joint) and the largest converging dilation ``factor`` r of
    it (``converging_e1`` = r^3 proven_e1); ``capped``: the search reached ``E1_CAP`` still converging;
    ``first_failure``: the smallest dilation found not to converge (None when capped)."""

    proven_e1: list
    converging_e1: list
    factor: float
    first_failure: float | None
    capped: bool
    runs: int
    dilations_tried: int

    @property
    def ratio(self) -> float:
        """How many times larger in e1 the converging box is than the proven one (r^3)."""
        return self.factor ** 3

    def to_json(self) -> dict:
        return {"proven_e1": self.proven_e1, "converging_e1": self.converging_e1, "factor": self.factor,
                "ratio_e1": self.ratio, "first_failure": self.first_failure, "capped": self.capped,
                "runs": self.runs, "dilations_tried": self.dilations_tried,
                "basis": "Monte Carlo evidence (10 kHz, 2 s per run), not a proof"}

    def summary(self) -> str:
        end = (f"still converging at the cap |e1| <= {E1_CAP:g} rad" if self.capped
               else f"not converging from x{self.first_failure ** 3:.3g}")
        return (f"region bracket: proven |e1| <= {_fmt(self.proven_e1)} rad; a Monte Carlo of {self.runs} plants "
                f"converges from the region dilated to |e1| <= {_fmt(self.converging_e1)} rad "
                f"(x{self.ratio:.3g} in e1; {end}; {self.dilations_tried} dilations; evidence, not a proof)")


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.3g}" for v in values) + "]"


def _dilated(box: dict, r: float) -> dict:
    return {"e1_max": [v * r ** 3 for v in box["e1_max"]], "e2_max": [v * r ** 2 for v in box["e2_max"]],
            "e3_max": [v * r for v in box["e3_max"]]}


def dilation_converges(model, gainset, rep, scenario, box: dict, runs: int, seed: int, band=None) -> bool:
    """Every one of ``runs`` closed-loop runs started on the boundary of ``box`` settles in the band."""
    from ...simulate.loop import LoopOptions, simulate
    from .evidence import EVIDENCE_DURATION, EVIDENCE_H, _band, _boundary_point, e3_function, initial_integral_state

    opts = LoopOptions(h=EVIDENCE_H, compensation=rep.compensation, disturbance=rep.disturbance)
    f = e3_function(model, scenario, rep.compensation, rep.disturbance)
    band = _band(model, gainset, scenario, opts, f) if band is None else band
    rng = np.random.default_rng(seed)
    q_d0, dq_d0, _ = (np.asarray(v).ravel() for v in scenario.desired(0.0))
    n = model.n
    for _ in range(runs):
        p = model.perturbed_parameters(rng.uniform(-1, 1, 3 * n) * rep.uncertainty_scale)
        x = np.array([_boundary_point(rng, box, j) for j in range(n)])
        q0, dq0 = q_d0 + x[:, 0], dq_d0 + x[:, 1]
        L0 = initial_integral_state(f, q0, dq0, p, x[:, 2], scenario)
        with np.errstate(all="ignore"):
            r = simulate(model, scenario, gainset.controller, gainset.gains, p, EVIDENCE_DURATION, opts,
                         np.concatenate([q0, dq0, L0]))
            err = np.abs(r.q - r.q_d)
        tail = err[r.t >= (1 - SETTLED_SHARE) * EVIDENCE_DURATION]
        if not np.all(np.isfinite(err)) or not np.all(tail <= band):
            return False
    return True


def region_bracket(model, gainset, rep, scenario, runs: int = 20, seed: int = 0) -> RegionBracket:
    """The bracket of the module docstring for the proven report ``rep`` (``rep.initial_box`` set)."""
    from ...simulate.loop import LoopOptions
    from .evidence import EVIDENCE_H, _band, e3_function

    box = rep.initial_box
    opts = LoopOptions(h=EVIDENCE_H, compensation=rep.compensation, disturbance=rep.disturbance)
    band = _band(model, gainset, scenario, opts, e3_function(model, scenario, rep.compensation, rep.disturbance))
    cap = (E1_CAP / max(box["e1_max"])) ** (1 / 3)
    tried = 0

    def converges(r):
        nonlocal tried
        tried += 1
        return dilation_converges(model, gainset, rep, scenario, _dilated(box, r), runs, seed, band)

    lo, hi = 1.0, None
    while hi is None and lo < cap:
        r = min(2 * lo, cap)
        if converges(r):
            lo = r
        else:
            hi = r
    if hi is not None:
        while hi / lo > 1 + REL_TOL:
            mid = math.sqrt(lo * hi)
            lo, hi = (mid, hi) if converges(mid) else (lo, mid)
    return RegionBracket([float(v) for v in box["e1_max"]], [float(v) * lo ** 3 for v in box["e1_max"]], float(lo),
                         None if hi is None else float(hi), hi is None, runs, tried)

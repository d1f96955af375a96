"""Gains proven at robot level (``exo-verify search --robot-level``).

The robot-level verdict (:func:`exo_verify.lyapunov.robot.verdict.verify_robot`) needs, per joint,
k3_j b-_j above D_j = r_j + sum_i beta_ji k3_i (docs/robot_level.md, section 2), where r and beta are
bounded along the desired trajectory.  A normalised candidate (k1n, k2n, k3n) (gains for Delta = 1)
is scaled per joint by the exact law to Delta_j = L_j with

    L = (1 + mu) (r + k3n beta L),   i.e.   L = (1 + mu) (I - (1 + mu) k3n beta)^-1 r,

so that each joint's certificate for Delta = 1 transfers to its own L_j >= (1 + mu) D_j; the system
has a positive solution only while the spectral radius of (1 + mu) k3n beta is below 1 (otherwise
the candidate is skipped, and the report says why).  Every candidate with a solution is verified
at robot level; among the proven ones the tracking scenario decides (smallest peak torque).  Nothing
is written unless the chosen gains are proven.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from ..lyapunov import scaling

#: normalised candidates (k1n, k2n, k3n) at Delta = 1, per controller
ROBOT_GRID = {
    "dic": [(8.0, 8.0, 2.0), (12.0, 8.0, 2.0), (16.0, 8.0, 2.0), (16.0, 8.0, 4.0), (16.0, 16.0, 4.0)],
    "3sta": [(6.0, 2.0, 1.5), (12.0, 2.0, 3.0), (12.0, 4.0, 3.0), (24.0, 2.0, 6.0)],
}
#: margin mu of the scaling above the trajectory bound
MARGIN = 1.0


@dataclass
class RobotSearch:
    """Outcome of :func:`search_robot_gains`: the chosen gain set (None when nothing was proven),
    its report, and one line per candidate."""

    controller: str
    uncertainty_scale: float
    gainset: Optional[object]
    report: Optional[object]
    candidates: List[dict] = field(default_factory=list)
    peak_torque: Optional[list] = None
    seconds: float = 0.0


def scaled_gains(controller: str, normalised, r, beta, mu: float = MARGIN):
    """Per-joint gains for the normalised set, or (None, reason) when the k3 coupling cannot be dominated."""
    n = len(r)
    k3n = normalised[2]
    A = (1 + mu) * k3n * np.asarray(beta, float)
    rho = float(np.max(np.abs(np.linalg.eigvals(A)))) if n else 0.0
    if rho >= 1:
        return None, (f"the k3 coupling cannot be dominated: spectral radius of (1 + mu) k3n |B_off| is {rho:.3g} "
                      f">= 1")
    L = np.linalg.solve(np.eye(n) - A, (1 + mu) * np.asarray(r, float))
    normalised_gains = {"k1": normalised[0], "k2": normalised[1], "k3": normalised[2]}
    g = [scaling.scale_gains(controller, normalised_gains, float(scale)) for scale in L]
    return {k: np.array([gj[k] for gj in g]) for k in ("k1", "k2", "k3")}, f"L = {np.round(L, 4).tolist()}"


def search_robot_gains(model, controller: str, scenario="tracking", uncertainty_scale: float = 1.0,
                       compensation: bool = False, grid=None, say: Optional[Callable[[str], None]] = None,
                       budget=None, disturbance: bool = True) -> RobotSearch:
    """Search (see the module docstring); ``compensation`` and ``disturbance`` (eq. 31) apply to the
    bounds, the verdicts and the peak-torque simulations alike."""
    from ..gains import GainSet
    from ..lyapunov.proof import ProofBudget
    from ..lyapunov.robot.model_bounds import ModelRegion, model_bounds
    from ..lyapunov.robot.verdict import verify_robot
    from ..simulate.experiments import simulate_gains
    from ..simulate.loop import LoopOptions
    from ..simulate.scenarios import get_scenario

    t0 = time.perf_counter()
    say = say or (lambda m: None)
    budget = budget or ProofBudget()
    sc = get_scenario(scenario, model.n) if isinstance(scenario, str) else scenario
    z = np.zeros(model.n)
    mb = model_bounds(model, sc, ModelRegion(z, z, z, z), uncertainty_scale=uncertainty_scale,
                      compensation=compensation, disturbance=disturbance)
    out = RobotSearch(controller, float(uncertainty_scale), None, None)
    proven = []
    grid = list(grid or ROBOT_GRID[controller])
    for number, cand in enumerate(grid, 1):
        gains, how = scaled_gains(controller, cand, mb.delta_rest, mb.coupling)
        if gains is None:
            out.candidates.append({"normalised": cand, "verdict": "skipped", "reason": how})
            say(f"candidate {number} of {len(grid)} {cand}: skipped, {how}")
            continue
        gs = GainSet(controller, gains, None, f"<robot-level candidate {cand}>")
        say(f"candidate {number} of {len(grid)} {cand} ({how}): robot-level verdict")
        rep = verify_robot(model, gs, sc, uncertainty_scale, compensation, budget=budget, say=say, witness=False,
                           disturbance=disturbance)
        out.candidates.append({"normalised": cand, "verdict": rep.verdict, "reason": rep.reason})
        if rep.proven:
            proven.append((gs, rep))
    for gs, rep in proven:
        sim = simulate_gains(gs, sc.name, model=model,
                             options=LoopOptions(compensation=compensation, disturbance=disturbance))
        peak = sim.metric("max_tau")
        if out.peak_torque is None or float(np.max(peak)) < float(np.max(out.peak_torque)):
            out.gainset, out.report, out.peak_torque = gs, rep, [float(v) for v in peak]
    out.seconds = time.perf_counter() - t0
    return out

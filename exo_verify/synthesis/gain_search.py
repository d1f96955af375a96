"""Gain synthesis: gains that are certified for the Delta a robot really produces.

The search uses the exact homogeneity scaling law (:mod:`exo_verify.lyapunov.scaling`): a
gain set certified at Delta = 1 scaled by L (DIC: (L^(2/3) k1, L^(1/2) k2, L k3); 3-STA:
(L^(1/2) k1, L^(1/3) k2, L k3)) is certified at L * Delta.  So certification runs once, on
*normalised* gains at Delta = 1, and is shared by every joint; each joint's candidate is
that normalised set scaled by its own Delta_j.

Steps
-----
1. inner step, certification: every normalised candidate of a coarse grid (three values
   of k3, four of k1, three of k2) is verified with :func:`exo_verify.lyapunov.verify_joint`
   (LP + exchange, dense re-check, interval proof), jobs in parallel;
2. outer step, objective, among the candidates at the required verdict level:
   ``margin``  -- the largest certifiable Delta of the normalised set (robustness ratio),
   the same normalised set for every joint;
   ``torque`` / ``rmse`` -- the tracking scenario simulated with each candidate (scaled per
   joint), and per joint the candidate with the smallest peak torque / RMSE of that joint;
   then one local refinement round (k1, k2 times 0.8 and 1.25 around each joint's choice);
3. the chosen gains are verified once more at each joint's real Delta_j, and these
   reports (with the exact coefficients of their proofs) are the evidence written beside
   the gains file.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Sequence

import numpy as np

from ..errors import InputError
from ..lyapunov import scaling
from ..parallel import run_jobs

#: coarse grid of normalised gains (Delta = 1)
GRID = {
    "dic": {"k3": (1.5, 2.5, 4.0), "k1": (2.0, 4.0, 8.0, 16.0), "k2": (1.5, 3.0, 6.0)},
    "3sta": {"k3": (1.5, 3.0, 6.0), "k1": (3.0, 6.0, 12.0, 24.0), "k2": (1.0, 2.0, 4.0)},
}
OBJECTIVES = ("torque", "rmse", "margin")
REFINE = (0.8, 1.25)


def level_ok(verdict: str, require: str) -> bool:
    """Does a verdict reach the required level (``proof`` or ``numeric``)?"""
    return verdict == "proven" or (require == "numeric" and verdict == "numerically verified")


def certify_job(controller: str, k1: float, k2: float, k3: float, delta: float, family: str,
                require: str, with_margin: bool) -> dict:
    """One certification (a picklable job): verify_joint at (gains, delta) without paper conditions."""
    from ..lyapunov import verify_joint

    t0 = time.perf_counter()
    rep = verify_joint(controller, {"k1": k1, "k2": k2, "k3": k3}, delta, 1, family,
                       use_proof=(require == "proof"), bisect=with_margin, paper=False, refute_sim=False)
    return {"gains": {"k1": k1, "k2": k2, "k3": k3}, "delta": delta, "verdict": rep.verdict,
            "family": rep.family, "rests_on": rep.rests_on, "largest_delta": rep.largest_delta,
            "ok": level_ok(rep.verdict, require), "seconds": time.perf_counter() - t0}


def grid_candidates(controller: str, grid: Optional[dict] = None) -> List[dict]:
    """Normalised candidates: every combination of the grid's k1, k2, k3 values."""
    g = grid or GRID[controller]
    return [{"k1": a, "k2": b, "k3": c} for c in g["k3"] for a in g["k1"] for b in g["k2"]]


@dataclass
class SynthesisResult:
    """Synthesised gains and their evidence.

    Attributes
    ----------
    controller : str
    deltas : ndarray (n,)            Delta_j the gains are certified for (rad/s^3)
    joints : list of int             1-based joints synthesised
    normalised : list of dict        chosen normalised gains (Delta = 1) per joint
    gains : dict                     gain name -> ndarray (n_selected,), at each joint's Delta
    reports : list of JointReport    final verification of every joint at its Delta
    candidates : list of dict        every certification job of the search
    objective : str
    objective_values : list          per joint: the objective value of the choice
    seconds : float
    """

    controller: str
    deltas: np.ndarray
    joints: List[int]
    normalised: List[dict]
    gains: dict
    reports: list
    candidates: List[dict]
    objective: str
    objective_values: List[float]
    seconds: float = 0.0
    notes: List[str] = field(default_factory=list)

    def gainset(self):
        from ..gains import GainSet

        return GainSet(self.controller, {k: np.asarray(v, float) for k, v in self.gains.items()},
                       np.asarray(self.deltas, float), "<synthesised>")


def _certify_all(controller, cands, family, require, with_margin, executor, progress):
    jobs = [(controller, c["k1"], c["k2"], c["k3"], 1.0, family, require, with_margin) for c in cands]
    return run_jobs(certify_job, jobs, executor, progress)


def _scaled(controller: str, normalised: dict, delta: float) -> dict:
    return scaling.scale_gains(controller, normalised, delta)


def _simulate_candidates(controller, certified, deltas, objective, model, duration, progress):
    """Per candidate: the objective of every joint, tracking scenario with the candidate on all joints."""
    from ..gains import GainSet
    from ..simulate.experiments import simulate_gains

    key = "max_tau" if objective == "torque" else "rmse"
    values = []
    for i, c in enumerate(certified):
        per_joint = [_scaled(controller, c["gains"], d) for d in deltas]
        gains = {k: np.array([g[k] for g in per_joint]) for k in ("k1", "k2", "k3")}
        res = simulate_gains(GainSet(controller, gains, np.asarray(deltas), "<candidate>"), "tracking",
                             model=model, duration=duration)
        v = res.metric(key)
        values.append(np.where(np.isfinite(v), v, np.inf))
        if progress:
            progress(i + 1, len(certified))
    return np.array(values)


def _neighbours(c: dict) -> List[dict]:
    return [{"k1": c["k1"] * a, "k2": c["k2"] * b, "k3": c["k3"]} for a in (1.0, *REFINE) for b in (1.0, *REFINE)
            if (a, b) != (1.0, 1.0)]


def synthesise(controller: str, deltas: Sequence[float], joints: Optional[Sequence[int]] = None,
               family: str = "auto", objective: str = "torque", require: str = "proof", model=None,
               duration: float = 10.0, executor=None, say: Optional[Callable[[str], None]] = None,
               progress_factory: Optional[Callable[[str, int], Callable]] = None,
               grid: Optional[dict] = None) -> SynthesisResult:
    """Find gains certified at ``deltas`` (one per robot joint) that optimise ``objective``.

    Parameters
    ----------
    controller : "dic" or "3sta"
    deltas : sequence of float, rad/s^3, one per joint of the robot
    joints : 1-based joints to synthesise (default all)
    family : candidate family for the certificates (``auto`` tries paper, gf4, gf5, gf6)
    objective : "torque" (smallest peak torque), "rmse" (smallest RMSE), both in the tracking
        scenario, or "margin" (largest certifiable Delta)
    require : "proof" (interval proof) or "numeric" (numerically verified suffices)
    grid : {"k1": [...], "k2": [...], "k3": [...]} normalised values (default :data:`GRID`)
    """
    if controller not in GRID:
        raise InputError(f"--controller {controller}: gain synthesis needs a Lyapunov analysis (dic or 3sta)")
    if objective not in OBJECTIVES:
        raise InputError(f"--objective {objective}: choose one of {', '.join(OBJECTIVES)}")
    t0 = time.perf_counter()
    say = say or (lambda m: None)
    bar = progress_factory or (lambda label, total: None)
    deltas = np.asarray(deltas, float)
    joints = list(joints or range(1, len(deltas) + 1))
    cands = grid_candidates(controller, grid)
    say(f"certifying {len(cands)} normalised candidates at Delta = 1 ({family}, require {require})")
    results = _certify_all(controller, cands, family, require, objective == "margin", None if executor is None
                           else executor, bar("certify", len(cands)))
    certified = [r for r in results if r["ok"]]
    if not certified:
        raise SynthesisFailed(f"no candidate of the {len(cands)}-point grid reached the level '{require}' "
                              f"with family {family}; try --family gf6 or --require numeric")
    notes = [f"{len(certified)} of {len(cands)} grid candidates certified ({require})"]
    if objective == "margin":
        best = max(certified, key=lambda r: r["largest_delta"] or 0.0)
        chosen = [best] * len(joints)
        values = [best["largest_delta"]] * len(joints)
    else:
        vals = _simulate_candidates(controller, certified, deltas, objective, model, duration,
                                    bar("simulate", len(certified)))
        idx = [int(np.argmin(vals[:, j - 1])) for j in joints]
        # one local refinement round around each joint's choice
        extra = [n for i in sorted(set(idx)) for n in _neighbours(certified[i]["gains"])]
        say(f"refining: {len(extra)} neighbours of the chosen candidates")
        more = [r for r in _certify_all(controller, extra, family, require, False, executor,
                                        bar("refine", len(extra))) if r["ok"]]
        notes.append(f"refinement: {len(more)} of {len(extra)} neighbours certified")
        if more:
            certified += more
            vals = np.vstack([vals, _simulate_candidates(controller, more, deltas, objective, model, duration,
                                                         bar("simulate", len(more)))])
        idx = [int(np.argmin(vals[:, j - 1])) for j in joints]
        chosen = [certified[i] for i in idx]
        values = [float(vals[i, j - 1]) for i, j in zip(idx, joints)]
    normalised = [c["gains"] for c in chosen]
    per_joint = [_scaled(controller, c, deltas[j - 1]) for c, j in zip(normalised, joints)]
    gains = {k: np.array([g[k] for g in per_joint]) for k in ("k1", "k2", "k3")}
    say("verifying the chosen gains at each joint's Delta")
    reports = final_reports(controller, gains, deltas[np.array(joints) - 1], joints,
                            [c["family"] for c in chosen], require, executor)
    bad = [f"{r.joint} ({r.verdict})" for r in reports if not level_ok(r.verdict, require)]
    if bad:
        raise SynthesisFailed(f"the chosen gains of joint(s) {', '.join(bad)} did not reach '{require}' when "
                              f"verified at their own Delta; nothing is reported as certified")
    return SynthesisResult(controller, deltas[np.array(joints) - 1], joints, normalised, gains, reports,
                           results, objective, values, time.perf_counter() - t0, notes)


class SynthesisFailed(Exception):
    """No certified gains were found in the search space (exit status 1, not bad input)."""


def _final_job(controller, gains, delta, joint, family, require):
    from ..lyapunov import verify_joint

    return verify_joint(controller, gains, delta, joint, family or "auto", use_proof=(require == "proof"),
                        bisect=False, paper=False, refute_sim=False)


def final_reports(controller, gains, deltas, joints, families, require, executor=None):
    """verify_joint for every synthesised joint at its own Delta (the evidence)."""
    jobs = [(controller, {k: float(v[i]) for k, v in gains.items()}, float(deltas[i]), joints[i], families[i], require)
            for i in range(len(joints))]
    return run_jobs(_final_job, jobs, executor)


def write_outputs(result: SynthesisResult, out_path) -> dict:
    """Write the gains file and, beside it, the certificate (``<stem>.certificate.json``).

    Both are written atomically; returns their paths.
    """
    from pathlib import Path

    from ..gains import save_gains
    from ..lyapunov.certificate import write_certificate

    import os

    out = Path(out_path)
    cert = out.with_name(out.stem + ".certificate.json")
    # joints are numbered as in the gains file written beside the certificate (1..k); the robot's
    # joint numbers (they differ with --joints) are kept in the evidence and in the file's header
    entries = [{"joint": i + 1, "controller": r.controller, "gains": r.gains, "delta": r.delta,
                "family": r.family, "terms": r.terms, "coefficients": r.coefficients, "proof": r.proof,
                "evidence": {"robot_joint": r.joint, "verdict": r.verdict, "rests_on": r.rests_on}}
               for i, r in enumerate(result.reports)]
    header = (f"synthesised by exo-verify search ({result.controller}, objective {result.objective}); "
              f"entries are robot joints {', '.join(map(str, result.joints))}\n"
              f"certificate: {cert.name} (check with: exo-verify check {cert.name})")
    tmp_cert, tmp_gains = cert.with_name(f".{cert.name}.tmp"), out.with_name(f".{out.name}.tmp")
    try:
        write_certificate(tmp_cert, entries)
        save_gains(result.gainset(), tmp_gains, header)
    except BaseException:
        for t in (tmp_cert, tmp_gains):
            t.unlink(missing_ok=True)
        raise
    os.replace(tmp_cert, cert)   # both complete: move the pair into place
    os.replace(tmp_gains, out)
    return {"gains": out, "certificate": cert}


def all_certified(result: SynthesisResult, require: str) -> bool:
    return all(level_ok(r.verdict, require) for r in result.reports)


def describe(result: SynthesisResult, require: str) -> str:
    """Human-readable summary table of a synthesis."""
    unit = {"torque": "N m (peak, tracking)", "rmse": "rad (RMSE, tracking)", "margin": "x Delta (largest certifiable)"}
    lines = [f"{result.controller.upper()} gains synthesised for objective '{result.objective}' "
             f"({result.seconds:.1f} s); {'; '.join(result.notes)}",
             f"{'joint':>5} {'Delta':>8} {'k1':>9} {'k2':>9} {'k3':>9}  {'normalised (k1,k2,k3)':<24} "
             f"{'objective':>10}  verdict"]
    for i, (j, r) in enumerate(zip(result.joints, result.reports)):
        n = result.normalised[i]
        v = result.objective_values[i]
        vs = "-" if v is None or not math.isfinite(v) else f"{v:.4g}"
        lines.append(f"{j:>5} {result.deltas[i]:>8.4g} {result.gains['k1'][i]:>9.4g} {result.gains['k2'][i]:>9.4g} "
                     f"{result.gains['k3'][i]:>9.4g}  ({n['k1']:.3g}, {n['k2']:.3g}, {n['k3']:.3g}){'':<8} "
                     f"{vs:>10}  {r.verdict} ({r.family})")
    lines.append(f"objective unit: {unit[result.objective]}")
    for r in result.reports:
        lines.append(f"joint {r.joint}: {r.verdict} - {r.rests_on}")
    return "\n".join(lines)

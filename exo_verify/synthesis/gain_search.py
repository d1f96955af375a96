"""Gain synthesis: gains that are certified for the Delta a robot really produces.

The search uses the exact homogeneity scaling law (:mod:`exo_verify.lyapunov.scaling`): a
gain set certified at Delta = 1 scaled by L (DIC: (L^(2/3) k1, L^(1/2) k2, L k3); 3-STA:
(L^(1/2) k1, L^(1/3) k2, L k3)) is certified at L * Delta.  So certification runs once, on
*normalised* gains at Delta = 1, and is shared by every joint; each joint's candidate is
that normalised set scaled by its own Delta_j.

Steps
-----
1. ``torque`` / ``rmse``: every normalised candidate of a coarse grid (three values of k3,
   four of k1, three of k2), scaled to each joint's Delta_j, is simulated in the tracking
   scenario (a few milliseconds each, in parallel).  Then, per joint, candidates are certified
   at Delta = 1 (:func:`.certify_jobs.certify_job`: the map's per-point procedure, which proves
   every candidate :func:`exo_verify.lyapunov.verify_joint` proves; results shared by the
   joints) in increasing order of that joint's peak torque / RMSE, until one is certified: that
   one is the joint's choice.  This is the candidate that certifying the whole grid first and
   then taking the best certified one would choose.  One local refinement round follows (k1, k2
   times 0.8 and 1.25 around each joint's choice), certified the same way.  Every stage runs on
   one :class:`exo_verify.parallel.JobQueue`; free workers work ahead (neighbours, final
   proofs), which changes no choice (``docs/synthesis.md``);
2. ``margin``: every candidate is certified with its largest certifiable Delta (robustness
   ratio), and the one with the largest serves every joint;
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
from ..files import replacing
from ..lyapunov import scaling
from ..parallel import JobQueue
from .certify_jobs import LazyCertifier, certify_all, certify_job, level_ok  # noqa: F401 (public here too)

#: coarse grid of normalised gains (Delta = 1)
GRID = {
    "dic": {"k3": (1.5, 2.5, 4.0), "k1": (2.0, 4.0, 8.0, 16.0), "k2": (1.5, 3.0, 6.0)},
    "3sta": {"k3": (1.5, 3.0, 6.0), "k1": (3.0, 6.0, 12.0, 24.0), "k2": (1.0, 2.0, 4.0)},
}
OBJECTIVES = ("torque", "rmse", "margin")
REFINE = (0.8, 1.25)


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
    robot : dict or None             the robot record (exo_verify.robot_identity) of the model searched on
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
    robot: Optional[dict] = None

    def gainset(self):
        from ..gains import GainSet

        return GainSet(self.controller, {k: np.asarray(v, float) for k, v in self.gains.items()},
                       np.asarray(self.deltas, float), "<synthesised>", self.robot)


def _scaled(controller: str, normalised: dict, delta: float) -> dict:
    return scaling.scale_gains(controller, normalised, delta)


def _simulate_candidates(controller, certified, deltas, objective, model, duration, progress):
    """Per candidate: the objective of every joint, tracking scenario with the candidate on all joints."""
    from ..gains import GainSet
    from ..simulate.experiments import simulate_gains

    key = "max_tau" if objective == "torque" else "rmse"
    values = []
    for i, c in enumerate(certified):
        per_joint = [_scaled(controller, c.get("gains", c), d) for d in deltas]
        gains = {k: np.array([g[k] for g in per_joint]) for k in ("k1", "k2", "k3")}
        res = simulate_gains(GainSet(controller, gains, np.asarray(deltas), "<candidate>"), "tracking",
                             model=model, duration=duration)
        v = res.metric(key)
        values.append(np.where(np.isfinite(v), v, np.inf))
        if progress:
            progress(i + 1, len(certified))
    return np.array(values).reshape(len(certified), len(deltas))


def _simulate_on(queue, controller, cands, deltas, objective, model, duration, progress):
    """:func:`_simulate_candidates` split into one chunk per worker of ``queue`` (rows in order)."""
    n = max(1, min(queue.capacity, len(cands)))
    chunks = [cands[i::n] for i in range(n)]
    rows = queue.map(_simulate_candidates, [(controller, c, deltas, objective, model, duration, None) for c in chunks],
                     progress and (lambda done, total: progress(done * len(cands) // total, len(cands))))
    out = np.empty((len(cands), len(deltas)))
    for i, r in enumerate(rows):
        out[i::n] = r
    return out


def _neighbours(c: dict) -> List[dict]:
    return [{"k1": c["k1"] * a, "k2": c["k2"] * b, "k3": c["k3"]} for a in (1.0, *REFINE) for b in (1.0, *REFINE)
            if (a, b) != (1.0, 1.0)]


def synthesise(controller: str, deltas: Sequence[float], joints: Optional[Sequence[int]] = None,
               family: str = "auto", objective: str = "torque", require: str = "proof", model=None,
               duration: float = 10.0, executor=None, say: Optional[Callable[[str], None]] = None,
               progress_factory: Optional[Callable[[str, int], Callable]] = None,
               grid: Optional[dict] = None, bracket: bool = False, strategy: Optional[str] = None) -> SynthesisResult:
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
    bracket : also the Delta bracket of every chosen joint's gains (:mod:`.chosen_bracket`; each
        report's ``bracket``), on the same workers, when every joint reached ``require``
    strategy : name of the point strategy of the candidates' certification
        (:data:`.point_verdict.POINT_STRATEGIES`; None: the default, resolved here and passed to every job)
    """
    from .point_verdict import strategy_name

    strategy = strategy_name(strategy)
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
    with JobQueue(executor) as queue:       # one set of workers for every stage
        if objective == "margin":
            chosen, values, results, notes = _by_margin(controller, cands, joints, family, require, queue, say, bar,
                                                        strategy)
            lazy = None
        else:
            chosen, values, results, notes, lazy = _by_simulation(controller, cands, deltas, joints, family, require,
                                                                  objective, model, duration, queue, say, bar,
                                                                  strategy)
        normalised = [c["gains"] for c in chosen]
        per_joint = [_scaled(controller, c, deltas[j - 1]) for c, j in zip(normalised, joints)]
        gains = {k: np.array([g[k] for g in per_joint]) for k in ("k1", "k2", "k3")}
        say("verifying the chosen gains at each joint's Delta")
        reports = final_reports(controller, gains, deltas[np.array(joints) - 1], joints, chosen, require, queue,
                                lazy, strategy)
        bad = [f"{r.joint} ({r.verdict})" for r in reports if not level_ok(r.verdict, require)]
        if bracket and not bad:
            from .chosen_bracket import bracket_on_queue

            notes.append(bracket_on_queue(controller, reports, family, queue, say, bar))
    if bad:
        raise SynthesisFailed(f"the chosen gains of joint(s) {', '.join(bad)} did not reach '{require}' when "
                              f"verified at their own Delta; nothing is reported as certified")
    from ..lyapunov.robot_record import model_record

    return SynthesisResult(controller, deltas[np.array(joints) - 1], joints, normalised, gains, reports,
                           results, objective, values, time.perf_counter() - t0, notes, model_record(model))


def _none_certified(n, family, require):
    return SynthesisFailed(f"no candidate of the {n}-point grid reached the level '{require}' "
                           f"with family {family}; try --family gf6 or --require numeric")


def _by_margin(controller, cands, joints, family, require, queue, say, bar, strategy=None):
    """Every candidate certified (with its largest Delta); the one with the largest for every joint."""
    say(f"certifying {len(cands)} normalised candidates at Delta = 1 ({family}, require {require})")
    results = certify_all(controller, cands, family, require, True, queue, bar("certify", len(cands)), strategy)
    certified = [r for r in results if r["ok"]]
    if not certified:
        raise _none_certified(len(cands), family, require)
    best = max(certified, key=lambda r: r["largest_delta"] or 0.0)
    return ([best] * len(joints), [best["largest_delta"]] * len(joints), results,
            [f"{len(certified)} of {len(cands)} grid candidates certified ({require})"])


def _by_simulation(controller, cands, deltas, joints, family, require, objective, model, duration, queue, say, bar,
                   strategy=None):
    """Every candidate simulated (cheap), then certified lazily in the order of each joint's objective;
    one refinement round around each joint's choice.  The same choice as certifying every candidate
    first and taking each joint's best certified one."""
    from ..symbolic_model import build_model

    model = build_model() if model is None else model
    say(f"simulating {len(cands)} normalised candidates scaled to each joint's Delta ({objective})")
    vals = _simulate_on(queue, controller, cands, deltas, objective, model, duration, bar("simulate", len(cands)))
    simulated = {}      # neighbours simulated ahead of the refinement, by gains

    def simulate(cs):
        todo = [c for c in cs if LazyCertifier.key(c) not in simulated]
        if todo:
            rows = _simulate_candidates(controller, todo, deltas, objective, model, duration, None)
            simulated.update(zip(map(LazyCertifier.key, todo), rows))
        return np.array([simulated[LazyCertifier.key(c)] for c in cs])

    lazy = LazyCertifier(controller, family, require, queue, strategy)
    say(f"certifying candidates at Delta = 1 in the order of each joint's {objective} ({family}, require {require})")
    choice = lazy.choose(cands, vals, joints, ahead=lambda c: list(zip(_neighbours(c), simulate(_neighbours(c)))))
    if any(i is None for i in choice.values()):
        raise _none_certified(len(cands), family, require)
    first = lazy.needed(cands, vals, joints, choice)
    notes = [f"{sum(r['ok'] for r in first)} of {len(first)} grid candidates certified ({require}; "
             f"certified in the order of each joint's objective until one was: {len(cands) - len(first)} of "
             f"{len(cands)} never needed)"]
    extra = [n for i in sorted(set(choice.values())) for n in _neighbours(cands[i])]
    say(f"refining: {len(extra)} neighbours of the chosen candidates")
    pool = cands + extra
    vals = np.vstack([vals, simulate(extra)])

    def final(j, i):
        job = _final_args(controller, lazy.done[lazy.key(pool[i])], deltas[j - 1], j, require, lazy.strategy)
        return _final_key(job), _final_job, job

    choice = lazy.choose(pool, vals, joints, final=final)
    used = lazy.needed(pool, vals, joints, choice)
    grid_keys = {lazy.key(c) for c in cands}
    more = [r for r in used if lazy.key(r["gains"]) not in grid_keys]
    notes.append(f"refinement: {sum(r['ok'] for r in more)} of {len(more)} neighbours certified "
                 f"({len(extra) - len(more)} never needed)")
    chosen = [lazy.done[lazy.key(pool[choice[j]])] for j in joints]
    values = [float(vals[choice[j], j - 1]) for j in joints]
    return chosen, values, used, notes, lazy


class SynthesisFailed(Exception):
    """No certified gains were found in the search space (exit status 1, not bad input)."""


def scaled_certificate(controller, candidate: dict, gains: dict, delta: float) -> list:
    """The certificate of a normalised candidate (Delta = 1) mapped to ``gains`` at ``delta`` by the
    scaling law, as exact rationals: [(family, terms, coefficients)], or [] when it has none."""
    from ..lyapunov import scaled_coefficients

    if not candidate.get("terms") or candidate.get("coefficients") is None:
        return []
    fam, terms = candidate["family"], candidate["terms"]
    coeffs, exact = scaled_coefficients(controller, fam, terms, candidate["gains"], candidate["coefficients"],
                                        gains, delta)
    return [(fam, terms, coeffs)] if exact else []


def _final_job(controller, gains, delta, joint, candidate, require, strategy=None):
    from ..lyapunov import verify_joint
    from .point_verdict import point_strategy

    given = scaled_certificate(controller, candidate, gains, delta) if require == "proof" else []
    return verify_joint(controller, gains, delta, joint, candidate.get("family") or "auto",
                        use_proof=(require == "proof"), bisect=False, paper=False, refute_sim=False, given=given,
                        split=point_strategy(strategy).split)


def _final_key(job) -> tuple:
    """Final jobs with the same gains, Delta and candidate give the same report (up to the joint)."""
    controller, gains, delta, _, candidate, require, strategy = job
    return ("final", controller, tuple(gains.values()), delta, repr(candidate.get("gains")), candidate.get("family"),
            require, strategy)


def _final_args(controller, candidate, delta, joint, require, strategy=None) -> tuple:
    """The arguments of :func:`_final_job` for ``joint`` (its Delta ``delta``) given ``candidate``."""
    gains = {k: float(v) for k, v in _scaled(controller, candidate["gains"], delta).items()}
    return controller, gains, float(delta), joint, candidate, require, strategy


def final_reports(controller, gains, deltas, joints, candidates, require, queue, lazy=None, strategy=None):
    """verify_joint for every synthesised joint at its own Delta (the evidence), the chosen candidate's
    certificate scaled to the joint's gains proven first (:func:`scaled_certificate`).  Joints with the
    same gains, Delta and candidate share one verification (the report is copied, joint renumbered).
    With ``lazy`` (the search's :class:`LazyCertifier`) the verifications it ran ahead are used."""
    import copy

    jobs = [(controller, {k: float(v[i]) for k, v in gains.items()}, float(deltas[i]), joints[i], candidates[i],
             require, strategy) for i in range(len(joints))]
    unique = {}
    for job in jobs:
        unique.setdefault(_final_key(job), job)
    if lazy is None:
        done = dict(zip(unique, queue.map(_final_job, list(unique.values()))))
    else:
        done = lazy.run_finals(_final_job, unique)
    out = []
    for job in jobs:
        rep = done[_final_key(job)]
        if rep.joint != job[3]:
            rep = copy.deepcopy(rep)
            rep.joint = job[3]
        out.append(rep)
    return out


def write_outputs(result: SynthesisResult, out_path) -> dict:
    """Write the gains file and, beside it, the certificate (``<stem>.certificate.json``).

    Both are written atomically; returns their paths.
    """
    from pathlib import Path

    from ..gains import save_gains
    from ..lyapunov.certificate import write_certificate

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
    brackets, block = [], None
    if result.reports and all(r.bracket is not None for r in result.reports):
        from ..lyapunov.bracket_certificate import bracket_json
        from .chosen_bracket import gains_file_block

        brackets = [bracket_json(i + 1, r.controller, r.gains, r.bracket) for i, r in enumerate(result.reports)]
        block = gains_file_block([r.bracket for r in result.reports])
        header += ("\nbracket: per joint, the largest Delta proven and the smallest refuted (rad/s^3); "
                   "their evidence is in the certificate's brackets")
    # both written to temporary files first; only when both are complete is the pair moved into
    # place (the certificate first: the inner block's move runs first), and any failure removes both
    with replacing(out) as tmp_gains, replacing(cert) as tmp_cert:
        write_certificate(tmp_cert, entries, brackets, robot=result.robot)
        save_gains(result.gainset(), tmp_gains, header, bracket=block)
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
    if any(r.bracket is not None for r in result.reports):
        from .chosen_bracket import bracket_table

        lines += bracket_table(result)
    return "\n".join(lines)

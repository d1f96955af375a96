"""The synthesis report: Delta, synthesised and paper gains, verdicts, tracking metrics, figures.

:func:`build_report` runs the pipeline (estimate Delta -> synthesise certified gains ->
verify the paper's Table 1 gains at the same Delta -> simulate both in the tracking
scenario -> figures) and :func:`write_markdown` writes one Markdown file a researcher
can attach to a paper, with every verdict's basis stated.  The paper's Table 1 gains are
compared only on the shipped exoskeleton (:func:`compares_with_paper`); on any other robot,
of any number of joints, the report holds the synthesised gains alone.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ..errors import InputError
from ..files import atomic_write


@dataclass
class Report:
    controller: str
    deltas: np.ndarray
    delta_basis: str
    synthesis: object          # SynthesisResult
    paper_gains: object        # GainSet (None: no Table 1 comparison, not the shipped exoskeleton)
    paper_reports: list        # JointReport per joint (None without the comparison)
    sim_synth: object          # SimulationResult
    sim_paper: object          # SimulationResult (None without the comparison)
    figures: dict = field(default_factory=dict)
    seconds: float = 0.0
    robot_notes: tuple = ()    # statements of the robot description (e.g. a default uncertainty set)
    robot: str = "the shipped exoskeleton"   # RobotDescription.label
    bracketed: bool = False    # the Delta brackets of both gain sets were computed (report.bracket of each)


def compares_with_paper(model) -> bool:
    """Whether the report compares with the paper's Table 1: only on the shipped exoskeleton."""
    return model is None or model.robot.is_shipped


def check_report(controller: str, model) -> None:
    """Every check :func:`build_report` needs, done before any work (InputError, one line)."""
    from ..paper import paper_gainset

    n = 5 if model is None else model.n
    if compares_with_paper(model) and paper_gainset(controller).n_joints != n:
        raise InputError(f"the robot has {n} joints, the paper's Table 1 has {paper_gainset(controller).n_joints}")


def build_report(controller: str, deltas, delta_basis: str, out_dir, objective: str = "torque",
                 family: str = "auto", require: str = "proof", model=None, duration: float = 10.0,
                 say: Optional[Callable[[str], None]] = None, progress_factory=None,
                 bracket: bool = False) -> Report:
    """Run the whole pipeline; figures go to ``out_dir``.  ``model`` None: the shipped exoskeleton.

    ``bracket``: the Delta bracket (largest Delta proven, smallest refuted) of every joint of the
    synthesised gains (:mod:`.chosen_bracket`) and of the paper's, in the table and the certificate."""
    from ..gains import GainSet
    from ..lyapunov import verify_gains
    from ..paper import paper_gainset
    from ..parallel import default_workers
    from ..simulate.experiments import simulate_gains
    from ..simulate.plots import write_plots
    from .gain_search import synthesise, write_outputs

    check_report(controller, model)
    t0 = time.perf_counter()
    say = say or (lambda m: None)
    out = Path(out_dir)
    deltas = np.asarray(deltas, float)
    syn = synthesise(controller, deltas, None, family, objective, require, model, duration, say=say,
                     progress_factory=progress_factory, bracket=bracket)
    out.mkdir(parents=True, exist_ok=True)
    files = write_outputs(syn, out / "synthesised_gains.yaml")
    paper = paper_reports = sim_p = None
    if compares_with_paper(model):
        paper = paper_gainset(controller)
        say("verifying the paper's Table 1 gains at the same Delta")
        more = {"bracket": True, "workers": default_workers()} if bracket else {}
        paper_reports = verify_gains(paper, deltas, family=family, use_proof=(require == "proof"), bisect=True,
                                     progress=say, **more).joints
    say("simulating " + ("both gain sets" if paper else "the synthesised gains") + " in the tracking scenario")
    sim_s = simulate_gains(GainSet(controller, syn.gains, deltas, "synthesised"), "tracking", model=model,
                           duration=duration)
    if paper is not None:
        sim_p = simulate_gains(paper, "tracking", model=model, duration=duration)
    figs = {}
    for name, res in (("synthesised", sim_s), ("paper", sim_p)):
        if res is not None:
            figs[name] = [Path(p) for p in write_plots([res], out / f"figures_{name}")]
    figs["files"] = files
    return Report(controller, deltas, delta_basis, syn, paper, paper_reports, sim_s, sim_p, figs,
                  time.perf_counter() - t0, tuple(model.robot.notes) if model is not None else (),
                  "the shipped exoskeleton" if model is None else model.robot.label, bracket)


def _fmt(x, spec=".4g"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n.s." if isinstance(x, float) else "-"
    return format(x, spec)


def _joint(rep: Report, j: int) -> str:
    """The joint cell of a table: number and name in the robot description, e.g. "4 (elbow_flexion_extension)"."""
    robot = rep.sim_synth.robot
    return f"{j + 1}" if robot is None else f"{j + 1} ({robot.joint_names[j]})"


_DELTA_HEAD = {False: "largest certifiable Delta", True: "Delta bracket: proven / refuted (ratio)"}


def _delta_cell(rep: Report, r, synthesised: bool = False) -> str:
    """The Delta column of a joint report: its bracket, or (without brackets) the paper gains' largest
    certifiable Delta of the search ("-" for the synthesised gains, certified at their own Delta)."""
    from ..lyapunov.report import bracket_cell

    if rep.bracketed:
        return "-" if r.bracket is None else bracket_cell(r.bracket)
    return "-" if synthesised else _fmt(r.largest_delta)


def _metrics_table(rep: Report, n: int) -> list:
    """The tracking metrics per joint: synthesised, and the paper's gains beside them if compared."""
    sets = [("synth", rep.sim_synth)] + ([("paper", rep.sim_paper)] if rep.sim_paper is not None else [])
    heads = [f"RMSE {s} (rad)" for s, _ in sets] + [f"settling {s} (s)" for s, _ in sets]
    heads += [f"max abs tau {s} (N m)" for s, _ in sets]
    L = ["| joint | " + " | ".join(heads) + " |", "|---|" + "---|" * len(heads)]
    for j in range(n):
        m = [sim.metrics[j] for _, sim in sets]
        cells = ([f"{x['rmse']:.4f}" for x in m] + [_fmt(x["settling_time"], ".3f") for x in m]
                 + [f"{x['max_tau']:.4g}" for x in m])
        L.append(f"| {_joint(rep, j)} | " + " | ".join(cells) + " |")
    return L


def write_markdown(rep: Report, out_dir) -> Path:
    """Write ``report.md`` into ``out_dir`` (atomically) and return its path."""
    out = Path(out_dir)
    name = {"dic": "DIC", "3sta": "3-STA"}[rep.controller]
    syn, n, paper = rep.synthesis, len(rep.deltas), rep.paper_reports is not None
    L = [f"# {name} gains for the Delta this robot produces", "",
         f"Generated by `exo-verify report` in {rep.seconds:.0f} s on {rep.robot}.", "",
         "## Delta per joint", "", f"Basis: {rep.delta_basis}", "",
         "| joint | " + " | ".join(_joint(rep, j) for j in range(n)) + " |",
         "|---|" + "---|" * n,
         "| Delta (rad/s^3) | " + " | ".join(f"{d:.4g}" for d in rep.deltas) + " |", "",
         "## Gains and verdicts", "",
         f"Synthesised: objective `{syn.objective}`, {'; '.join(syn.notes)}. "
         "Certification ran on normalised gains at Delta = 1 and was scaled per joint by the exact "
         "homogeneity law; every synthesised joint was then verified again at its own Delta.", "",
         f"| joint | set | k1 | k2 | k3 | verdict (family) | {_DELTA_HEAD[rep.bracketed]} | rests on |",
         "|---|---|---|---|---|---|---|---|"]
    for j in range(n):
        r = syn.reports[j]
        g = {k: syn.gains[k][j] for k in ("k1", "k2", "k3")}
        L.append(f"| {_joint(rep, j)} | synthesised | {g['k1']:.4g} | {g['k2']:.4g} | {g['k3']:.4g} | "
                 f"{r.verdict} ({r.family}) | {_delta_cell(rep, r, synthesised=True)} | {r.rests_on} |")
        if paper:
            p = rep.paper_reports[j]
            L.append(f"| {_joint(rep, j)} | paper Table 1 | {p.gains['k1']:.4g} | {p.gains['k2']:.4g} | "
                     f"{p.gains['k3']:.4g} | {p.verdict} ({p.family or '-'}) | {_delta_cell(rep, p)} | "
                     f"{p.rests_on} |")
    if not paper:
        L += ["", "The paper's Table 1 gains are compared only on the shipped exoskeleton."]
    if rep.bracketed:
        L += ["", "Delta bracket: the largest Delta with an interval proof (it holds for every smaller Delta) / "
              "the smallest Delta refuted (k3 by the necessary condition, exact; * by a divergence witness, "
              "simulation evidence), and their ratio: how much perturbation the gains tolerate, whatever the "
              "Delta they were verified at. Both ends of every bracket are in the certificate beside the "
              "synthesised gains (synthesised joints) and are replayed by `exo-verify check`."]
    L += ["", "Verdict levels: **proven** (interval branch-and-bound proof of V > 0 and worst-case V-dot < 0 "
          "on a homogeneous section (every dilation orbit) for the exact coefficients in the certificate), "
          "**numerically verified** (LP + exchange + dense re-check; sampled evidence, not a proof), **not certified** "
          "(no coefficients found in the families tried; says nothing about stability), **refuted** "
          "(a necessary condition fails or a divergence witness diverged).", "",
          f"Files: gains `{rep.figures['files']['gains'].name}`, certificate "
          f"`{rep.figures['files']['certificate'].name}` (re-check with `exo-verify check`).", "",
          f"## Tracking scenario ({'section 4.1, ' if paper else ''}eq. 30)", "",
          f"Plant: {rep.sim_synth.plant}; {rep.sim_synth.initial['text']}; "
          f"loop: {rep.sim_synth.options.describe(rep.sim_synth.controller)}; "
          f"settling band {rep.sim_synth.band:g} rad.",
          ""]
    L += _metrics_table(rep, n)
    L += ["", "## Figures", ""]
    for label in ("synthesised", "paper")[:2 if paper else 1]:
        for p in rep.figures[label]:
            L.append(f"![{label} {p.stem}]({p.relative_to(out).as_posix()})")
    L += ["", "Our robot model differs from the paper's (which publishes no inertial parameters); see the "
          "robot file for the sources and assumptions. Delta is an estimate from sampled plants along the "
          "scenario, not a proven bound on the perturbation."]
    L += [f"Robot note: {note}" for note in rep.robot_notes]
    path = out / "report.md"
    atomic_write(path, "\n".join(L) + "\n")
    return path

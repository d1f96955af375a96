"""The paper's experiments (section 4): runs, tables shaped like Tables 3 and 4, Monte Carlo.

* :func:`simulate_gains` runs one gains file in one scenario and returns a
  :class:`SimulationResult` (per-joint metrics, the time series, a printable table).
* :func:`format_comparison` prints Table 3 (settling times) and Table 4 (RMSE and maximum
  torque) with one column per controller and the paper's numbers beside ours.  Our
  model is not the paper's (the paper does not publish its inertial data), so the
  numbers are expected to differ; they are printed for orientation only.
* :func:`monte_carlo` runs many sampled plants (eq. 2) through a compiled rollout that keeps
  running sums instead of time series (``kind="metrics"`` of :func:`.loop.compiled_rollout`),
  run plant by plant on a pool of threads, and reports the distribution of
  RMSE, maximum torque and settling time per joint.

The "true" plant of a single run is, by default, one plant drawn from the robot file's
uncertainty block with seed 0 (``plant="sampled"``); ``plant="nominal"`` runs the exact model.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..errors import InputError
from ..files import replacing
from ..progress import ProgressBar
from . import metrics as mt
from .loop import LoopOptions, Rollout, n_steps_for, simulate
from .scenarios import DEFAULT_DURATION, get_scenario
from .torque import CONTROLLER_LABEL

#: The paper's Table 3 (settling time, s) and Table 4 (RMSE rad, max torque N m), joints 1..5.
PAPER = {
    "settling_time": {"3sta": [1.517, 1.617, 2.597, 2.456, 0.965], "dic": [1.981, 3.073, 2.967, 2.479, 1.514],
                      "ntsmc": [4.181, 4.238, 3.278, 3.004, 3.781]},
    "rmse": {"3sta": [0.2920, 0.2812, 0.2398, 0.0514, 0.1198], "dic": [0.2634, 0.3169, 0.2077, 0.0841, 0.1039],
             "ntsmc": [0.6335, 0.6127, 0.4502, 0.1455, 0.3427]},
    "max_tau": {"3sta": [6.947, 11.92, 0.8974, 0.6876, 0.0490], "dic": [30.90, 29.54, 0.8383, 1.2094, 0.1853],
                "ntsmc": [12.16, 47.9, 8.287, 2.422, 0.4854]},
}


#: Settling times the paper reports for its 3-STA rehabilitation exercises (section 4.3), 0-based joint -> s.
PAPER_REHAB = {"shoulder-rotation": {2: 0.996, 3: 1.329}, "reaching": {0: 1.365, 3: 0.953}}


@dataclass
class SimulationResult:
    """One controller in one scenario.

    Attributes
    ----------
    controller, scenario : str
    metrics : list of dict, one per joint: rmse (rad), max_tau (N m), settling_time (s, NaN =
        not settled), chattering (N m), energy (N^2 m^2 s)
    rollout : Rollout           the time series
    options : LoopOptions
    plant : str                 which true plant was simulated
    band : float                settling band (rad)
    gains_source : str
    initial : dict              the scenario's initial state and error (:meth:`.Scenario.initial_json`)
    robot : RobotDescription    the simulated robot (its joint names label tables, JSON and figures)
    """

    controller: str
    scenario: str
    metrics: list
    rollout: Rollout
    options: LoopOptions
    plant: str
    band: float
    gains_source: str = ""
    extra: dict = field(default_factory=dict)
    initial: dict = field(default_factory=dict)
    robot: object = None

    def metric(self, name: str) -> np.ndarray:
        """One metric for every joint, shape (n,)."""
        return np.array([m[name] for m in self.metrics])

    def format_table(self) -> str:
        """Per-joint metrics of this run as a text table."""
        lines = [f"{CONTROLLER_LABEL[self.controller]} in scenario '{self.scenario}' "
                 f"({self.rollout.t[-1]:g} s; plant: {self.plant})",
                 f"  {self.initial.get('text', 'initial state: not recorded')}",
                 *([f"  {self.robot.joints_line()}"] if self.robot is not None else []),
                 f"  loop: {self.options.describe(self.controller)}",
                 f"  settling time: last time |e| > {self.band:g} rad; chattering: mean |second difference "
                 f"of tau|; energy: sum tau^2 h",
                 f"  {'joint':>5} {'RMSE rad':>10} {'max|tau| Nm':>12} {'settle s':>9} {'chatter Nm':>11} "
                 f"{'energy':>10}"]
        for j, m in enumerate(self.metrics):
            lines.append(f"  {j + 1:>5} {m['rmse']:>10.4f} {m['max_tau']:>12.4f} {_settle(m['settling_time']):>9} "
                         f"{m['chattering']:>11.3g} {m['energy']:>10.4g}")
        return "\n".join(lines)

    def to_json(self) -> dict:
        joints = {} if self.robot is None else {"joints": self.robot.joints_json()}
        return {"controller": self.controller, "scenario": self.scenario, "duration": float(self.rollout.t[-1]),
                **joints, "plant": self.plant, "initial_state": self.initial,
                "loop": self.options.describe(self.controller),
                "settling_band": self.band,
                "gains": self.gains_source,
                "metrics": [{k: _json_number(v) for k, v in m.items()} for m in self.metrics],
                "rollout_seconds": self.rollout.seconds, **self.extra}


def _json_number(x):
    """A float for JSON: None for NaN (not settled) and for +-inf (a diverged run)."""
    return x if math.isfinite(x) else None


def _settle(x: float) -> str:
    return "n.s." if math.isnan(x) else f"{x:.3f}"


def true_plant(model, plant: str = "sampled", seed: int = 0) -> tuple:
    """(parameters, description) of the simulated plant: ``nominal`` or one ``sampled`` plant (eq. 2)."""
    if plant == "nominal":
        return model.p_nominal.copy(), "exact model (nominal parameters)"
    if plant == "sampled":
        p = model.sample_parameters(np.random.default_rng(seed), 1)[0]
        return p, f"one plant drawn uniformly from the uncertainty set (seed {seed})"
    raise InputError(f"unknown plant '{plant}': choose nominal or sampled")


def check_joint_count(gainset, model) -> None:
    """InputError when the gains file's joint count differs from the robot's."""
    if gainset.n_joints not in (1, model.n):
        raise InputError(f"{gainset.source}: {gainset.n_joints} joints in the gains file, but "
                         f"{model.robot.label} has {model.n}")


def simulate_gains(gainset, scenario: str = "tracking", model=None, duration: float = DEFAULT_DURATION,
                   options: Optional[LoopOptions] = None, plant: str = "sampled", seed: int = 0,
                   band: float = mt.DEFAULT_BAND) -> SimulationResult:
    """Simulate one :class:`~exo_verify.gains.GainSet` in ``scenario``; see :class:`SimulationResult`."""
    from ..symbolic_model import build_model

    model = build_model() if model is None else model
    options = options or LoopOptions()
    if not (band > 0 and math.isfinite(band)):
        raise InputError(f"settling band must be positive, got {band}")
    check_joint_count(gainset, model)
    sc = get_scenario(scenario, model.n).on(model.robot)
    p, desc = true_plant(model, plant, seed)
    r = simulate(model, sc, gainset.controller, gainset.gains, p, duration, options)
    m = mt.all_metrics(r.t, r.e, r.tau, options.h, band)
    per_joint = [{k: float(v[j]) for k, v in m.items()} for j in range(model.n)]
    finite = bool(np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.tau)))
    if not finite:
        desc += "; THE RUN DIVERGED (non-finite states): its metrics are meaningless"
    return SimulationResult(gainset.controller, sc.name, per_joint, r, options, desc, band, gainset.source,
                            {"build_seconds": r.extra.get("build_seconds", 0.0), "diverged": not finite},
                            sc.initial_json(), model.robot)


def format_comparison(results: list) -> str:
    """Tables shaped like the paper's Tables 3 and 4 (one column per controller, paper values beside)."""
    n, robot = len(results[0].metrics), results[0].robot
    shipped = robot is None or robot.is_shipped     # the paper's numbers are of the shipped exoskeleton
    with_paper = results[0].scenario == "tracking" and n == 5 and shipped
    note = ("paper = the paper's Tables 3-4 (its model and data differ from ours: the paper publishes neither "
            "its inertial parameters nor its settling-time definition)" if with_paper else
            "the paper reports no RMSE / torque table for this scenario" if shipped else
            "not compared with the paper's Tables 3-4 (they are of the paper's robot)")
    labels = [CONTROLLER_LABEL[r.controller] for r in results]

    def cell(r, name, j, fmt):
        ours = r.metrics[j][name]
        ours_s = _settle(ours) if name == "settling_time" else format(ours, fmt)
        if not with_paper:
            return ours_s
        return f"{ours_s} ({PAPER[name][r.controller][j]:{fmt}})"

    w = 19 if with_paper else 16
    out = [f"Scenario '{results[0].scenario}', {results[0].rollout.t[-1]:g} s, plant: {results[0].plant}",
           results[0].initial.get("text", "initial state: not recorded"),
           *([robot.joints_line()] if robot is not None else []),
           f"loop: {results[0].options.describe([r.controller for r in results])}", note, "",
           f"Table 3 - settling time (s; last time |e| > {results[0].band:g} rad; n.s. = not settled)"
           + ("  ours (paper)" if with_paper else "")]
    out.append(f"{'':8}" + "".join(f"{'Joint ' + str(j + 1):>{w}}" for j in range(n)))
    for r, lab in zip(results, labels):
        out.append(f"{lab:8}" + "".join(f"{cell(r, 'settling_time', j, '.3f'):>{w}}" for j in range(n)))
    rehab = PAPER_REHAB.get(results[0].scenario) if shipped else None
    if rehab:
        out.append("paper, section 4.3 (3-STA, its own exercise, initial state, model and settling definition): "
                   + ", ".join(f"joint {j + 1} {v:.3f} s" for j, v in rehab.items()))
    out += ["", "Table 4 - RMSE (rad, eq. 32) and maximum |tau| (N m)" + ("  ours (paper)" if with_paper else "")]
    out.append(f"{'':8}" + "".join(f"{'RMSE ' + lab:>{w}}" for lab in labels)
               + "".join(f"{'max|tau| ' + lab:>{w}}" for lab in labels))
    for j in range(n):
        out.append(f"{'Joint ' + str(j + 1):8}" + "".join(f"{cell(r, 'rmse', j, '.4f'):>{w}}" for r in results)
                   + "".join(f"{cell(r, 'max_tau', j, '.4g'):>{w}}" for r in results))
    out += ["", "Chattering (N m, mean |tau_k+1 - 2 tau_k + tau_k-1|) and energy (N^2 m^2 s, sum tau^2 h)"]
    out.append(f"{'':8}" + "".join(f"{'chat. ' + lab:>12}" for lab in labels)
               + "".join(f"{'energy ' + lab:>14}" for lab in labels))
    for j in range(n):
        out.append(f"{'Joint ' + str(j + 1):8}" + "".join(f"{r.metrics[j]['chattering']:>12.3g}" for r in results)
                   + "".join(f"{r.metrics[j]['energy']:>14.4g}" for r in results))
    return "\n".join(out)


@dataclass
class MonteCarloResult:
    """Distribution over sampled plants: rmse, max_tau, settling_time arrays (n_plants, n_joints);
    ``joints`` the robot's joints (:meth:`RobotDescription.joints_json`) for the JSON report."""

    controller: str
    scenario: str
    rmse: np.ndarray
    max_tau: np.ndarray
    settling_time: np.ndarray
    seconds: float
    build_seconds: float
    description: str
    joints: list = field(default_factory=list)

    def format_table(self) -> str:
        lines = [self.description,
                 f"{len(self.rmse)} rollouts in {self.seconds:.2f} s (+ build {self.build_seconds:.2f} s)",
                 f"{'joint':>5} | {'RMSE rad: mean':>14} {'p5':>8} {'p50':>8} {'p95':>8} {'max':>8} | "
                 f"{'max|tau| Nm: mean':>17} {'p5':>8} {'p50':>8} {'p95':>8} {'max':>8} | {'not settled':>11}"]
        for j in range(self.rmse.shape[1]):
            r, t = self.rmse[:, j], self.max_tau[:, j]
            with np.errstate(invalid="ignore"):
                qr, qt = np.percentile(r, [5, 50, 95]), np.percentile(t, [5, 50, 95])
            ns = int(np.sum(np.isnan(self.settling_time[:, j])))
            lines.append(f"{j + 1:>5} | {r.mean():>14.4f} {qr[0]:>8.4f} {qr[1]:>8.4f} {qr[2]:>8.4f} {r.max():>8.4f} | "
                         f"{t.mean():>17.4f} {qt[0]:>8.4f} {qt[1]:>8.4f} {qt[2]:>8.4f} {t.max():>8.4f} | {ns:>11}")
        return "\n".join(lines)

    def to_json(self) -> dict:
        def stats(a):
            with np.errstate(invalid="ignore"):
                return _stats(a)

        def _stats(a):
            vals = {"mean": a.mean(0), "p5": np.percentile(a, 5, 0), "p50": np.percentile(a, 50, 0),
                    "p95": np.percentile(a, 95, 0), "max": a.max(0)}
            return {k: [_json_number(float(x)) for x in v] for k, v in vals.items()}
        return {"controller": self.controller, "scenario": self.scenario, "n_plants": int(len(self.rmse)),
                "seconds": self.seconds, "rmse": stats(self.rmse), "max_tau": stats(self.max_tau),
                "not_settled": np.sum(np.isnan(self.settling_time), 0).tolist(), "description": self.description,
                "joints": self.joints}


def monte_carlo(gainset, n_plants: int = 1000, scenario: str = "tracking", model=None,
                duration: float = DEFAULT_DURATION, options: Optional[LoopOptions] = None, seed: int = 0,
                band: float = mt.DEFAULT_BAND, workers: int = 2, chunk: int = 50,
                progress: bool = True, executor=None) -> MonteCarloResult:
    """Roll out ``n_plants`` plants sampled from the uncertainty set (eq. 2) through one compiled rollout.

    The metrics rollout (:func:`.loop.metrics_rollout_function`: final state, sum of e^2, peak
    torque, last time outside the band; compiled, a C loop) runs once per plant, ``workers``
    plants at a time on a pool of that many threads; the last sample is added here, with the
    definitions of :mod:`.metrics` (:func:`.mc_chunks.evaluate_plants`).  With ``executor`` (a
    :class:`concurrent.futures.Executor`, e.g. Dask's) every chunk of ``chunk`` plants is one job
    (:func:`.mc_chunks.chunk_job`) that builds the rollout on its worker; the plants are drawn
    here, so the numbers are the same.
    """
    from ..parallel import run_jobs
    from ..symbolic_model import build_model
    from .mc_chunks import chunk_job, evaluate_plants, prepare

    model = build_model() if model is None else model
    options = options or LoopOptions()
    options.check()
    if int(n_plants) != n_plants or n_plants < 1:
        raise InputError(f"--monte-carlo needs a positive number of plants, got {n_plants}")
    if options.integrator != "rk4":
        raise InputError("Monte Carlo runs use the compiled rk4 rollout; drop --integrator")
    check_joint_count(gainset, model)
    n, n_plants = model.n, int(n_plants)
    sc = get_scenario(scenario, n).on(model.robot)
    N = n_steps_for(duration, options.h)
    plants = model.sample_parameters(np.random.default_rng(seed), n_plants)
    chunk = max(1, min(int(chunk), n_plants))
    starts = range(0, n_plants, chunk)
    bar = ProgressBar(n_plants, f"Monte Carlo {CONTROLLER_LABEL[gainset.controller]}", progress)
    prep = None if executor is not None else prepare(model, sc, gainset.controller, gainset.gains, N, options)
    t0 = time.perf_counter()
    if prep is not None:
        build, every = prep.build_seconds, max(1, n_plants // 100)

        def tick(done):
            if done % every == 0 or done == n_plants:
                bar(done)
        chunks = [evaluate_plants(prep, plants, band, workers, tick)]
        where = f"{workers} threads"
    else:
        jobs = [(model.robot, sc.name, gainset.controller, gainset.gains, N, options, band, plants[i:i + chunk])
                for i in starts]
        chunks = run_jobs(chunk_job, jobs, executor, lambda done, total: bar(min(n_plants, done * chunk)))
        build, where = 0.0, f"{len(jobs)} jobs of up to {chunk} plants on the executor (rollout built per worker)"
    res = {k: np.vstack([c[i] for c in chunks]) for i, k in enumerate(("rmse", "max_tau", "settling_time"))}
    seconds = time.perf_counter() - t0
    desc = (f"Monte Carlo: {CONTROLLER_LABEL[gainset.controller]} in '{sc.name}', {duration:g} s, {n_plants} plants "
            f"drawn uniformly from the uncertainty set (seed {seed}), {where}; {sc.initial_text()}; "
            f"{options.describe(gainset.controller)}")
    return MonteCarloResult(gainset.controller, sc.name, res["rmse"], res["max_tau"], res["settling_time"],
                            seconds, build, desc, model.robot.joints_json())


def results_json(results: list, extra: Optional[dict] = None) -> str:
    """JSON text of several results (``--json``)."""
    return json.dumps({"results": [r.to_json() for r in results], **(extra or {})}, indent=2, allow_nan=False)


def write_csv(results: list, path) -> None:
    """The full time series of every result as CSV (atomic write).

    Columns: t, then per controller and joint q_d, q, e (rad), dq (rad/s), tau (N m; the torque
    applied from that sample on, empty at the last sample).
    """
    import csv
    from pathlib import Path

    p = Path(path)
    if p.is_dir():
        raise InputError(f"--csv {path}: is a directory")
    if not p.parent.exists():
        raise InputError(f"--csv {path}: directory {p.parent} does not exist")
    ro0 = results[0].rollout
    n = ro0.q.shape[1]
    header = ["t"] + [f"q_d{j + 1}" for j in range(n)]
    cols = [ro0.t] + [ro0.q_d[:, j] for j in range(n)]
    for r in results:
        ro, c = r.rollout, r.controller
        tau = np.vstack([ro.tau, np.full((1, n), np.nan)])
        for name, arr in (("q", ro.q), ("e", ro.e), ("dq", ro.dq), ("tau", tau)):
            header += [f"{c}_{name}{j + 1}" for j in range(n)]
            cols += [arr[:, j] for j in range(n)]
    data = np.column_stack(cols)
    with replacing(p) as tmp, open(tmp, "x", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in data:
            w.writerow(["" if np.isnan(x) else repr(float(x)) for x in row])

"""One chunk of a Monte Carlo run: the metrics of a block of sampled plants.

:func:`evaluate_chunk` is the single evaluation used by :func:`.experiments.monte_carlo`,
whether the chunk runs here (CasADi ``Function.map`` on threads) or as a remote job
(:func:`chunk_job`, for ``--dask``).  A remote job receives only plain data (the robot
description, scenario name, gains, options and its block of plant parameters), rebuilds the
model and the compiled rollout once per worker process (the C library comes from the disk cache
of :mod:`exo_verify.compile_cache` when the worker shares this machine) and returns plain arrays,
so it is pure and its numbers are those of the local run: each plant is evaluated by the same
compiled code, independently of how the plants are grouped into chunks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import metrics as mt
from .loop import compiled_rollout, rollout_args
from .scenarios import get_scenario


@dataclass
class Prepared:
    """The compiled metrics rollout and its shared inputs (everything but the plants)."""

    f: object
    build_seconds: float
    args: dict
    x0: np.ndarray
    t: np.ndarray
    q_d_end: np.ndarray
    n_steps: int
    mapped: dict = field(default_factory=dict)


def prepare(model, sc, controller: str, gains: dict, n_steps: int, options) -> Prepared:
    f, build = compiled_rollout(model, sc, controller, n_steps, options, kind="metrics")
    args = rollout_args(model, sc, controller, gains, n_steps, options)
    x0 = np.concatenate([sc.q0, sc.dq0, np.zeros(model.n)])
    t = np.arange(n_steps + 1) * options.h
    q_d_end = sc.evaluate(t[-1:])[0][0]
    return Prepared(f, build, args, x0, t, q_d_end, n_steps)


def evaluate_chunk(prep: Prepared, block: np.ndarray, band: float, threads: int) -> tuple:
    """(rmse, max_tau, settling_time), each (m, n), of the m plants of ``block`` (m, n_p)."""
    m, n = len(block), len(prep.q_d_end)
    key = (m, int(threads))
    if key not in prep.mapped:
        # every input but p (index 2) is shared by the plants of a chunk
        prep.mapped[key] = prep.f.map(f"mc_{m}", "thread", m, [0, 1, 3, 4, 5, 6], [],
                                      {"max_num_threads": int(threads)})
    a = prep.args
    x_end, s2, mx, t_out = (np.asarray(v) for v in prep.mapped[key](
        prep.x0, prep.t[:-1].reshape(1, -1), np.asarray(block).T, a["gains"], a["cfg"], a["noise"], band))
    e_end = x_end[:n] - prep.q_d_end.reshape(-1, 1)                      # the last sample, k = N
    with np.errstate(invalid="ignore", over="ignore"):
        rmse = mt.rmse_from_sum(s2 + e_end ** 2, prep.n_steps + 1).T
        st = np.where(t_out < 0, 0.0, t_out)
        settling = np.where(np.abs(e_end) <= band, st, np.nan).T
    return rmse, mx.T, settling


#: per worker process: robot description -> model (so the compiled rollout is memoised too)
_MODELS: dict = {}


def chunk_job(robot, scenario: str, controller: str, gains: dict, n_steps: int, options, band: float,
              block: np.ndarray) -> tuple:
    """A picklable job: :func:`evaluate_chunk` of ``block`` on a worker (one thread)."""
    from ..symbolic_model import build_model

    if robot not in _MODELS:
        _MODELS[robot] = build_model(robot)
    model = _MODELS[robot]
    prep = prepare(model, get_scenario(scenario, model.n), controller, gains, n_steps, options)
    return evaluate_chunk(prep, block, band, 1)

"""The plants of a Monte Carlo run: the metrics of each sampled plant, locally or in chunks.

:func:`evaluate_plants` is the single evaluation used by :func:`.experiments.monte_carlo`,
whether all the plants run here or a chunk of them runs as a remote job (:func:`chunk_job`, for
``--dask``).  Each plant is one call of the compiled metrics rollout (its C loop,
:mod:`.rollout_c`) on NumPy buffers, ``threads`` plants at a time on a pool of exactly that many
threads (the call releases the GIL), taken as threads free up: no barrier between chunks.

A remote job receives only plain data (the robot description, scenario name, gains, options and
its block of plant parameters), rebuilds the model and the compiled rollout once per worker
process (the C library comes from the disk cache of :mod:`exo_verify.compile_cache` when the
worker shares this machine) and returns plain arrays, so it is pure and its numbers are those of
the local run: each plant is evaluated by the same compiled code, independently of how the plants
are grouped into chunks.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..compile_cache import call_numpy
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


def prepare(model, sc, controller: str, gains: dict, n_steps: int, options) -> Prepared:
    """The compiled metrics rollout of ``n_steps`` samples and the inputs every plant shares."""
    f, build = compiled_rollout(model, sc, controller, n_steps, options, kind="metrics")
    args = rollout_args(model, sc, controller, gains, n_steps, options)
    args["noise"] = np.asfortranarray(args["noise"])      # column-major once: each plant's call copies nothing
    x0 = np.concatenate([sc.q0, sc.dq0, np.zeros(model.n)])
    t = np.arange(n_steps + 1) * options.h
    q_d_end = sc.evaluate(t[-1:])[0][0]
    return Prepared(f, build, args, x0, t, q_d_end, n_steps)


def plant_metrics(prep: Prepared, p: np.ndarray, band: float) -> tuple:
    """One plant (parameters p, shape (n_p,)): (x_N (3n), sum_e2, max_tau, t_out (n each)) of the
    metrics rollout, samples k = 0..N-1 (see :func:`.loop.metrics_rollout_function`)."""
    a = prep.args
    out = call_numpy(prep.f, prep.x0, prep.t[:-1].reshape(1, -1), p, a["gains"], a["cfg"], a["noise"], band)
    return tuple(v.ravel() for v in out)


def finish_metrics(prep: Prepared, rows: list, band: float) -> tuple:
    """(rmse, max_tau, settling_time), each (m, n), from m results of :func:`plant_metrics`: the last
    sample k = N is added here, with the definitions of :mod:`.metrics`."""
    n = len(prep.q_d_end)
    x_end, s2, mx, t_out = (np.array([r[i] for r in rows]).T for i in range(4))
    e_end = x_end[:n] - prep.q_d_end.reshape(-1, 1)                      # the last sample, k = N
    with np.errstate(invalid="ignore", over="ignore"):
        rmse = mt.rmse_from_sum(s2 + e_end ** 2, prep.n_steps + 1).T
        st = np.where(t_out < 0, 0.0, t_out)
        settling = np.where(np.abs(e_end) <= band, st, np.nan).T
    return rmse, mx.T, settling


def evaluate_plants(prep: Prepared, plants: np.ndarray, band: float, threads: int, progress=None) -> tuple:
    """(rmse, max_tau, settling_time), each (m, n), of the m plants (m, n_p), ``threads`` at a time.

    ``progress(done)`` is called as plants finish (in order of the plants).
    """
    plants = np.asarray(plants, dtype=float)
    threads = max(1, min(int(threads), len(plants)))
    if threads == 1:
        rows = []
        for i, p in enumerate(plants):
            rows.append(plant_metrics(prep, p, band))
            if progress:
                progress(i + 1)
        return finish_metrics(prep, rows, band)
    with ThreadPoolExecutor(threads) as pool:
        futures = [pool.submit(plant_metrics, prep, p, band) for p in plants]
        rows = []
        for i, fut in enumerate(futures):
            rows.append(fut.result())
            if progress:
                progress(i + 1)
    return finish_metrics(prep, rows, band)


def evaluate_chunk(prep: Prepared, block: np.ndarray, band: float, threads: int) -> tuple:
    """(rmse, max_tau, settling_time), each (m, n), of the m plants of ``block`` (m, n_p)."""
    return evaluate_plants(prep, block, band, threads)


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

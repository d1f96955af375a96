"""Running independent certification jobs in parallel.

Every job of a gain search or a region map is a pure function of its arguments (gains,
Delta, family) returning plain data, so it runs the same on a local process pool (the
default) or on any executor implementing :class:`concurrent.futures.Executor` -- for
example a Dask cluster (``dask.distributed.Client(...).get_executor()``) or Ray
(``ray.util.multiprocessing.Pool`` wrapped, or ``ray``'s concurrent.futures executor), when a
sweep outgrows one machine.  Pass such an executor as ``executor=``
(:mod:`exo_verify.distributed` makes the Dask one for ``--dask``).

A job is retried, not the sweep, when a Dask worker dies: the scheduler re-runs the lost tasks
elsewhere and the executor's futures complete only when a task has finished or failed for good
(``KilledWorker`` after ``distributed.scheduler.allowed-failures`` lost workers), so
:func:`run_jobs` simply waits for every future; the first future that does fail for good cancels
the others and its exception is raised.
"""

from __future__ import annotations

import os
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Callable, Iterable, List, Optional


def default_workers() -> int:
    """Worker processes of the local pool: ``$EXO_VERIFY_WORKERS`` or the number of cores."""
    try:
        return max(1, int(os.environ.get("EXO_VERIFY_WORKERS", "")))
    except ValueError:
        return max(1, os.cpu_count() or 1)


def run_jobs(fn: Callable, jobs: Iterable, executor: Optional[Executor] = None,
             progress: Optional[Callable[[int, int], None]] = None, workers: Optional[int] = None) -> List:
    """``[fn(*job) for job in jobs]`` evaluated in parallel, results in job order.

    ``progress(done, total)`` is called as jobs finish.  With one worker and no executor
    the jobs run in this process (no pickling, easier debugging).  A job that fails (raises,
    or, on Dask, keeps losing its worker) cancels the jobs not yet finished and its exception
    is raised.
    """
    jobs = list(jobs)
    total = len(jobs)
    results: List = [None] * total
    workers = workers or default_workers()
    if executor is None and (workers == 1 or total <= 1):
        for i, job in enumerate(jobs):
            results[i] = fn(*job)
            if progress:
                progress(i + 1, total)
        return results
    own = executor is None
    pool = ProcessPoolExecutor(workers) if own else executor
    futures = {}
    try:
        for i, job in enumerate(jobs):
            futures[pool.submit(fn, *job)] = i
        for done, fut in enumerate(as_completed(futures), 1):
            results[futures[fut]] = fut.result()
            if progress:
                progress(done, total)
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    finally:
        if own:
            pool.shutdown(cancel_futures=True)
    return results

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

import multiprocessing
import os
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Callable, Iterable, List, Optional


def default_workers() -> int:
    """Worker processes of the local pool: ``$EXO_VERIFY_WORKERS`` or the number of cores."""
    try:
        return max(1, int(os.environ.get("EXO_VERIFY_WORKERS", "")))
    except ValueError:
        return max(1, os.cpu_count() or 1)


def _ignore_interrupt() -> None:
    """Initializer of the pool's worker processes: Ctrl-C reaches the whole process group, and the
    parent stops its workers itself (a worker interrupted on its own would print a traceback)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _RecordingContext:
    """The default :mod:`multiprocessing` context, recording every worker process the pool starts
    through it (the pool's ``mp_context``), so that :meth:`LocalPool.stop` can terminate them."""

    def __init__(self, workers: list):
        self._base = multiprocessing.get_context()
        self._workers = workers

    def Process(self, *args, **kwargs):   # the name of the context's own factory
        proc = self._base.Process(*args, **kwargs)
        self._workers.append(proc)
        return proc

    def __getattr__(self, name):
        return getattr(self._base, name)


class LocalPool(ProcessPoolExecutor):
    """A process pool whose workers leave Ctrl-C to this process and whose running jobs
    :meth:`stop` can abandon (the standard pool has no public way to stop a running job).

    ``workers``: the worker processes started so far.
    """

    def __init__(self, workers: int):
        self.workers: list = []
        super().__init__(workers, mp_context=_RecordingContext(self.workers), initializer=_ignore_interrupt)

    def stop(self, terminate: bool) -> None:
        """Shut down; with ``terminate`` the worker processes are killed first instead of waited for."""
        procs = list(self.workers)
        self.shutdown(wait=False, cancel_futures=True)
        if terminate:
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join(2)
        self.shutdown(wait=True)


def local_pool(workers: int) -> LocalPool:
    """A process pool whose workers leave Ctrl-C to this process (see :func:`stop_pool`)."""
    return LocalPool(workers)


def stop_pool(pool: LocalPool, terminate: bool) -> None:
    """Shut ``pool`` down; with ``terminate`` its worker processes are killed first instead of waited
    for (jobs abandoned, or an interrupt)."""
    pool.stop(terminate)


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
    pool = local_pool(workers) if own else executor
    futures = {}
    failed = False
    try:
        for i, job in enumerate(jobs):
            futures[pool.submit(fn, *job)] = i
        for done, fut in enumerate(as_completed(futures), 1):
            results[futures[fut]] = fut.result()
            if progress:
                progress(done, total)
    except BaseException:
        failed = True
        for fut in futures:
            fut.cancel()
        raise
    finally:
        if own:   # after a failure or Ctrl-C the jobs still running are not waited for
            stop_pool(pool, terminate=failed)
    return results


class JobQueue:
    """Jobs submitted one at a time and their results taken as they finish, on one set of workers kept
    for a whole sequence of decisions (a gain synthesis decides what to certify next from what has
    been certified so far).

    The workers are a local pool of ``workers`` processes (default :func:`default_workers`), or the
    given ``executor`` (e.g. Dask's), or, with one worker and no executor, this process: then a job
    runs only when its result is asked for, oldest first.  ``capacity`` (``workers``, default
    :func:`default_workers`) is how many jobs a caller keeps running at once, on a given executor
    too (give a cluster's worker count there).  :meth:`close` abandons the jobs still
    running (a local pool's processes are terminated), so work started speculatively never delays
    the caller.  Use it as a context manager.
    """

    def __init__(self, executor: Optional[Executor] = None, workers: Optional[int] = None):
        import queue

        self.capacity = workers or default_workers()
        self._own = executor is None and self.capacity > 1
        self._executor = local_pool(self.capacity) if self._own else executor
        self._finished: "queue.Queue" = queue.Queue()
        self._waiting: list = []          # this process's jobs, not yet run (key, fn, args)
        self.running = 0

    def submit(self, key, fn: Callable, *args) -> None:
        """Start ``fn(*args)``; its result comes back from :meth:`next_result` with ``key``."""
        self.running += 1
        if self._executor is None:
            self._waiting.append((key, fn, args))
            return
        fut = self._executor.submit(fn, *args)
        finished = self._finished           # abandon() replaces it: late results go nowhere
        fut.add_done_callback(lambda f: finished.put((key, f)))

    def next_result(self):
        """(key, result) of the next job to finish (blocks); a job's exception is raised here."""
        if self.running == 0:
            raise RuntimeError("no job is running")
        if self._waiting:
            key, fn, args = self._waiting.pop(0)
            self.running -= 1
            return key, fn(*args)
        key, fut = self._finished.get()
        self.running -= 1
        return key, fut.result()

    def map(self, fn: Callable, jobs: Iterable, progress: Optional[Callable[[int, int], None]] = None) -> List:
        """``[fn(*job) for job in jobs]`` on these workers, results in job order (the results of jobs
        submitted before that finish meanwhile are dropped)."""
        jobs = list(jobs)
        tag = object()
        for i, job in enumerate(jobs):
            self.submit((tag, i), fn, *job)
        results: List = [None] * len(jobs)
        done = 0
        while done < len(jobs):
            key, res = self.next_result()
            if isinstance(key, tuple) and len(key) == 2 and key[0] is tag:
                results[key[1]] = res
                done += 1
                if progress:
                    progress(done, len(jobs))
        return results

    def abandon(self) -> None:
        """Drop the jobs still running (their results will not be asked for): a local pool whose
        workers are busy with them is replaced by a fresh one, so the next jobs start at once."""
        if self.running and self._own and self._executor is not None:
            self._stop()
            self._executor = local_pool(self.capacity)
        self._finished = type(self._finished)()
        self._waiting.clear()
        self.running = 0

    def close(self) -> None:
        """Abandon what is still running and release the workers."""
        self._waiting.clear()
        if self._own and self._executor is not None:
            self._stop()
            self._executor = None

    def _stop(self) -> None:
        # running jobs' workers are terminated (the pool is discarded), else the caller would wait for
        # work it abandoned
        stop_pool(self._executor, terminate=bool(self.running))
        self.running = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

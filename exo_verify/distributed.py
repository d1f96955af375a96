"""Dask clusters for the sweeps: ``--dask ADDRESS`` or ``--dask local``.

:func:`dask_pool` yields a :class:`DaskPool` whose ``executor`` is
``dask.distributed.Client(address).get_executor()``, a :class:`concurrent.futures.Executor`
that :func:`exo_verify.parallel.run_jobs` (and the Monte Carlo of ``exo-verify simulate``)
submit their jobs to.  ``local`` starts a :class:`~dask.distributed.LocalCluster` of worker
processes on this machine (one thread each, ``$EXO_VERIFY_WORKERS`` or one per core) and closes it
afterwards.

Dask is an optional dependency (``pip install 'exo-verify[dask]'``): it is imported only here,
only when a cluster is asked for.  Every problem of the address -- dask missing, a malformed
address, nothing answering within ``timeout`` seconds, something answering that is not a Dask
scheduler, a scheduler without workers -- is an :class:`~exo_verify.errors.InputError`, raised
before any job is submitted (so before anything is written).

Lost workers: the scheduler re-runs the tasks of a worker that dies on the remaining (or
restarted) workers; only a task that has killed ``distributed.scheduler.allowed-failures``
workers (default 3) fails, with ``KilledWorker``.  The executor's futures complete only when
their task has finished or finally failed, so a sweep survives a lost worker at the cost of
re-running that worker's jobs.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Iterator

from .errors import InputError

#: seconds to wait for the scheduler to answer (and, for a remote one, for a first worker)
DEFAULT_TIMEOUT = 10.0
LOCAL = "local"


@dataclass
class DaskPool:
    """A connected Dask client and its concurrent.futures executor."""

    client: Any
    executor: Any
    where: str

    @property
    def slots(self) -> int:
        """Worker threads of the cluster now (at least 1)."""
        return max(1, sum(self.client.nthreads().values()))


def _import_distributed(option: str):
    try:
        import distributed
    except ImportError:
        raise InputError(f"{option}: needs the optional dependency dask[distributed] "
                         f"(pip install 'exo-verify[dask]')") from None
    return distributed


def _probe(address: str, timeout: float, option: str) -> None:
    """InputError unless a Dask scheduler answers at ``address`` within ``timeout`` s.

    A bare comm (no Client) is used, so a failed attempt leaves no half-built client behind
    (whose finaliser would print a traceback and wait at exit).
    """
    import asyncio

    from distributed.comm import connect

    async def identity():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            comm.abort()

    from concurrent.futures import ThreadPoolExecutor

    try:  # in a thread of its own: works whether or not the caller runs an event loop
        with ThreadPoolExecutor(1) as thread:
            reply = thread.submit(lambda: asyncio.run(asyncio.wait_for(identity(), timeout))).result()
    except ValueError as exc:
        raise InputError(f"{option} {address}: {exc}") from None
    except (TimeoutError, asyncio.TimeoutError):
        raise InputError(f"{option} {address}: no Dask scheduler answered within {timeout:g} s") from None
    except OSError as exc:
        if "timed out" in str(exc).lower():
            raise InputError(f"{option} {address}: no Dask scheduler answered within {timeout:g} s") from None
        raise InputError(f"{option} {address}: cannot reach a Dask scheduler ({exc})") from None
    except Exception as exc:  # noqa: BLE001 -- a non-Dask service replies garbage: any failure
        raise InputError(f"{option} {address}: the service there did not answer like a Dask scheduler "
                         f"({type(exc).__name__})") from None
    if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        raise InputError(f"{option} {address}: the service there is not a Dask scheduler")


def check_timeout(timeout: float, option: str = "--dask-timeout") -> None:
    if not (timeout > 0 and math.isfinite(timeout)):
        raise InputError(f"{option}: must be a positive number of seconds, got {timeout}")


@contextmanager
def dask_pool(address: str, timeout: float = DEFAULT_TIMEOUT, workers: int = 0,
              option: str = "--dask") -> Iterator[DaskPool]:
    """Connect to the scheduler at ``address`` (or start a LocalCluster for ``"local"``).

    ``workers``: worker processes of a local cluster (0: :func:`exo_verify.parallel.default_workers`).
    The client (and a local cluster) is closed on exit.
    """
    check_timeout(timeout)
    address = (address or "").strip()
    if not address:
        raise InputError(f"{option}: expected a scheduler address (tcp://host:port) or 'local'")
    distributed = _import_distributed(option)
    cluster = None
    if address == LOCAL:
        from .parallel import default_workers

        n = workers or default_workers()
        # no dashboard; the scheduler's small HTTP server on a free local port (never a clash on 8787)
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                           scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
        address, where = cluster.scheduler_address, f"a local Dask cluster of {n} worker processes"
    else:
        _probe(address, timeout, option)
        where = f"the Dask scheduler at {address}"
    client = None
    try:
        client = distributed.Client(address, timeout=timeout, set_as_default=False)
        if cluster is None:
            try:
                client.wait_for_workers(1, timeout=timeout)
            except (TimeoutError, distributed.TimeoutError):
                raise InputError(f"{option} {address}: the scheduler has no workers "
                                 f"(none joined within {timeout:g} s)") from None
        yield DaskPool(client, client.get_executor(), where)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

"""Local process pool against a 2-worker Dask LocalCluster, same sweeps.  Run:

    python benchmarks/bench_dask.py [--n 3] [--plants 20] [--workers 2]

Needs the extra exo-verify[dask].  Measures, in one run:
1. a certified-region map (``exo-verify map --controller dic --delta 1 --k3 2 --n N``: N x N grid
   points and the paper's 5 points, default families) on the local process pool
   (:func:`exo_verify.parallel.run_jobs`, ``--workers`` processes) and on the cluster;
2. a Monte Carlo of ``--plants`` sampled plants (DIC, Table 1 gains, 10 s tracking): the local
   run (``Function.map`` on 2 threads) and the cluster (chunks of plants as jobs, the chunk size
   ``exo-verify simulate --dask`` uses);
and checks that both sweeps give identical verdicts / numbers on either side.  The cluster
(``LocalCluster(n_workers=W, threads_per_worker=1, processes=True)``) is started once, before
the timings; its start-up time is printed separately.  Its first Monte Carlo includes the
per-worker build of the compiled rollout (the C library comes from the disk cache).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from exo_verify.gains import load_gains  # noqa: E402
from exo_verify.simulate.experiments import monte_carlo  # noqa: E402
from exo_verify.symbolic_model import build_model  # noqa: E402
from exo_verify.synthesis.region_map import region_map  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def row(name, local, dask):
    print(f"  {name:<34} local {local:7.2f} s   dask {dask:7.2f} s   dask/local {dask / local:5.2f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3, help="map grid points per axis (default 3)")
    ap.add_argument("--plants", type=int, default=20, help="Monte Carlo plants (default 20)")
    ap.add_argument("--workers", type=int, default=2, help="local pool processes = Dask workers (default 2)")
    a = ap.parse_args()
    try:
        import distributed
    except ImportError:
        print("bench_dask: needs the extra exo-verify[dask] (pip install 'exo-verify[dask]')", file=sys.stderr)
        return 2
    import os

    os.environ["EXO_VERIFY_WORKERS"] = str(a.workers)
    (cluster, client), t_start = timed(lambda: _cluster(distributed, a.workers))
    try:
        print(f"2 sweeps, local pool of {a.workers} processes vs a Dask LocalCluster of {a.workers} worker processes "
              f"(start-up {t_start:.2f} s, not in the figures below); {os.cpu_count()} cores")
        ex = client.get_executor()
        k1r, k2r = (0.5, 40.0), (0.3, 15.0)
        args = ("dic", 1.0, 2.0, k1r, k2r, a.n, a.n)
        loc, t_loc = timed(lambda: region_map(*args))
        dsk, t_dsk = timed(lambda: region_map(*args, executor=ex))
        same = loc.verdicts == dsk.verdicts and loc.verdict_family == dsk.verdict_family and \
            [p["verdict"] for p in loc.paper_points] == [p["verdict"] for p in dsk.paper_points]
        row(f"map {a.n}x{a.n} + 5 paper points", t_loc, t_dsk)
        print(f"    verdicts identical: {same}; {loc.counts()}")
        model = build_model()
        gs = load_gains(ROOT / "examples" / "gains" / "table1_dic.yaml", "dic")
        chunk = max(1, min(50, math.ceil(a.plants / (2 * a.workers))))
        monte_carlo(gs, 1, model=model, progress=False)       # build the local rollout outside the timing

        def mc(seed, executor=None):
            return timed(lambda: monte_carlo(gs, a.plants, model=model, seed=seed, progress=False, chunk=chunk
                                             if executor else 50, executor=executor))
        runs = {(seed, side): mc(seed, ex if side == "dask" else None) for seed in (0, 1) for side in ("local", "dask")}
        same = all(np.array_equal(getattr(runs[s, "local"][0], k), getattr(runs[s, "dask"][0], k), equal_nan=True)
                   for s in (0, 1) for k in ("rmse", "max_tau", "settling_time"))
        row(f"Monte Carlo {a.plants} plants, seed 0", runs[0, "local"][1], runs[0, "dask"][1])
        row(f"Monte Carlo {a.plants} plants, seed 1", runs[1, "local"][1], runs[1, "dask"][1])
        print(f"    numbers identical: {same}; local: one Function.map on 2 threads; Dask: chunks of {chunk} "
              f"plants (its seed-0 run includes the rollout build on each worker)")
    finally:
        client.close()
        cluster.close()
    return 0


def _cluster(distributed, workers):
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None,
                                       scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
    return cluster, distributed.Client(cluster, set_as_default=False)


if __name__ == "__main__":
    sys.exit(main())

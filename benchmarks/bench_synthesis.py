"""Speed of gain synthesis and of certified-region maps.

Prints
  * wall time of a 5-joint DIC synthesis at one Delta per joint (objective torque: grid
    certification at Delta = 1 shared by all joints through the scaling law, simulation of
    the certified candidates, refinement, final proofs at each joint's Delta);
  * the baseline a user would otherwise run: certifying the same grid separately at every
    joint's own Delta (no scaling law) -- measured for one joint, times the number of joints;
  * wall time of an N x N map (default 12 x 12; --map-n 40 for the README's 40 x 40) and the
    per-point cost against calling ``exo-verify`` once per grid point in a new process
    (measured on a few points).

Run:  python benchmarks/bench_synthesis.py [--map-n 12] [--skip-synthesis]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map-n", type=int, default=12)
    ap.add_argument("--skip-synthesis", action="store_true")
    args = ap.parse_args(argv)

    from exo_verify.synthesis.gain_search import grid_candidates, synthesise
    from exo_verify.parallel import default_workers
    from exo_verify.synthesis.region_map import region_map

    deltas = [1.0, 2.0, 3.0, 2.0, 1.0]
    print(f"workers: {default_workers()}")
    if not args.skip_synthesis:
        t0 = time.perf_counter()
        res = synthesise("dic", deltas, objective="torque")
        t_syn = time.perf_counter() - t0
        proven = sum(r.verdict == "proven" for r in res.reports)
        print(f"5-joint DIC synthesis (objective torque, Delta {deltas}): {t_syn:.1f} s, {proven}/5 joints proven")
        cands = grid_candidates("dic")
        # baseline: the same grid certified at joint 2's own Delta (no sharing through the scaling law)
        from exo_verify.lyapunov.scaling import scale_gains
        scaled = [scale_gains("dic", c, deltas[1]) for c in cands]
        t0 = time.perf_counter()
        from exo_verify.synthesis.gain_search import certify_job
        from exo_verify.parallel import run_jobs
        run_jobs(certify_job, [("dic", c["k1"], c["k2"], c["k3"], deltas[1], "auto", "proof", False) for c in scaled])
        t_one = time.perf_counter() - t0
        print(f"baseline: certifying the {len(cands)}-point grid at one joint's own Delta: {t_one:.1f} s; "
              f"for 5 joints about {5 * t_one:.0f} s -> shared normalised certification saves {5 * t_one - t_one:.0f} s "
              f"of the grid step ({5:.0f}x less certification work)")

    n = args.map_n
    t0 = time.perf_counter()
    rmap = region_map("dic", 1.0, 2.0, (0.5, 40.0), (0.3, 15.0), n, n)
    t_map = time.perf_counter() - t0
    print(f"{n}x{n} map (families paper, gf4, gf6; proof on): {t_map:.1f} s, {t_map / n / n:.3f} s/point; "
          f"counts {rmap.counts()}; a 40x40 map at this rate: {t_map / n / n * 1600 / 60:.1f} min")
    # baseline: one `exo-verify` process per grid point
    pts = [(float(rmap.k1[j]), float(rmap.k2[i])) for i, j in ((0, 0), (n // 2, n // 2), (n - 1, n - 1))]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        for k1, k2 in pts:
            f = Path(tmp, "g.yaml")
            f.write_text(yaml.safe_dump({"controller": "dic", "delta": 1.0,
                                         "gains": {"k1": [k1], "k2": [k2], "k3": [2.0]}}))
            subprocess.run([sys.executable, "-m", "exo_verify.cli.main", "--controller", "dic", "--gains", str(f),
                            "--no-largest-delta"], capture_output=True)
        t_cli = (time.perf_counter() - t0) / len(pts)
    print(f"baseline: one `exo-verify` process per point: {t_cli:.2f} s/point (serial) -> "
          f"{t_cli / (t_map / n / n):.1f}x the map's per-point cost")
    return 0


if __name__ == "__main__":
    sys.exit(main())

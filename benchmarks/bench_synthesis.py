"""Speed of gain synthesis and of certified-region maps.

Prints, in one run,
  * the wall time of a 5-joint DIC synthesis (objective torque, Delta (1, 2, 3, 2, 1)): every
    grid candidate simulated, candidates certified lazily in the order of each joint's peak
    torque, one refinement round, the chosen certificate scaled and proven at every joint;
  * (full mode) the baseline: certifying every grid candidate first (what the search did before
    it certified lazily), timed in the same run, with the ratio;
  * the wall time of an N x N map of DIC at k3 = 2, Delta = 1 (families paper, gf4, gf6) by
    blocks (default N = 40; ``--quick`` 6), and of the same map point by point (full mode: a
    12 x 12 sub-benchmark for the per-point rate), their verdict counts and whether they agree;
  * (full mode) one ``exo-verify`` process per grid point, on three points.

  * (``--unstaged-baseline``) the same synthesis and map with the default search at each point
    (unstaged, its LP solved by Clarabel from scratch every round), the default split rule, and, in
    the synthesis, each candidate certified by ``verify_joint`` (point strategy "unstaged"), timed
    in the same run, with the ratios, and the points whose verdicts differ.

Run:  python benchmarks/bench_synthesis.py [--quick] [--map-n N] [--skip-synthesis] [--unstaged-baseline]
Writes benchmarks/results/synthesis.json.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

MAP = ("dic", 1.0, 2.0, (0.5, 40.0), (0.3, 15.0))


def synthesis_figures(full: bool, baseline: bool = False) -> dict:
    from exo_verify.parallel import run_jobs
    from exo_verify.synthesis.gain_search import certify_job, grid_candidates, synthesise

    deltas = [1.0, 2.0, 3.0, 2.0, 1.0]
    t0 = time.perf_counter()
    res = synthesise("dic", deltas, objective="torque")
    t_syn = time.perf_counter() - t0
    proven = sum(r.verdict == "proven" for r in res.reports)
    print(f"5-joint DIC synthesis (objective torque, Delta {deltas}): {t_syn:.1f} s, {proven}/5 joints proven; "
          f"{len(res.candidates)} certifications; {'; '.join(res.notes)}")
    out = {"seconds": t_syn, "joints_proven": proven, "certifications": len(res.candidates),
           "normalised": res.normalised, "notes": res.notes}
    if baseline:
        t0 = time.perf_counter()
        base = synthesise("dic", deltas, objective="torque", strategy="unstaged")
        t_base = time.perf_counter() - t0
        same = "the same gains" if base.normalised == res.normalised else f"OTHER gains {base.normalised}"
        print(f"baseline: the same synthesis certifying each candidate by verify_joint (--family auto, default "
              f"search and split rule): {t_base:.1f} s -> {t_base / t_syn:.2f}x, {same}")
        out.update(default_certification_seconds=t_base, ratio_default_certification=t_base / t_syn,
                   default_certification_same_gains=base.normalised == res.normalised)
    if full:
        cands = grid_candidates("dic")
        t0 = time.perf_counter()
        run_jobs(certify_job, [("dic", c["k1"], c["k2"], c["k3"], 1.0, "auto", "proof", False) for c in cands])
        t_all = time.perf_counter() - t0
        print(f"baseline: certifying all {len(cands)} grid candidates first: {t_all:.1f} s "
              f"(the certification step alone) -> {t_all / t_syn:.1f}x the whole lazy synthesis")
        out.update(baseline_certify_all_seconds=t_all, ratio_baseline=t_all / t_syn)
    return out


def _same(a, b) -> bool:
    return a.verdicts == b.verdicts and a.verdict_family == b.verdict_family


def _differences(a, b) -> list:
    """Grid points where maps a and b differ: (k1, k2, a's verdict (family), b's verdict (family))."""
    out = []
    for i, (ra, rb, fa, fb) in enumerate(zip(a.verdicts, b.verdicts, a.verdict_family, b.verdict_family)):
        for j in range(len(ra)):
            if (ra[j], fa[j]) != (rb[j], fb[j]):
                out.append((round(float(a.k1[j]), 4), round(float(a.k2[i]), 4), f"{ra[j]} ({fa[j]})",
                            f"{rb[j]} ({fb[j]})"))
    return out


def unstaged_baseline(n: int, rmap, t_map: float) -> dict:
    """The same map with the default (unstaged) search at each point: the map before the staged search."""
    from exo_verify.synthesis.region_map import region_map

    t0 = time.perf_counter()
    base = region_map(*MAP, n, n, strategy="unstaged")
    t_base = time.perf_counter() - t0
    diff = _differences(rmap, base)
    said = "same verdicts and families" if not diff else \
        f"{len(diff)} of {n * n} points differ (k1, k2, this map, baseline): {diff}"
    print(f"baseline: the same map with the default search at each point (unstaged, Clarabel from scratch): "
          f"{t_base:.1f} s -> {t_base / t_map:.2f}x the map's time, {said}")
    return {"unstaged_seconds": t_base, "ratio_unstaged": t_base / t_map, "unstaged_same_verdicts": not diff,
            "differences_from_unstaged": diff}


def map_figures(n: int, full: bool, unstaged: bool = False) -> dict:
    from exo_verify.synthesis.region_map import region_map

    t0 = time.perf_counter()
    rmap = region_map(*MAP, n, n)
    t_map = time.perf_counter() - t0
    print(f"{n}x{n} map by blocks (families paper, gf4, gf6; proof on): {t_map:.1f} s, {t_map / n / n:.3f} s/point; "
          f"counts {rmap.counts()}; {rmap.blocks}")
    out = {"n": n, "seconds": t_map, "seconds_per_point": t_map / n / n, "counts": rmap.counts(),
           "blocks": rmap.blocks}
    if unstaged:
        out.update(unstaged_baseline(n, rmap, t_map))
    m = n if not full else 12
    t0 = time.perf_counter()
    pmap = region_map(*MAP, m, m, blocks=False)
    t_pts = time.perf_counter() - t0
    same = "" if m != n else (", same verdicts as by blocks" if _same(pmap, rmap) else ", VERDICTS DIFFER")
    print(f"{m}x{m} map point by point: {t_pts:.1f} s, {t_pts / m / m:.3f} s/point{same}")
    out.update(point_by_point_n=m, point_by_point_seconds=t_pts, point_by_point_seconds_per_point=t_pts / m / m)
    if m == n:
        out["same_verdicts"] = _same(pmap, rmap)
    if full:
        pts = [(float(rmap.k1[j]), float(rmap.k2[i])) for i, j in ((0, 0), (n // 2, n // 2), (n - 1, n - 1))]
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            for k1, k2 in pts:
                f = Path(tmp, "g.yaml")
                f.write_text(yaml.safe_dump({"controller": "dic", "delta": 1.0,
                                             "gains": {"k1": [k1], "k2": [k2], "k3": [2.0]}}))
                subprocess.run([sys.executable, "-m", "exo_verify.cli.main", "--controller", "dic", "--gains", str(f)],
                               capture_output=True)
            t_cli = (time.perf_counter() - t0) / len(pts)
        print(f"baseline: one `exo-verify` process per point: {t_cli:.2f} s/point (serial) -> "
              f"{t_cli / (t_map / n / n):.1f}x the map's per-point cost")
        out["cli_seconds_per_point"] = t_cli
    return out


def main(argv=None) -> int:
    from figures import write_figures

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 x 6 map (both ways), no baselines")
    ap.add_argument("--map-n", type=int, default=None)
    ap.add_argument("--skip-synthesis", action="store_true")
    ap.add_argument("--unstaged-baseline", action="store_true",
                    help="also time the synthesis and the map with the default search, split rule and per-point "
                         "verification, in the same run")
    args = ap.parse_args(argv)
    from exo_verify.parallel import default_workers

    print(f"workers: {default_workers()}")
    figs = {"workers": default_workers()}
    if not args.skip_synthesis:
        figs["synthesis"] = synthesis_figures(not args.quick, args.unstaged_baseline)
    figs["map"] = map_figures(args.map_n or (6 if args.quick else 40), not args.quick, args.unstaged_baseline)
    print(f"figures in {write_figures('synthesis', figs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of the Lyapunov verification.

Prints
1. per-joint wall times of the default action (``--family auto``, Delta from the file, with
   the interval proof; no bracket) for the paper's Table 1 gains, then the wall time of the
   default command itself (2 worker processes, median of 3), the same command on the reference
   paths (numpy interval arithmetic, the LP through cvxpy: bit-identical results) with the ratio,
   and of ``--bracket``;
2. the baseline a user would otherwise run - one LP on a dense grid of the unit cube (no
   exchange, no re-check) - timed in the same run, with the ratio;
3. the verdict of every Table 1 joint for each family at Delta in {0.5, 1, 2, 5}, and the
   largest certifiable Delta per family (bisection, numerical level).

4. (``--high``) the verdicts of gf7 and gf8 on Table 1 at Delta = 1, instead of part 3.

Usage: python benchmarks/bench_verify.py [--quick | --high]   (--quick: part 1 for DIC, one run, no bracket)
Writes benchmarks/results/verify.json.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from exo_verify.gains import load_gains  # noqa: E402
from exo_verify.lyapunov import largest_delta, scaling, verify_joint  # noqa: E402
from exo_verify.lyapunov.search import dense_check, prepare_family, search  # noqa: E402
from exo_verify.lyapunov.search.family import evaluate_rates  # noqa: E402
from exo_verify.lyapunov.search.lp import solve_lp  # noqa: E402
from exo_verify.lyapunov.search.sampling import cube_grid  # noqa: E402

SHORT = {"proven": "PROVEN", "numerically verified": "numeric", "not certified": "not-cert", "refuted": "REFUTED"}


def table1(controller):
    return load_gains(ROOT / "examples" / "gains" / f"table1_{controller}.yaml")


def _command(controller, extra=(), env=None, repeat=1):
    """Median wall time (s) and exit status of the default command in fresh processes."""
    import os
    import statistics

    times, st = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        st = subprocess.run([sys.executable, "-m", "exo_verify.cli.main", "--controller", controller, "--gains",
                             str(ROOT / "examples" / "gains" / f"table1_{controller}.yaml"), *extra],
                            capture_output=True, cwd=ROOT, env={**os.environ, **(env or {})}).returncode
        times.append(time.perf_counter() - t0)
    return statistics.median(times), st


#: the reference paths the fast ones are bit-identical to (tests/test_fast_paths.py): numpy interval
#: arithmetic and the LP written in cvxpy
REFERENCE = {"EXO_VERIFY_NUMPY_INTERVALS": "1", "EXO_VERIFY_CVXPY_LP": "1"}


def part_default(quick=False):
    print("== 1. default action per joint (family auto, Delta = 1, proof, no bracket) ==")
    figures = {}
    for c in (("dic",) if quick else ("dic", "3sta")):
        gs = table1(c)
        t0 = time.perf_counter()
        rows = []
        for j in range(gs.n_joints):
            r = verify_joint(c, gs.joint(j), 1.0, j + 1, "auto", bisect=False)
            rows.append({"joint": j + 1, "seconds": r.seconds, "verdict": r.verdict, "family": r.family})
            print(f"{c:5s} joint {j + 1}: {r.seconds:6.2f} s  {r.verdict:21s} family={r.family or '-':5s}")
        one = time.perf_counter() - t0
        print(f"{c:5s} all {gs.n_joints} joints, one process: {one:.1f} s")
        wall, st = _command(c, repeat=1 if quick else 3)
        ref, st_ref = _command(c, env=REFERENCE)
        print(f"{c:5s} exo-verify (default): {wall:.1f} s wall ({'one run' if quick else 'median of 3'}, "
              f"2 worker processes), exit {st}; "
              f"with the reference paths (numpy intervals, cvxpy LP): {ref:.1f} s, exit {st_ref} -> {ref / wall:.2f}x")
        figures[c] = {"joints": rows, "one_process_seconds": one, "command_seconds": wall, "exit": st,
                      "reference_paths_seconds": ref, "reference_exit": st_ref, "ratio_reference": ref / wall}
        if not quick:
            wb, sb = _command(c, ["--bracket"])
            print(f"{c:5s} exo-verify --bracket: {wb:.1f} s wall, exit {sb}")
            figures[c]["bracket_seconds"] = wb
    return figures


def part_baseline():
    print("\n== 2. exchange loop vs one dense-grid LP (what a user would otherwise run) ==")
    for c, g in (("dic", {"k1": 37.3, "k2": 16.2, "k3": 28.2}), ("3sta", {"k1": 20.1, "k2": 5.5, "k3": 5.2})):
        kn = scaling.normalise(c, g, 1.0)
        k = [kn["k1"], kn["k2"], kn["k3"]]
        fam = prepare_family(c, "gf5", kn)
        t0 = time.perf_counter()
        res = search(fam, k)
        t_ex = time.perf_counter() - t0
        fam2 = prepare_family(c, "gf5", kn)
        fam2.scale = fam.scale.copy()      # same balanced section, to compare like with like
        X = cube_grid(c, 60)
        t0 = time.perf_counter()
        rows = evaluate_rates(fam2, X, k)
        t_b, w_b, _ = solve_lp(fam2, rows, 1.0)
        t_dense = time.perf_counter() - t0
        dc_e = dense_check(fam, k, 1.0, res.w, seed=99) if res.feasible else None
        dc_b = dense_check(fam2, k, 1.0, w_b, seed=99) if t_b > 0 else None
        print(f"{c:5s} gf5: exchange {t_ex:.2f} s ({res.n_working} points, re-check "
              f"{'pass' if dc_e and dc_e.passed else 'fail'}) | dense LP {t_dense:.2f} s ({X.shape[0]} points, "
              f"re-check {'pass' if dc_b and dc_b.passed else 'fail'}) | ratio dense/exchange {t_dense / t_ex:.1f}x")


def part_sweep():
    print("\n== 3. Table 1 verdicts per family and Delta (proof on, no bisection) ==")
    for c in ("dic", "3sta"):
        gs = table1(c)
        for fam in ("paper", "gf4", "gf5", "gf6"):
            for delta in (0.5, 1.0, 2.0, 5.0):
                cells, times = [], []
                for j in range(gs.n_joints):
                    r = verify_joint(c, gs.joint(j), delta, j + 1, fam, bisect=False, paper=False)
                    cells.append(SHORT[r.verdict])
                    times.append(r.seconds)
                print(f"{c:5s} {fam:5s} Delta={delta:<4g}: " + " ".join(f"{x:9s}" for x in cells)
                      + f"  (max {max(times):.1f} s/joint)")
        for fam in ("paper", "gf4", "gf5", "gf6"):
            vals = []
            for j in range(gs.n_joints):
                d = largest_delta(c, fam, gs.joint(j)).value
                vals.append("-" if d is None else f"{d:.3g}")
            print(f"{c:5s} {fam:5s} largest certifiable Delta (numerical): " + " ".join(f"{v:>7s}" for v in vals))


def part_high():
    print("\n== 4. Table 1 verdicts with gf7 and gf8 at Delta = 1 (proof on, no bisection) ==")
    for c in ("dic", "3sta"):
        gs = table1(c)
        for fam in ("gf7", "gf8"):
            reps = [verify_joint(c, gs.joint(j), 1.0, j + 1, fam, bisect=False, paper=False)
                    for j in range(gs.n_joints)]
            print(f"{c:5s} {fam:5s} Delta=1   : " + " ".join(f"{SHORT[r.verdict]:9s}" for r in reps)
                  + f"  (max {max(r.seconds for r in reps):.1f} s/joint)")


if __name__ == "__main__":
    from figures import write_figures

    t0 = time.perf_counter()
    quick = "--quick" in sys.argv
    figs = {"default": part_default(quick)}
    if not quick:
        part_baseline()
    if "--high" in sys.argv:
        part_high()
    elif not quick:
        part_sweep()
    figs["total_seconds"] = time.perf_counter() - t0
    print(f"\ntotal {figs['total_seconds']:.1f} s; figures in {write_figures('verify', figs)}")

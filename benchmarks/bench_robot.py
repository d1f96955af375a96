"""Benchmark of the robot-level verdict (docs/robot_level.md).

Prints
1. the ladder for the shipped 5-joint robot and examples/gains/robot_level_dic.yaml: per rung the
   verdict, the reason, the region of attraction, the settling-time bound and the time split
   (model bounds, joint certificates and proofs, fixed point), on the 2-core machine;
2. the baseline a user would otherwise run for the same question: the per-joint verification at
   the sampled Delta estimate (``exo-verify --delta auto``), which answers in its own time but rests
   on an estimate, with the ratio of the two times;
3. with ``--largest-scale``: the largest common scale of the uncertainty block for which
   ``search --robot-level`` finds proven gains (bisection on the scale, deterministic steps);
4. with ``--monte-carlo N``: the Monte Carlo evidence of exo_verify.lyapunov.robot.evidence on the
   highest rung proven.

Run:  python benchmarks/bench_robot.py [--largest-scale] [--monte-carlo 200]
      [--gains FILE] [--compensation] [--no-disturbance]   (the loop of exo-verify robot's flags)
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from exo_verify.gains import load_gains  # noqa: E402
from exo_verify.lyapunov.robot.verdict import verify_robot  # noqa: E402
from exo_verify.simulate.scenarios import get_scenario  # noqa: E402
from exo_verify.symbolic_model import build_model  # noqa: E402

GAINS = ROOT / "examples" / "gains" / "robot_level_dic.yaml"


def ladder(model, gs, sc, compensation=False, disturbance=True):
    print(f"== 1. the ladder, 5-joint robot, tracking scenario, eq. 31 {'on' if disturbance else 'off'}, "
          f"tau = M_nom u{' + C_nom dq + G_nom' if compensation else ''} ==")
    reports = []
    for scale in (0.0, 0.1, 1.0):
        t0 = time.perf_counter()
        rep = verify_robot(model, gs, sc, scale, compensation, witness=False, disturbance=disturbance)
        wall = time.perf_counter() - t0
        split = ", ".join(f"{k} {v:.1f} s" for k, v in rep.seconds.items())
        print(f"scale {scale:g}: {rep.verdict} in {wall:.1f} s ({split})")
        print(f"   {rep.reason}")
        if rep.proven:
            box = rep.initial_box
            print(f"   region of attraction: |e1| <= {min(box['e1_max']):.3g}..{max(box['e1_max']):.3g} rad, "
                  f"|e2| <= {min(box['e2_max']):.3g}..{max(box['e2_max']):.3g} rad/s; "
                  f"T <= {rep.settling_time_bound:.4g} s")
        reports.append(rep)
        if not rep.proven:
            break
    return reports


def baseline(gs):
    from exo_verify.lyapunov import verify_gains
    from exo_verify.simulate.delta import estimate_delta

    print("\n== 2. the baseline: per-joint verification at the sampled Delta estimate (--delta auto) ==")
    t0 = time.perf_counter()
    deltas, _ = estimate_delta()
    rep = verify_gains(gs, deltas, bisect=False, paper=False, refute_sim=False)
    wall = time.perf_counter() - t0
    print(f"Delta estimate {np.round(deltas, 1).tolist()} (samples, not a bound): verdicts "
          f"{[r.verdict for r in rep.joints]} in {wall:.1f} s")
    return wall


def largest_scale(model, sc):
    from exo_verify.synthesis.robot_search import search_robot_gains

    print("\n== 3. largest uncertainty scale with gains proven by search --robot-level (candidate (8, 8, 2)) ==")
    lo, hi = 0.1, 1.0
    for _ in range(4):
        mid = (lo * hi) ** 0.5
        t0 = time.perf_counter()
        res = search_robot_gains(model, "dic", sc, mid, grid=[(8.0, 8.0, 2.0)])
        ok = res.gainset is not None
        print(f"scale {mid:.3g}: {'proven' if ok else 'not proven'} ({time.perf_counter() - t0:.1f} s): "
              f"{res.candidates[0]['reason'][:160]}")
        lo, hi = (mid, hi) if ok else (lo, mid)
    print(f"largest scale proven: {lo:.3g} (not proven at {hi:.3g})")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--largest-scale", action="store_true")
    ap.add_argument("--monte-carlo", type=int, default=0)
    ap.add_argument("--gains", default=str(GAINS))
    ap.add_argument("--compensation", action="store_true")
    ap.add_argument("--no-disturbance", action="store_true")
    a = ap.parse_args()
    warnings.simplefilter("ignore")
    model, sc = build_model(), get_scenario("tracking")
    gs = load_gains(a.gains)
    t0 = time.perf_counter()
    reports = ladder(model, gs, sc, a.compensation, not a.no_disturbance)
    t_robot = time.perf_counter() - t0
    t_base = baseline(gs)
    print(f"ratio robot-level ladder / per-joint baseline: {t_robot / t_base:.1f}x (the baseline proves less: "
          f"it rests on a sampled Delta)")
    if a.largest_scale:
        largest_scale(model, sc)
    if a.monte_carlo:
        from exo_verify.lyapunov.robot.evidence import monte_carlo_evidence

        proven = [r for r in reports if r.proven]
        if not proven:
            print("\n== 4. Monte Carlo evidence: no rung proven, nothing to test ==")
            return 0
        top = proven[-1]
        print(f"\n== 4. Monte Carlo evidence on the highest rung proven (scale {top.uncertainty_scale:g}) ==")
        print(monte_carlo_evidence(model, gs, top, sc, runs=a.monte_carlo).summary())
    return 0


if __name__ == "__main__":
    sys.exit(main())

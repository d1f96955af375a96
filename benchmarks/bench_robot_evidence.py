"""Independent evidence for the robot-level claims: many plants, a loop that shares no code with the verifier.

For one rung of `exo-verify robot` (default: the shipped robot, examples/gains/robot_level_dic.yaml,
+-1 %, i.e. scale 0.1), proves the rung, then runs ``--plants`` plants drawn uniformly from the
uncertainty block in the loop of tests/pinocchio_loop.py (Pinocchio dynamics, eq. 31, the DIC law
held at ``--rate`` Hz, L(0) by the certificate's rule on the drawn plant).  Each plant starts on the
boundary of the proven region (one coordinate of one joint at its bound, the others uniform inside).

Prints the chatter band of the held loop (10 x the largest |e1| after 0.5 T on the nominal plant
from zero error), whether it lies inside the region (else the loop cannot show settling), and over
the plants: the latest time the errors leave the band, against T, and the largest |e1| against the
invariant box.  The counts of plants that violate either are the result.  Needs the test extra
(Pinocchio).

    python benchmarks/bench_robot_evidence.py [--plants 200] [--scale 0.1] [--rate 100000]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from pinocchio_loop import Loop  # noqa: E402

from exo_verify.gains import load_gains  # noqa: E402
from exo_verify.lyapunov.robot.verdict import verify_robot  # noqa: E402
from exo_verify.simulate.scenarios import get_scenario  # noqa: E402
from exo_verify.symbolic_model import build_model  # noqa: E402

GAINS = ROOT / "examples" / "gains" / "robot_level_dic.yaml"
KEYS = ("e1_max", "e2_max", "e3_max")


def boundary_start(rng, box, n):
    """Initial errors (e1, e2, e3) uniform in the box with one coordinate of one joint at its bound."""
    start = [rng.uniform(-1, 1, n) * np.array(box[k]) for k in KEYS]
    c, j = rng.integers(3), rng.integers(n)
    start[c][j] = np.sign(start[c][j] or 1.0) * box[KEYS[c]][j]
    return start


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", type=int, default=200)
    ap.add_argument("--scale", type=float, default=0.1)
    ap.add_argument("--rate", type=float, default=100_000)
    ap.add_argument("--gains", default=str(GAINS))
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    model = build_model()
    n, gs, sc = model.n, load_gains(a.gains), get_scenario("tracking", model.n)
    t0 = time.perf_counter()
    rep = verify_robot(model, gs, sc, a.scale, False, witness=False).to_json()
    print(f"rung scale {a.scale:g}: {rep['verdict']} in {time.perf_counter() - t0:.1f} s")
    if rep["verdict"] != "proven":
        print("   nothing to check:", rep.get("reason"))
        return 1
    T, box, inv = rep["settling_time_bound"], rep["region"], rep["invariant_box"]
    desc = model.robot
    t, e = Loop(desc, gs.gains, sc, np.zeros(3 * n), 0.0, a.rate).run(np.zeros(n), np.zeros(n), np.zeros(n), T)
    band = 10 * np.abs(e[t >= 0.5 * T]).max(axis=0)
    inside = bool(np.all(band < np.array(box["e1_max"])))
    print(f"T = {T:.4g} s; region |e1| <= {np.array(box['e1_max'])}; band at {a.rate:g} Hz: {band} "
          f"({'inside' if inside else 'NOT inside: the loop cannot show settling'} the region)")
    rng = np.random.default_rng(a.seed)
    late, over, last_exit, peak = 0, 0, 0.0, 0.0
    t0 = time.perf_counter()
    for _ in range(a.plants):
        start = boundary_start(rng, box, n)
        t, e = Loop(desc, gs.gains, sc, rng.uniform(-1, 1, 3 * n), a.scale, a.rate).run(*start, 1.5 * T)
        outside = np.nonzero((np.abs(e) > band).any(axis=1))[0]
        exit_time = float(t[outside[-1]]) if outside.size else 0.0
        ratio = float(np.max(np.abs(e) / np.array(inv["e1_max"])))
        late += exit_time > T
        over += ratio > 1
        last_exit, peak = max(last_exit, exit_time), max(peak, ratio)
    print(f"{a.plants} plants in {time.perf_counter() - t0:.1f} s: latest exit from the band {last_exit:.4g} s "
          f"(T = {T:.4g} s), largest |e1| / invariant box {peak:.3g}; {late} plants late, {over} outside the box")
    return int(late > 0 or over > 0)


if __name__ == "__main__":
    sys.exit(main())

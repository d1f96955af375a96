"""Speed of the symbolic model.

Prints, for the default model (or --robot FILE):
  * CasADi instruction counts of the model functions (after CSE);
  * seconds to derive + generate C + compile the model functions;
  * nanoseconds per forward-dynamics call of the generated C in a tight C loop;
  * microseconds per state for a batch of 10^5 states evaluated through the package
    (one compiled, mapped Function call) versus Pinocchio's ``aba`` called in a Python
    loop, and their ratio, measured in the same run.

Run:  python benchmarks/bench_model.py [--robot FILE] [--states 100000]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

C_LOOP = r"""
#include <stdio.h>
#include <time.h>
#include "exo_model.h"
int main(void) {
    double q[N], dq[N], tau[N], ddq[N], acc = 0.0;
    const double *arg[3] = {q, dq, tau};
    double *res[1] = {ddq};
    casadi_int iw[IW]; double w[W];
    long k, reps = REPS; int i; struct timespec t0, t1;
    for (i = 0; i < N; ++i) { q[i] = 0.1 * i; dq[i] = 0.2; tau[i] = 0.3; }
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (k = 0; k < reps; ++k) {
        q[k % N] += 1e-9;
        forward_dynamics(arg, res, iw, w, 0);
        acc += ddq[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.3f %g\n", ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / reps, acc);
    return 0;
}
"""


def c_loop_ns(model, reps: int = 2_000_000) -> float:
    from exo_verify.symbolic_model.codegen import write_model_c

    fd = model.forward_dynamics
    with tempfile.TemporaryDirectory() as tmp:
        write_model_c(model, tmp, "exo_model")
        src = C_LOOP.replace("N]", f"{model.n}]").replace("< N;", f"< {model.n};").replace("% N]", f"% {model.n}]")
        src = (src.replace("IW", str(max(1, fd.sz_iw()))).replace("W]", f"{max(1, fd.sz_w())}]")
               .replace("REPS", str(reps)))
        Path(tmp, "loop.c").write_text(src)
        exe = Path(tmp, "loop")
        subprocess.run(["gcc", "-O2", "-std=gnu99", "-o", str(exe), str(Path(tmp, "loop.c")),
                        str(Path(tmp, "exo_model.c")), "-lm"], check=True)
        return float(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()[0])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot")
    ap.add_argument("--states", type=int, default=100_000)
    args = ap.parse_args(argv)

    from exo_verify.compile_cache import compile_functions
    from exo_verify.symbolic_model import build_model

    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        model = build_model(args.robot)
        t_derive = time.perf_counter() - t0
        compiled = compile_functions(model.functions(), "bench_model", cache=Path(cache))
        t_build = time.perf_counter() - t0
        print(f"robot: {model.robot.name} ({model.n} joints)")
        print("instructions after CSE:", ", ".join(f"{k} {v}" for k, v in model.instruction_counts().items()))
        print(f"derive {t_derive:.2f} s; derive + generate C + compile (gcc -O2) all model functions {t_build:.2f} s")

        ns = c_loop_ns(model)
        print(f"generated C forward_dynamics in a tight C loop: {ns:.0f} ns/call")

        N = args.states
        rng = np.random.default_rng(0)
        q, dq, tau = (rng.uniform(-1, 1, (model.n, N)) for _ in range(3))
        from exo_verify.symbolic_model.batch import BatchFunction

        fbatch = BatchFunction(model.forward_dynamics, cache=Path(cache))
        qT, dqT, tauT = q.T.copy(), dq.T.copy(), tau.T.copy()
        fbatch(qT[:10], dqT[:10], tauT[:10])  # warm-up
        t0 = time.perf_counter()
        ours = fbatch(qT, dqT, tauT).T
        t_ours = (time.perf_counter() - t0) / N * 1e6
        print(f"package BatchFunction, {N} states (compiled map, NumPy buffers, {fbatch.threads} threads): "
              f"{t_ours:.3f} us/state")

        try:
            sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
            from pinocchio_reference import PinocchioReference  # the tests' independent oracle
            ref = PinocchioReference(model.robot)
        except ImportError:
            print("pinocchio not installed (pip install pin): no reference timing")
            return 0
        pin, pm, pd = ref.pin, ref.model, ref.data
        t0 = time.perf_counter()
        out = np.empty((N, model.n))
        for k in range(N):
            out[k] = pin.aba(pm, pd, qT[k], dqT[k], tauT[k])
        t_pin = (time.perf_counter() - t0) / N * 1e6
        err = np.abs(out.T - ours).max()
        print(f"pinocchio aba in a Python loop: {t_pin:.3f} us/state (max |difference| {err:.1e} rad/s^2)")
        print(f"ratio pinocchio-loop / package-batch: {t_pin / t_ours:.1f}x")
        single = compiled["forward_dynamics"]
        t0 = time.perf_counter()
        for k in range(2000):
            single(qT[k], dqT[k], tauT[k])
        t_single = (time.perf_counter() - t0) / 2000 * 1e6
        print(f"(for reference: one compiled package call per state from Python {t_single:.2f} us/state)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

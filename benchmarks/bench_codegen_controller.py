"""Cost of one controller step of the generated C (``exo-verify codegen --gains``).

For each gains file (default: the paper's Tables 1 and 2, DIC, 3-STA, NTSMC) it writes the
controller with :func:`exo_verify.simulate.controller_c.write_firmware_c`, compiles it with
``gcc -std=c99 -Wall -Wextra -Werror -O2`` and prints, measured in the same run:

  * ns per step of the generated C timed in C (a driver program, ``clock_gettime`` around N calls of
    ``exo_controller()``): what the firmware pays;
  * ns per step of the same C called from Python through ctypes (preallocated buffers);
  * ns per step of the baseline a user would otherwise use: the CasADi Function of the step (the one
    the C is generated from) called from Python once per step, inputs already ``casadi.DM`` (its best
    case; with NumPy arrays as inputs CasADi's conversion is printed too);
  * the ratios baseline / C and baseline / ctypes;
  * for reference, the same Function compiled and loaded with ``casadi.external``, called from Python.

Run:  python benchmarks/bench_codegen_controller.py [--gains FILE ...] [--steps 1000000] [--python-steps 20000]
"""

from __future__ import annotations

import argparse
import ctypes
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_GAINS = [ROOT / "examples" / "gains" / f for f in ("table1_dic.yaml", "table1_3sta.yaml", "table2_ntsmc.yaml")]

DRIVER = r"""#define _POSIX_C_SOURCE 200112L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "exo_controller.h"
#define N EXO_CONTROLLER_N_JOINTS
int main(int argc, char** argv) {
    long reps = argc > 1 ? atol(argv[1]) : 1000000, k;
    double q[N], dq[N], q_d[N], dq_d[N], ddq_d[N], L[N], tau[N], L_next[N], acc = 0.0;
    struct timespec t0, t1;
    int j;
    for (j = 0; j < N; ++j) {
        q[j] = 0.1 * (j + 1); dq[j] = -0.05 * j; q_d[j] = 0.12 * (j + 1); dq_d[j] = 0.01;
        ddq_d[j] = -0.2; L[j] = 0.3;
    }
    for (k = 0; k < 1000; ++k) exo_controller(q, dq, q_d, dq_d, ddq_d, L, tau, L_next);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (k = 0; k < reps; ++k) {
        q[k % N] += 1e-12;  /* a new state every step: nothing can be hoisted out of the loop */
        exo_controller(q, dq, q_d, dq_d, ddq_d, L, tau, L_next);
        acc += tau[k % N] + L_next[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.3f %g\n", ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)reps, acc);
    return 0;
}
"""


def _states(rng, n: int, k: int) -> list:
    return [[rng.uniform(-1, 1, n) for _ in range(6)] for _ in range(k)]


def bench_one(model, gains_path: Path, steps: int, python_steps: int, tmp: Path) -> dict:
    from exo_verify.gains import load_gains
    from exo_verify.simulate.controller_c import (
        ControllerLibrary,
        compile_controller,
        controller_c_function,
        write_firmware_c,
    )
    from exo_verify.symbolic_model.codegen import STRICT_FLAGS

    gs = load_gains(gains_path)
    out = tmp / gains_path.stem
    t0 = time.perf_counter()
    write_firmware_c(model, gs, out)
    t_gen = time.perf_counter() - t0
    t0 = time.perf_counter()
    lib_path = compile_controller(out / "exo_controller.c", out / "libexo_controller.so", STRICT_FLAGS)
    t_cc = time.perf_counter() - t0
    (out / "driver.c").write_text(DRIVER)
    exe = out / "driver"
    subprocess.run(["gcc", *STRICT_FLAGS, str(out / "driver.c"), str(out / "exo_controller.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True, text=True)
    ns_c = min(float(subprocess.run([str(exe), str(steps)], capture_output=True, text=True, check=True)
                     .stdout.split()[0]) for _ in range(3))

    n = model.n
    rng = np.random.default_rng(0)
    states = _states(rng, n, python_steps)
    lib = ControllerLibrary(lib_path, "exo_controller", n)
    ptr = ctypes.POINTER(ctypes.c_double)
    bufs = [np.zeros(n) for _ in range(6)]
    ptrs = [b.ctypes.data_as(ptr) for b in bufs]
    fn, outs = lib.fn, (lib.tau.ctypes.data_as(ptr), lib.L_next.ctypes.data_as(ptr))
    t0 = time.perf_counter()
    for x in states:
        for b, v in zip(bufs, x):
            b[:] = v
        fn(*ptrs, *outs)
    ns_ctypes = (time.perf_counter() - t0) / python_steps * 1e9

    f = controller_c_function(model, gs)  # the Function the C is generated from (gains fixed)
    from exo_verify.compile_cache import compile_functions

    ext = compile_functions([f], "bench_controller", cache=tmp / "cache")[f.name()]
    dm_states = [[ca.DM(v) for v in x] for x in states]

    def per_step(fn, inputs) -> float:
        fn(*inputs[0])
        t0 = time.perf_counter()
        for x in inputs:
            fn(*x)
        return (time.perf_counter() - t0) / len(inputs) * 1e9
    ns_py = per_step(f, dm_states)        # the baseline: inputs already casadi.DM (its best case)
    ns_py_numpy = per_step(f, states)     # the same with NumPy arrays in (each converted by CasADi)
    ns_ext = per_step(ext, dm_states)     # reference: CasADi's own compiled C, called from Python
    worst = max(np.abs(lib(*x)[0] - np.asarray(f(*x)[0]).ravel()).max() for x in states[:200])
    return {"file": gains_path.name, "controller": gs.controller, "generate_s": t_gen, "compile_s": t_cc,
            "ns_c": ns_c, "ns_ctypes": ns_ctypes, "ns_python": ns_py, "ns_python_numpy": ns_py_numpy,
            "ns_external": ns_ext, "max_diff": worst,
            "instructions": f.n_instructions()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gains", action="append", type=Path, help="gains file (repeatable; default Tables 1 and 2)")
    ap.add_argument("--robot")
    ap.add_argument("--steps", type=int, default=1_000_000, help="steps timed in the C driver (default 10^6)")
    ap.add_argument("--python-steps", type=int, default=20_000, help="steps timed from Python (default 20000)")
    args = ap.parse_args(argv)

    from exo_verify.symbolic_model import build_model

    model = build_model(args.robot)
    print(f"robot: {model.robot.name} ({model.n} joints); one controller step = errors, law, "
          f"tau = M_nom(q) u (+ C_nom dq + G_nom), L_next = L + h dL/dt")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for g in args.gains or DEFAULT_GAINS:
            rows.append(bench_one(model, g, args.steps, args.python_steps, Path(tmp)))
    head = (f"{'gains file':<22} {'instr':>5} {'gcc s':>5} {'C ns':>6} {'ctypes ns':>9} {'CasADi-py ns':>12} "
            f"{'py/C':>6} {'py/ctypes':>9} {'(NumPy-in ns)':>13} {'(external ns)':>13} {'max|dtau|':>9}")
    print(head)
    for r in rows:
        print(f"{r['file']:<22} {r['instructions']:>5} {r['compile_s']:>5.2f} {r['ns_c']:>6.0f} {r['ns_ctypes']:>9.0f} "
              f"{r['ns_python']:>12.0f} {r['ns_python'] / r['ns_c']:>5.0f}x {r['ns_python'] / r['ns_ctypes']:>8.1f}x "
              f"{r['ns_python_numpy']:>13.0f} {r['ns_external']:>13.0f} {r['max_diff']:>9.1e}")
    print(f"C: the generated exo_controller() timed in a C driver, {args.steps} steps, best of 3.  ctypes: the same "
          f"library from Python, {args.python_steps} random states, one call per step.\nCasADi-py (the baseline): "
          f"the CasADi Function of the step evaluated from Python per step, inputs already casadi.DM;\n"
          f"NumPy-in: the same with NumPy arrays as inputs; external: the Function compiled by CasADi "
          f"(casadi.external), DM inputs.  max|dtau|: C vs CasADi, 200 states, N m.")
    return 0


if __name__ == "__main__":
    sys.exit(main())

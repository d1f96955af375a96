"""Nanoseconds per call of CasADi Functions generated to C, timed in a tight C loop.

:func:`build_timer` generates C for several Functions (one file, :func:`exo_verify.compile_cache.c_source`)
and a ``main`` that times each of them in turn, like ``benchmarks/bench_model.py`` times the nominal
forward dynamics: ``reps`` calls on fixed inputs, the first input nudged by 1e-12 at every call so
the compiler cannot hoist the call, the output summed; CPU time of the process
(``CLOCK_PROCESS_CPUTIME_ID``, as ``time.process_time`` in Python).  Each Function is timed ``rounds`` times and
the fastest round is printed (ns per call).  :meth:`CTimer.run` runs the executable once; call it
between other measurements to interleave them (the cores are shared: take minima over runs).
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exo_verify.compile_cache import c_source

_MAIN = r"""
#include <stdio.h>
#include <time.h>
#include "timed.h"
static double now_ns(void) {{
  struct timespec t; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); return t.tv_sec * 1e9 + t.tv_nsec;
}}
{blocks}
int main(void) {{
  double acc = 0.0;
{calls}
  printf("acc %g\n", acc);
  return 0;
}}
"""

_BLOCK = r"""
{inits}
static double time_{i}(long reps, int rounds, double* acc) {{
  const casadi_real* arg[{sz_arg}]; casadi_real* res[{sz_res}];
  static casadi_int iw[{sz_iw}]; static casadi_real w[{sz_w}];
  {outs}
  double best = 1e300, t0, ns; long k; int r;
  {set_args}
  for (r = 0; r < rounds; ++r) {{
    t0 = now_ns();
    for (k = 0; k < reps; ++k) {{
      in{i}_0[k % {n0}] += 1e-12;
      {fname}(arg, res, iw, w, 0);
      *acc += out{i}_0[0];
    }}
    ns = (now_ns() - t0) / reps;
    if (ns < best) best = ns;
  }}
  return best;
}}
"""


def _c_array(name: str, values) -> str:
    v = np.asarray(values, dtype=float).ravel(order="F")
    v = np.where(np.isfinite(v), v, np.sign(v) * 1e300)       # C has no literal for inf
    return f"static casadi_real {name}[{max(1, v.size)}] = {{{', '.join(repr(float(x)) for x in v) or '0'}}};"


@dataclass
class CTimer:
    """A compiled timing executable; :meth:`run` -> {name: ns per call}."""

    exe: Path
    names: list
    tmp: object

    def run(self) -> dict:
        out = subprocess.run([str(self.exe)], capture_output=True, text=True, check=True).stdout.split("\n")
        return {line.split()[0]: float(line.split()[1]) for line in out if line and not line.startswith("acc")}


def build_timer(cases, reps: int = 100_000, rounds: int = 3, flags=("-O2",)) -> CTimer:
    """``cases``: list of (label, casadi.Function, inputs (one array per input)); gcc ``flags``."""
    tmp = tempfile.TemporaryDirectory(prefix="exo-ctime-")
    d = Path(tmp.name)
    c_file, _ = c_source([f for _, f, _ in cases], "timed", d)
    blocks, calls = [], []
    for i, (label, f, inputs) in enumerate(cases):
        inits = "\n".join(_c_array(f"in{i}_{j}", inputs[j]) for j in range(f.n_in()))
        outs = " ".join(f"static casadi_real out{i}_{j}[{max(1, f.nnz_out(j))}];" for j in range(f.n_out()))
        set_args = " ".join([f"arg[{j}] = in{i}_{j};" for j in range(f.n_in())]
                            + [f"res[{j}] = out{i}_{j};" for j in range(f.n_out())])
        blocks.append(_BLOCK.format(i=i, inits=inits, outs=outs, set_args=set_args, fname=f.name(),
                                    sz_arg=max(1, f.sz_arg()), sz_res=max(1, f.sz_res()), sz_iw=max(1, f.sz_iw()),
                                    sz_w=max(1, f.sz_w()), n0=max(1, f.nnz_in(0))))
        calls.append(f'  printf("{label} %.3f\\n", time_{i}({int(reps)}, {int(rounds)}, &acc));')
    (d / "main.c").write_text(_MAIN.format(blocks="".join(blocks), calls="\n".join(calls)))
    exe = d / "timer"
    subprocess.run(["gcc", *flags, "-std=gnu99", "-o", str(exe), str(d / "main.c"), str(c_file), "-lm"],
                   check=True, capture_output=True)
    return CTimer(exe, [c[0] for c in cases], tmp)


_SPIN = r"""
#include <pthread.h>
#include <stdio.h>
#include <time.h>
static long reps;
static void* spin(void* a) {
  volatile double x = 0; long i; (void)a;
  for (i = 0; i < reps; ++i) x += 1e-9 * i;
  return 0;
}
static double now(clockid_t c) { struct timespec t; clock_gettime(c, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(int argc, char** argv) {
  pthread_t th[64]; int i, nt = 2; double w0, c0;
  if (argc > 1) sscanf(argv[1], "%d", &nt);
  reps = argc > 2 ? atol(argv[2]) : 100000000L;
  w0 = now(CLOCK_MONOTONIC); c0 = now(CLOCK_PROCESS_CPUTIME_ID);
  for (i = 0; i < nt; ++i) pthread_create(&th[i], 0, spin, 0);
  for (i = 0; i < nt; ++i) pthread_join(th[i], 0);
  printf("%f\n", (now(CLOCK_PROCESS_CPUTIME_ID) - c0) / (now(CLOCK_MONOTONIC) - w0));
  return 0;
}
"""


def cores_available(threads: int = 2, reps: int = 100_000_000) -> float:
    """Cores this process gets now: CPU time / wall time of ``threads`` plain C threads spinning
    (``reps`` additions each, about 0.1 s per 10^8 on a free core).  ``threads`` on an idle machine;
    less when other jobs hold the cores."""
    with tempfile.TemporaryDirectory(prefix="exo-spin-") as tmp:
        src, exe = Path(tmp, "spin.c"), Path(tmp, "spin")
        src.write_text("#include <stdlib.h>\n" + _SPIN)
        subprocess.run(["gcc", "-O2", "-pthread", "-o", str(exe), str(src)], check=True, capture_output=True)
        out = subprocess.run([str(exe), str(int(threads)), str(int(reps))], capture_output=True, text=True, check=True)
        return float(out.stdout)

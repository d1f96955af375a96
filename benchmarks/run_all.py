"""Run the benchmarks and gather their figures into one JSON, so a change's effect on speed is
one command away.

    python benchmarks/run_all.py --quick      # under 3 minutes on 2 cores
    python benchmarks/run_all.py              # the full benchmarks (about an hour)

Each benchmark runs in its own process (one after the other, so they do not share the cores)
and writes ``<name>.json`` through :mod:`figures`; this script collects them, with each
benchmark's wall time, exit status and the machine's state, into ``benchmarks/results/all.json``
(``--out`` to change).  A benchmark that fails is recorded with its exit status and the last
lines it printed; the script then exits 1.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from figures import machine  # noqa: E402

#: (name, script, arguments in quick mode, arguments in full mode)
BENCHMARKS = [
    ("simulate", "bench_simulate.py", ["--quick"], []),
    ("verify", "bench_verify.py", ["--quick"], []),
    ("synthesis", "bench_synthesis.py", ["--quick"], []),
    ("growth", "bench_growth.py", ["--quick"], []),
]


def run_one(name, script, args, results_dir) -> dict:
    t0 = time.perf_counter()
    env = {**os.environ, "EXO_VERIFY_BENCH_RESULTS": str(results_dir)}
    proc = subprocess.run([sys.executable, str(HERE / script), *args], capture_output=True, text=True, env=env,
                          cwd=HERE.parent)
    out = {"script": script, "arguments": args, "exit": proc.returncode, "seconds": time.perf_counter() - t0}
    path = Path(results_dir) / f"{name}.json"
    if proc.returncode == 0 and path.exists():
        out["figures"] = json.loads(path.read_text())
    else:
        out["last_lines"] = (proc.stdout + proc.stderr).strip().splitlines()[-15:]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every benchmark in its quick mode (under 3 minutes)")
    ap.add_argument("--only", default=None, help="comma list of benchmarks: " + ", ".join(b[0] for b in BENCHMARKS))
    ap.add_argument("--out", default=str(HERE / "results" / "all.json"), help="the JSON to write")
    a = ap.parse_args(argv)
    chosen = BENCHMARKS if a.only is None else [b for b in BENCHMARKS if b[0] in a.only.split(",")]
    if not chosen:
        print(f"--only {a.only!r}: no such benchmark", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    report = {"mode": "quick" if a.quick else "full", "machine": machine(), "benchmarks": {}}
    with tempfile.TemporaryDirectory(prefix="exo-bench-") as tmp:
        for name, script, quick, full in chosen:
            print(f"{name}: {script} {' '.join(quick if a.quick else full)}", flush=True)
            r = run_one(name, script, quick if a.quick else full, tmp)
            report["benchmarks"][name] = r
            print(f"  {r['seconds']:.1f} s, exit {r['exit']}", flush=True)
    report["seconds"] = time.perf_counter() - t0
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = out.with_suffix(".json.tmp")
    tmp_out.write_text(json.dumps(report, indent=1) + "\n")
    os.replace(tmp_out, out)
    failed = [n for n, r in report["benchmarks"].items() if r["exit"] != 0]
    print(f"total {report['seconds']:.1f} s; figures in {out}" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

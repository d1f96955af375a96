"""Wall time of the commands the README quotes, as a user runs them (one fresh process each).

Each command runs ``--repeat`` times (default 2) in a fresh Python process; the script prints the
range of wall times per command and the machine's load average before and after (os.getloadavg),
so a quoted range says under which load it was measured.  Outputs go to a temporary folder.

    /work/venv/bin/python benchmarks/bench_cli.py [--repeat N] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GAINS = ROOT / "examples" / "gains"

COMMANDS = {
    "main job (DIC Table 1)": ["--controller", "dic", "--gains", str(GAINS / "table1_dic.yaml")],
    "3-STA Table 1": ["--controller", "3sta", "--gains", str(GAINS / "table1_3sta.yaml")],
    "search dic --delta auto": ["search", "--controller", "dic", "--delta", "auto", "--out", "{tmp}/g.yaml"],
    "report dic --delta auto": ["report", "--controller", "dic", "--delta", "auto", "--out", "{tmp}/report"],
}


def run(args, tmp) -> tuple:
    argv = [a.replace("{tmp}", tmp) for a in args]
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "exo_verify.cli.main", *argv], cwd=tmp,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    return (time.perf_counter() - t0, proc.returncode,
            proc.stderr.strip().splitlines()[-1:] if proc.returncode > 1 else [])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None, help="substrings of the command names to run")
    opts = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores; load average before {os.getloadavg()[0]:.2f}")
    for name, args in COMMANDS.items():
        if opts.only and not any(s in name for s in opts.only):
            continue
        times, codes = [], set()
        for _ in range(opts.repeat):
            with tempfile.TemporaryDirectory() as tmp:
                t, code, err = run(args, tmp)
            times.append(t)
            codes.add(code)
            if err:
                print(f"  {name}: exit {code}: {err[0]}")
        print(f"{name:28s} {min(times):6.1f}-{max(times):6.1f} s over {len(times)} runs, exit {sorted(codes)}, "
              f"load average now {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

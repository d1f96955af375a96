"""Where every benchmark writes its figures: ``benchmarks/results/<name>.json``.

Each benchmark calls :func:`write_figures` once at its end with a flat-ish dict of the
figures it printed (seconds, ratios, counts), plus the machine's state; ``run_all.py``
gathers these files into one JSON.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def _cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else what ``platform`` says)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """Cores, CPU model, load average, Python and date of the machine the figures were measured on."""
    return {"cpu_count": os.cpu_count(), "cpu_model": _cpu_model(), "load_average_1min": round(os.getloadavg()[0], 2),
            "python": platform.python_version(), "date": time.strftime("%Y-%m-%dT%H:%M:%S")}


def write_figures(name: str, figures: dict, directory=None) -> Path:
    """Write ``figures`` (JSON-serialisable; numpy scalars converted) to ``<directory>/<name>.json``.

    ``directory`` defaults to ``$EXO_VERIFY_BENCH_RESULTS`` or ``benchmarks/results``.
    Returns the path written (atomically: a temporary file, then a rename).
    """
    dest = Path(directory or os.environ.get("EXO_VERIFY_BENCH_RESULTS") or RESULTS)
    dest.mkdir(parents=True, exist_ok=True)
    path = dest / f"{name}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps({"benchmark": name, "machine": machine(), **figures}, indent=1,
                              default=_plain) + "\n")
    os.replace(tmp, path)
    return path


def _plain(value):
    try:
        return value.item()          # numpy scalar
    except AttributeError:
        return str(value)

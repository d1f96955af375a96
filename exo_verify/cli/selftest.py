"""``exo-verify selftest [--itl FILE ...] [--json]``: IEEE 1788 test vectors against both interval cores.

Runs the ITF1788 vectors (default: the shipped ``exo_verify/data/itf1788/*.itl``) against the
prover's float64 intervals (:mod:`exo_verify.intervals`) and the independent checker's exact
rational intervals, read for containment, and checks the floating-point platform (round to
nearest, subnormals, no extended precision, no fused multiply-add, ``nextafter``); see
:mod:`exo_verify.lyapunov.selftest`.

Exit status: 0 nothing failed; 1 a vector or a platform check failed; 2 an ITL file that cannot be
read or does not parse (one line naming the file and line).
"""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    parser.add_argument("--itl", nargs="+", action="extend", metavar="FILE",
                        help="ITL file(s) of test vectors (default: the shipped ITF1788 files "
                             "libieeep1788_elem.itl and fi_lib.itl)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object (per core and operation: passed, failed, skipped, the first "
                             "failures; the platform checks) instead of the text report")


def run(args) -> int:
    from ..lyapunov.selftest import format_report, run_selftest

    report = run_selftest(args.itl)
    if args.json:
        print(json.dumps(report.as_dict(), indent=2))
    else:
        print(format_report(report))
    return 0 if report.ok else 1

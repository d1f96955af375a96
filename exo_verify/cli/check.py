"""``exo-verify check OUT.json``: re-verify a certificate file independently.

The file's recorded proof fields are not trusted: every joint's V and V-dot are re-derived
from the listed terms and the controller's vector field by the interval prover
(``exo_verify.lyapunov.interval_proof``, which shares no code with the LP search) and the
proof is re-run on the exact coefficients of the file.

Exit status: 0 every joint proven; 1 some joint not proven (the joint and a box where the
proof fails are named), or a recorded margin that the re-run does not reproduce;
2 unreadable or malformed file.
"""

from __future__ import annotations

import math

from ..lyapunov.certificate import read_certificate
from ..lyapunov.interval_proof import prove

#: relative tolerance when comparing a recorded margin with the re-proven one
MARGIN_RTOL = 1e-6


def add_arguments(parser) -> None:
    parser.add_argument("certificate", metavar="OUT.json", help="certificate file written by --certificate")
    parser.add_argument("--time-limit", type=float, default=30.0, metavar="S",
                        help="seconds allowed for the proof of one joint (default 30)")


def _box(box, coords) -> str:
    return ", ".join(f"{n} in [{lo:.6g}, {hi:.6g}]" for n, (lo, hi) in zip(coords, box))


def check_entries(entries, time_limit: float = 30.0):
    """Re-prove every entry; returns a list of (entry, ProofResult, problem or None)."""
    out = []
    for ent in entries:
        res = prove(ent["controller"], ent["gains"], ent["delta"], ent["terms"], ent["coefficients"],
                    time_limit=time_limit)
        problem = None
        rec = ent["proof"]
        if not res.proven:
            problem = "not proven"
        elif rec is not None and rec.proven and math.isfinite(rec.margin) \
                and rec.margin > res.margin * (1 + MARGIN_RTOL):
            problem = f"recorded margin {rec.margin:.6g} not reproduced (re-proven margin {res.margin:.6g})"
        out.append((ent, res, problem))
    return out


def run(args) -> int:
    if not math.isfinite(args.time_limit) or args.time_limit <= 0:
        from ..errors import InputError
        raise InputError("--time-limit must be a positive number of seconds")
    entries = read_certificate(args.certificate)
    results = check_entries(entries, time_limit=args.time_limit)
    status = 0
    for ent, res, problem in results:
        coords = ("e1", "e2", "e3") if ent["controller"] == "dic" else ("e1", "psi", "e3")
        g = ent["gains"]
        head = (f"joint {ent['joint']}: {ent['controller']} k1={g['k1']:g} k2={g['k2']:g} k3={g['k3']:g} "
                f"delta={ent['delta']:g} family={ent['family']} ({len(ent['terms'])} terms)")
        if problem is None:
            print(f"{head}: PROVEN, margin {res.margin:.6g} (V >= {res.v_min:.6g}, worst V-dot <= "
                  f"{res.vdot_max:.6g}), {res.n_boxes} boxes, {res.seconds:.2f} s")
        else:
            status = 1
            print(f"{head}: NOT PROVEN: {problem}: {res.reason}")
            if res.failing_box is not None:
                print(f"  joint {ent['joint']}: proof fails on the box {_box(res.failing_box, coords)}")
    n_ok = sum(1 for _, _, p in results if p is None)
    print(f"{n_ok} of {len(results)} joint(s) proven; the verdict rests on the interval re-proof "
          f"of the exact coefficients in {args.certificate}, not on its recorded proof fields")
    return status

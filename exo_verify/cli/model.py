"""``exo-verify model``: the model summary, or the entries of M, C, G in LaTeX."""

from __future__ import annotations

import json
import time

from . import options


def add_arguments(parser):
    options.add_robot(parser)
    parser.add_argument("--latex", action="store_true", help="print the entries of M, C and G in LaTeX")
    parser.add_argument("--digits", type=int, default=4,
                        help="significant digits of coefficients in --latex (default 4)")
    parser.add_argument("--json", action="store_true", help="machine-readable summary on stdout")


def _joint(robot, link) -> dict:
    out = {"name": link.name, "limits_rad": list(link.limits), "mass_kg": link.mass}
    if robot.convention in ("dh", "mdh"):
        out["dh"] = {"a": link.a, "alpha": link.alpha, "d": link.d, "offset": link.offset}
    else:
        out["axis"] = list(link.geometry[1])
    for key in ("armature", "viscous", "coulomb", "coulomb_negative"):
        if getattr(link, key, None):
            out[key] = getattr(link, key)
    return out


def _summary(model, seconds: float) -> dict:
    robot = model.robot
    return {
        "name": robot.name,
        "source": robot.source,
        "convention": robot.convention,
        "gravity": list(robot.gravity),
        "joints": [_joint(robot, link) for link in robot.links],
        "notes": list(robot.notes),
        "n_parameters": int(model.p_nominal.size),
        "instructions": model.instruction_counts(),
        "derivation_seconds": round(seconds, 3),
    }


def _print_summary(s: dict) -> None:
    print(f"robot: {s['name']}  ({s['source']})")
    print(f"convention: {s['convention']}, gravity {s['gravity']} m/s^2, {s['n_parameters']} inertial parameters")
    print(f"{'#':>2} {'joint':38s} {'limits [deg]':>18s} {'mass [kg]':>10s}")
    for i, j in enumerate(s["joints"], 1):
        lo, hi = (x * 57.29577951308232 for x in j["limits_rad"])
        print(f"{i:>2} {j['name']:38s} {lo:8.1f} .. {hi:6.1f} {j['mass_kg']:10.3f}")
    print("CasADi instructions (after common-subexpression elimination):")
    for name, count in s["instructions"].items():
        print(f"  {name:18s} {count:7d}")
    print(f"derivation: {s['derivation_seconds']:.2f} s")
    for note in s["notes"]:
        print(f"note: {note}")


def run(args) -> int:
    from ..errors import InputError
    from ..symbolic_model import build_model, load_robot

    if args.digits < 1 or args.digits > 17:
        raise InputError(f"--digits {args.digits}: must be between 1 and 17")
    if args.latex:
        from ..symbolic_model.latex import latex_entries

        print(latex_entries(load_robot(args.robot), digits=args.digits))
        return 0
    t0 = time.perf_counter()
    model = build_model(args.robot)
    summary = _summary(model, time.perf_counter() - t0)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_summary(summary)
    return 0

"""``exo-verify search``: synthesise gains certified for a Delta (or the Delta the robot produces).

    exo-verify search --controller dic --delta auto --objective torque --out gains.yaml
    exo-verify search --controller dic --delta 2.5 --joints 1,2 --objective margin --out g.yaml

Exit status: 0 every synthesised joint certified at the required level (and files written),
1 no certified gains found, 2 unusable input.
"""

from __future__ import annotations

import json
import sys


def add_arguments(parser):
    parser.add_argument("--controller", required=True, help="dic or 3sta")
    parser.add_argument("--delta", required=True,
                        help="bound on |d f/dt| (rad/s^3): a number, a comma list (one per joint), or auto "
                             "(estimated along the tracking scenario over sampled plants)")
    parser.add_argument("--joints", help="comma list of 1-based joints to synthesise (default all)")
    parser.add_argument("--out", metavar="FILE", help="write the gains file here (certificate beside it)")
    parser.add_argument("--json", action="store_true", help="machine-readable summary on stdout")
    add_synthesis_options(parser)


def add_synthesis_options(parser):
    """Options shared by ``search`` and ``report``."""
    parser.add_argument("--family", default="auto", help="paper | gf4 | gf5 | gf6 | auto (default auto)")
    parser.add_argument("--objective", default="torque", help="torque | rmse | margin (default torque)")
    parser.add_argument("--require", default="proof", help="proof (default) or numeric")
    parser.add_argument("--duration", type=float, default=10.0, help="tracking-scenario length, s (default 10)")
    parser.add_argument("--robot", metavar="FILE", help="robot YAML file (default: the shipped 5-DOF exoskeleton)")
    parser.add_argument("--no-progress", action="store_true", help="no progress display on stderr")


def parse_deltas(text: str, n: int, robot=None, model=None, say=None):
    """(deltas (n,), basis) from a --delta option: number, comma list or ``auto``."""
    import numpy as np

    from ..errors import InputError
    from ..gains import parse_delta

    if text.strip().lower() == "auto":
        from ..simulate.delta import estimate_delta

        if say:
            say("estimating Delta along the tracking scenario over sampled plants")
        d, basis = estimate_delta(model)
        return np.asarray(d, float), f"estimated: {basis}"
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--delta {text!r}: expected a number, a comma list of numbers, or auto") from None
    from ..lyapunov.verify import check_delta

    deltas = parse_delta(values if len(values) > 1 else values[0], "--delta", n)
    for d in deltas:
        check_delta(float(d), "--delta")
    return deltas, "--delta"


def parse_joints(text, n: int):
    from ..errors import InputError

    if text is None:
        return list(range(1, n + 1))
    try:
        joints = sorted({int(v) for v in text.split(",")})
    except ValueError:
        raise InputError(f"--joints {text!r}: expected a comma list of joint numbers") from None
    bad = [j for j in joints if not 1 <= j <= n]
    if bad:
        raise InputError(f"--joints: joint(s) {bad} outside 1..{n}")
    return joints


def check_common(args):
    from ..errors import InputError
    from ..lyapunov.verify import AUTO_ORDER

    if args.controller not in ("dic", "3sta"):
        raise InputError(f"--controller {args.controller}: gain synthesis needs a Lyapunov analysis (dic or 3sta)")
    if args.family not in (*AUTO_ORDER, "auto"):
        raise InputError(f"--family {args.family}: choose paper, gf4, gf5, gf6 or auto")
    if args.require not in ("proof", "numeric"):
        raise InputError(f"--require {args.require}: choose proof or numeric")


def run(args) -> int:
    from pathlib import Path

    from ..errors import InputError
    from ..progress import ProgressBar
    from ..symbolic_model import build_model
    from ..synthesis.gain_search import (OBJECTIVES, SynthesisFailed, all_certified, describe, synthesise,
                                         write_outputs)

    check_common(args)
    if args.objective not in OBJECTIVES:
        raise InputError(f"--objective {args.objective}: choose torque, rmse or margin")
    from ..simulate.loop import n_steps_for

    n_steps_for(args.duration, 1e-3)  # the same limits as `exo-verify simulate`
    if args.out is not None:
        from ..validation import check_output_file

        check_output_file(args.out, "--out")
        out = Path(args.out)
        check_output_file(out.with_name(out.stem + ".certificate.json"), "--out (certificate beside it)")
    model = build_model(args.robot)
    joints = parse_joints(args.joints, model.n)
    quiet = args.no_progress

    def say(msg):
        if not quiet:
            print(f"exo-verify search: {msg}", file=sys.stderr, flush=True)

    deltas, basis = parse_deltas(args.delta, model.n, model=model, say=say)
    say(f"Delta per joint from {basis}")
    try:
        result = synthesise(args.controller, deltas, joints, args.family, args.objective, args.require, model,
                            args.duration, say=say,
                            progress_factory=lambda label, total: ProgressBar(total, label, not quiet))
    except SynthesisFailed as exc:
        print(f"exo-verify search: no certified gains: {exc}", file=sys.stderr)
        return 1
    ok = all_certified(result, args.require)
    paths = write_outputs(result, args.out) if (args.out and ok) else {}
    if args.json:
        print(json.dumps({"controller": result.controller, "objective": result.objective, "delta_basis": basis,
                          "joints": result.joints, "deltas": result.deltas.tolist(),
                          "gains": {k: v.tolist() for k, v in result.gains.items()},
                          "normalised": result.normalised, "objective_values": result.objective_values,
                          "reports": [r.to_json() for r in result.reports], "notes": result.notes,
                          "files": {k: str(v) for k, v in paths.items()}, "seconds": result.seconds}, indent=2))
    else:
        print(f"Delta from {basis}")
        print(describe(result, args.require))
        for k, v in paths.items():
            print(f"wrote {k}: {v}")
        if args.out and not ok:
            print("nothing written: not every joint reached the required level at its own Delta", file=sys.stderr)
    return 0 if ok else 1

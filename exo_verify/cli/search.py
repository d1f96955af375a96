"""``exo-verify search``: synthesise gains certified for a Delta (or the Delta the robot produces).

    exo-verify search --controller dic --delta auto --objective torque --out gains.yaml
    exo-verify search --controller dic --delta 2.5 --joints 1,2 --objective margin --out g.yaml
    exo-verify search --controller dic --robot-level [--uncertainty-scale S] --out g.yaml

With ``--bracket``, after the choice, the Delta bracket of the chosen gains of every joint (largest
Delta proven, smallest refuted: :mod:`exo_verify.synthesis.chosen_bracket`) is reported and written
with the gains (not computed with ``--robot-level``).

Exit status: 0 every synthesised joint certified at the required level (and files written),
1 no certified gains found, 2 unusable input.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from . import options


def add_arguments(parser):
    options.add_controller(parser, lyapunov=True, required=True, meaning="controller of the gains to synthesise",
                           checked_at_parse=False)
    options.add_delta(parser)
    parser.add_argument("--robot-level", action="store_true",
                        help="gains proven at robot level (docs/robot_level.md): smallest peak torque among the "
                             "proven candidates; the robot certificate is written beside the gains")
    parser.add_argument("--uncertainty-scale", type=float, default=1.0, metavar="S",
                        help="with --robot-level: the robot file's uncertainty block times S (default 1)")
    options.add_scenario(parser, "--robot-level", checked_at_parse=False)   # unused without --robot-level
    options.add_compensation(parser, "--robot-level")
    options.add_no_disturbance(parser, "--robot-level")
    parser.add_argument("--joints", help="comma list of 1-based joints to synthesise (default all)")
    parser.add_argument("--out", metavar="FILE", help="write the gains file here (certificate beside it)")
    parser.add_argument("--json", action="store_true", help="machine-readable summary on stdout")
    options.add_synthesis_options(parser)
    options.add_dask(parser, "the certification jobs")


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


def run(args) -> int:
    from pathlib import Path

    from ..lyapunov import resolve_deltas
    from ..progress import bar_factory, stage_printer
    from ..symbolic_model import build_model
    from ..synthesis.gain_search import SynthesisFailed, all_certified, describe, synthesise, write_outputs

    options.check_synthesis_options(args)
    options.check_dask(args)
    if args.robot_level:
        if args.dask is not None:
            from ..errors import InputError

            raise InputError("--dask: not available with --robot-level (its per-joint jobs run on the local pool)")
        return _robot_level(args)
    if args.delta is None:
        from ..errors import InputError

        raise InputError("--delta is required (or give --robot-level)")
    if args.out is not None:
        from ..validation import check_output_file

        check_output_file(args.out, "--out")
        out = Path(args.out)
        check_output_file(out.with_name(out.stem + ".certificate.json"), "--out (certificate beside it)")
    model = build_model(args.robot)
    joints = parse_joints(args.joints, model.n)
    say = stage_printer("exo-verify search", args.no_progress)
    deltas = resolve_deltas(args.delta, model.n, model=model, say=say)
    basis = deltas.basis
    say(f"Delta per joint from {basis}")
    try:
        with options.dask_pool(args) as pool:
            if pool is not None:
                say(f"certification jobs run on {pool.where}")
            result = synthesise(args.controller, deltas.values, joints, args.family, args.objective, args.require,
                                model, args.duration, executor=pool and pool.executor, say=say,
                                progress_factory=bar_factory(args.no_progress), bracket=args.bracket)
    except SynthesisFailed as exc:
        print(f"exo-verify search: no certified gains: {exc}", file=sys.stderr)
        return 1
    ok = all_certified(result, args.require)
    paths = write_outputs(result, args.out) if (args.out and ok) else {}
    if args.json:
        summary = {"controller": result.controller, "objective": result.objective, "delta_basis": basis,
                   "joints": result.joints, "deltas": result.deltas.tolist(),
                   "gains": {k: v.tolist() for k, v in result.gains.items()},
                   "normalised": result.normalised, "objective_values": result.objective_values,
                   "reports": [options.with_name(r.to_json(), model.robot) for r in result.reports],
                   "notes": result.notes,
                   "brackets": None if not args.bracket else [
                       options.with_name(_bracket_json(j, r), model.robot) for j, r in zip(result.joints,
                                                                                           result.reports)],
                   "files": {k: str(v) for k, v in paths.items()}, "seconds": result.seconds}
        if deltas.estimated_on is not None:
            summary["delta_estimated_on"] = deltas.estimated_on
        print(json.dumps(summary, indent=2))
    else:
        print(f"Delta from {basis}")
        print(model.robot.joints_line())
        print(describe(result, args.require))
        for k, v in paths.items():
            print(f"wrote {k}: {v}")
        if args.out and not ok:
            print("nothing written: not every joint reached the required level at its own Delta", file=sys.stderr)
    return 0 if ok else 1


def _bracket_json(joint: int, rep) -> dict:
    """The bracket of one synthesised joint in the summary: both ends, the ratio, and the proven end over
    the Delta the gains were synthesised for."""
    b = rep.bracket
    return {"joint": joint, "delta": rep.delta, "proven": b.proven.delta, "family": b.proven.family,
            "refuted": b.refuted, "refuted_by": b.refuted_by, "ratio": b.ratio,
            "proven_over_delta": None if b.proven.delta is None else b.proven.delta / rep.delta,
            "place": b.place(rep.delta)}


def _robot_level(args) -> int:
    import math
    from pathlib import Path

    from ..errors import InputError
    from ..gains import save_gains
    from ..lyapunov.robot.certificate import write_robot_certificate
    from ..lyapunov.robot.report import format_report
    from ..progress import stage_printer
    from ..simulate.scenarios import get_scenario
    from ..symbolic_model import build_model
    from ..synthesis.robot_search import search_robot_gains
    from ..validation import check_output_file

    if not (math.isfinite(args.uncertainty_scale) and 0 <= args.uncertainty_scale <= 1):
        raise InputError(f"--uncertainty-scale {args.uncertainty_scale}: must be in [0, 1]")
    if args.out is not None:
        check_output_file(args.out, "--out")
        out = Path(args.out)
        cert = out.with_name(out.stem + ".certificate.json")
        check_output_file(cert, "--out (certificate beside it)")
    model = build_model(args.robot)
    scenario = get_scenario(args.scenario, model.n)
    say = stage_printer("exo-verify search", args.no_progress, timed=True)
    res = search_robot_gains(model, args.controller, scenario, args.uncertainty_scale, args.compensation, say=say,
                             disturbance=not args.no_disturbance)
    result = {"controller": res.controller, "uncertainty_scale": res.uncertainty_scale,
              "candidates": res.candidates, "seconds": res.seconds,
              "gains": None if res.gainset is None else {k: v.tolist() for k, v in res.gainset.gains.items()},
              "peak_torque": res.peak_torque, "report": None if res.report is None else res.report.to_json()}
    if res.gainset is not None and args.out is not None:
        from ..lyapunov.robot_record import model_record

        res.gainset.robot = model_record(model)
        write_robot_certificate(cert, res.report, res.gainset, model, scenario)
        save_gains(res.gainset, out, f"synthesised by exo-verify search --robot-level (uncertainty scale "
                                     f"{res.uncertainty_scale:g}); robot certificate: {cert.name}")
        result["files"] = {"gains": str(out), "certificate": str(cert)}
    if args.json:
        print(json.dumps(result, indent=2, default=str))
    else:
        for c in res.candidates:
            print(f"candidate {c['normalised']}: {c['verdict']} - {c['reason']}")
        if res.report is not None:
            print(format_report(res.report))
            print(f"chosen (smallest peak torque {max(res.peak_torque):.4g} N m): "
                  + ", ".join(f"{k} = {np.round(v, 4).tolist()}" for k, v in res.gainset.gains.items()))
        else:
            print("no candidate was proven at robot level; nothing written", file=sys.stderr)
    return 0 if res.gainset is not None else 1


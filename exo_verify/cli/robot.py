"""``exo-verify robot``: the robot-level verdict of a gains file (docs/robot_level.md).

    exo-verify robot --controller dic --gains G.yaml [--robot FILE] [--scenario tracking] [--compensation]
                     [--no-disturbance] [--uncertainty-scale S] [--json] [--certificate OUT.json]

Without ``--uncertainty-scale`` the ladder runs: the exact model (scale 0), a tenth of the robot
file's uncertainty block (0.1), then the block itself (1); each rung is reported before the next,
and a rung is tried only after the one below it was proven.  The verdict (and the exit status) is
the one of the highest scale asked for: 0 proven, 1 not certified or refuted, 2 unusable input.
"""

from __future__ import annotations

import json
import math

from ..defaults import ROBOT_FAMILIES, ROBOT_FAMILY_ORDER
from ..lyapunov.robot.velocity_terms import VELOCITY_TERMS
from . import options

LADDER = (0.0, 0.1, 1.0)


def add_arguments(parser) -> None:
    options.add_controller(parser, lyapunov=True)
    parser.add_argument("--gains", required=True, help="gains file (YAML)")
    options.add_robot(parser)
    options.add_accept_other_robot(parser)
    options.add_scenario(parser, checked_at_parse=False)   # get_scenario's message names the unknown one
    options.add_compensation(parser)
    options.add_no_disturbance(parser)
    parser.add_argument("--velocity-terms", choices=VELOCITY_TERMS, default=VELOCITY_TERMS[0],
                        help="where the velocity-dependent terms of the plant go: delta (default; differentiated "
                             "into the perturbation of the e3 equation) or e2 (kept in the e2 equation, bounded by "
                             "their coefficient); docs/robot_level.md, section 9")
    parser.add_argument("--uncertainty-scale", type=float, default=None, metavar="S",
                        help="one rung: the robot file's uncertainty block times S (default: the ladder 0, 0.1, 1)")
    parser.add_argument("--initial-errors", type=float, nargs=2, metavar=("E1", "E2"), default=None,
                        help="also decide whether every initial error |e1| <= E1 rad, |e2| <= E2 rad/s (all joints, "
                             "e3 = 0) lies in the proven region")
    parser.add_argument("--settling-time", type=float, default=None, metavar="T",
                        help="also require the proven settling-time bound to be at most T seconds (exit 1 with the "
                             "proven bound when it is longer)")
    parser.add_argument("--family", default="auto",
                        help="candidate family of the joint certificates: gf4 ... gf8, or auto (default: "
                             + ", ".join(ROBOT_FAMILY_ORDER) + ", in that order)")
    parser.add_argument("--json", action="store_true", help="machine-readable report on stdout")
    parser.add_argument("--certificate", metavar="OUT.json", help="write the robot certificate when proven")
    parser.add_argument("--no-witness", action="store_true", help="do not look for a diverging simulation")
    parser.add_argument("--region-bracket", type=int, default=0, metavar="RUNS",
                        help="for every proven rung, the largest dilation of the proven region from which a Monte "
                             "Carlo of RUNS plants still converges (evidence beside the proof; default 0: off)")
    options.add_proof_budget(parser)
    options.add_progress(parser)


def _validate(args, model):
    from ..errors import InputError

    scale = args.uncertainty_scale
    if scale is not None and not (math.isfinite(scale) and 0 <= scale <= 1):
        raise InputError(f"--uncertainty-scale {scale}: must be in [0, 1]")
    if args.family not in ROBOT_FAMILIES:
        raise InputError(f"--family {args.family}: choose {', '.join(ROBOT_FAMILIES)} (the robot-level condition "
                         f"needs degree >= 3 generalized forms)")
    if args.region_bracket < 0:
        raise InputError(f"--region-bracket {args.region_bracket}: the number of runs must be 0 (off) or positive")
    if args.region_bracket and args.velocity_terms != "delta":
        raise InputError("--region-bracket with --velocity-terms e2: the Monte Carlo starts its integral state from "
                         "the e3 of --velocity-terms delta; ask for the bracket with the default formulation")
    if args.settling_time is not None and not (math.isfinite(args.settling_time) and args.settling_time > 0):
        raise InputError(f"--settling-time {args.settling_time}: expected a positive number of seconds")
    if args.initial_errors is not None and not all(v > 0 and math.isfinite(v) for v in args.initial_errors):
        raise InputError(f"--initial-errors {args.initial_errors}: an empty region; give two positive numbers")
    wants_uncertainty = scale is None or scale > 0
    if wants_uncertainty and all(float(max(v)) == 0 for v in model.robot.uncertainty.values()):
        raise InputError(f"{model.robot.source}: the robot has no uncertainty block (every half-width is 0); "
                         f"use --uncertainty-scale 0 or give the file an uncertainty block")
    if args.certificate is not None:   # an empty path is refused, not ignored
        from ..validation import check_output_file

        check_output_file(args.certificate, "--certificate")
    return LADDER if scale is None else (scale,)


def run(args) -> int:
    from ..gains import load_gains
    from ..lyapunov.robot.report import format_report
    from ..lyapunov.robot.verdict import verify_robot
    from ..progress import stage_printer
    from ..simulate.scenarios import get_scenario
    from ..symbolic_model import build_model

    budget = options.proof_budget(args)
    gs = load_gains(args.gains, args.controller)
    options.check_robot_record(args, gs.robot, gs.source)
    model = build_model(args.robot)
    scenario = get_scenario(args.scenario, model.n)
    rungs = _validate(args, model)
    if gs.controller not in options.controllers(lyapunov=True):
        from ..errors import InputError

        raise InputError(f"{gs.source}: the robot-level verdict needs 3-STA or DIC gains")
    if gs.n_joints != model.n:
        from ..errors import InputError

        raise InputError(f"{gs.source}: {gs.n_joints} joints in the gains file, but the robot has {model.n}")
    say = stage_printer("exo-verify robot", args.no_progress, timed=True)
    if not args.json:
        for note in model.robot.notes:
            print(f"note: {note}")
        print(model.robot.joints_line())
    reports = []
    for scale in rungs:
        rep = verify_robot(model, gs, scenario, scale, args.compensation, args.family, budget, say,
                           witness=not args.no_witness, disturbance=not args.no_disturbance,
                           velocity_in_e2=args.velocity_terms == "e2")
        reports.append(rep)
        if rep.proven and args.region_bracket:
            from ..lyapunov.robot.region_bracket import region_bracket

            say(f"region bracket at scale {scale:g}: Monte Carlo of {args.region_bracket} plants per dilation")
            rep.region_bracket = region_bracket(model, gs, rep, scenario, runs=args.region_bracket)
        if not args.json:
            print(format_report(rep))
            print()
        if not rep.proven:
            break
    final = reports[-1]
    status = 0 if (final.proven and final.uncertainty_scale == rungs[-1]) else 1
    inside, proven = None, status == 0     # each request of a proven rung is decided and reported
    if args.initial_errors is not None and proven:
        from ..lyapunov.robot.verdict import initial_errors_inside

        inside = initial_errors_inside(final, gs, *args.initial_errors)
        status = status if inside["inside"] else 1
        if not args.json:
            print(f"initial errors |e1| <= {args.initial_errors[0]:g} rad, |e2| <= {args.initial_errors[1]:g} rad/s: "
                  f"{inside['reason']}")
    settling = None
    if args.settling_time is not None and proven:
        bound = final.settling_time_bound
        settling = {"asked": args.settling_time, "proven": bound, "met": bool(bound <= args.settling_time)}
        status = status if settling["met"] else 1
        if not args.json:
            print(f"settling time T <= {args.settling_time:g} s: " + (
                f"the proven bound {bound:.4g} s meets it" if settling["met"] else
                f"refused: the proven bound is {bound:.4g} s ({bound / args.settling_time:.3g} x the time asked; "
                f"the rates kappa_j of the joint proofs and the level of W set it)"))
    if args.certificate and status == 0:
        from ..lyapunov.robot.certificate import write_robot_certificate

        write_robot_certificate(args.certificate, final, gs, model, scenario)
        say(f"robot certificate written to {args.certificate}")
    if args.json:
        out = _named(final.to_json(), model.robot)
        out["ladder"] = [_named(r.to_json(), model.robot) for r in reports]
        out["initial_errors"] = inside
        out["settling_time"] = settling
        out["exit_status"] = status
        out["robot_notes"] = list(model.robot.notes)
        print(json.dumps(out, indent=2, default=str))
    else:
        top = "proven" if status == 0 else ("refuted" if final.verdict == "refuted" else "not certified")
        if status == 1 and final.proven and final.uncertainty_scale == rungs[-1]:
            top = "proven, but what was asked of it above is refused"
        stopped = "" if final.uncertainty_scale == rungs[-1] else (
            f" (the ladder stopped at scale {final.uncertainty_scale:g}: {final.verdict}; "
            f"scale {rungs[-1]:g} not tried)")
        print(f"robot-level verdict at uncertainty scale {rungs[-1]:g}: {top}{stopped} (exit {status})")
    return status


def _named(report: dict, robot) -> dict:
    """A rung's JSON with each joint's name beside its number (:func:`options.with_name`)."""
    return {**report, "joints": [options.with_name(j, robot) for j in report["joints"]]}

"""``exo-verify --controller dic --gains gains.yaml``: the default action (Lyapunov verification).

Exit status: 0 when every joint reaches the level asked by ``--require`` (``proof``, the
default: every joint "proven"; ``numeric``: "proven" or "numerically verified"), 1 when any
joint does not, 2 for unusable input (one line on stderr).  NTSMC gains have no Lyapunov
analysis (the paper gives none): that request is unusable input (exit 2, use
``exo-verify simulate``).  This layer parses, calls :func:`exo_verify.lyapunov.verify_gains`
and prints; it holds no CasADi symbols.
"""

from __future__ import annotations

import json

from ..errors import InputError
from ..gains import load_gains
from ..parallel import default_workers
from ..progress import stage_printer
from . import options

#: what the report says of the proof stage (the interval prover is part of the package)
PROOF_NOTE = "interval proof available"


def add_arguments(parser) -> None:
    options.add_controller(parser)
    parser.add_argument("--gains", required=True, help="gains file (YAML)")
    options.add_delta(parser)
    options.add_family(parser)
    options.add_require(parser)
    parser.add_argument("--json", action="store_true", help="machine-readable report on stdout")
    parser.add_argument("--certificate", metavar="OUT.json", help="write the coefficients and evidence of "
                                                                   "every certified joint")
    parser.add_argument("--simulate", action="store_true",
                        help="also simulate the robot (--robot; default: the shipped exoskeleton) with these gains")
    options.add_bracket(parser, "also bracket every joint's Delta: the largest Delta with an interval proof and "
                                "the smallest refuted Delta (a column of the table, 'bracket' in the JSON and the "
                                "certificate)")
    options.add_removed(parser, "--no-largest-delta",
                        "leave it out (no bracket is the default) and use --bracket to ask for one")
    options.add_proof_budget(parser)
    options.add_robot(parser)
    options.add_accept_other_robot(parser)


def _check_options(args):
    options.check_family(args.family)
    options.check_require(args.require)
    budget = options.proof_budget(args)
    if args.certificate is not None:   # an empty path is refused, not ignored
        from ..validation import check_output_file

        check_output_file(args.certificate, "--certificate")
    return budget


def _write_certificate(path, report, say, robot_file=None) -> None:
    from ..lyapunov.bracket_certificate import bracket_json
    from ..lyapunov.certificate import write_certificate
    from ..lyapunov.robot_record import robot_record

    entries = report.certificate_entries()
    brackets = [bracket_json(r.joint, r.controller, r.gains, r.bracket) for r in report.joints if r.bracket]
    if entries or brackets:
        write_certificate(path, entries, brackets, robot=robot_record(robot_file))
        which = ", ".join(str(e["joint"]) for e in entries) or "none"
        say(f"certificate of joint(s) {which} of {len(report.joints)}"
            + (f" and {len(brackets)} Delta bracket(s)" if brackets else "") + f" written to {path}")
    else:
        say(f"no joint certified: no certificate written to {path}")


def _print(args, gs, deltas, report, status, sim, robot) -> None:
    """The report on stdout; ``robot`` (or None) names the joints (:func:`options.named_robot`)."""
    from ..lyapunov import format_table

    if args.json:
        out = {"format": "exo-verify-report/1", "controller": gs.controller, "gains_file": gs.source,
               "delta_source": report.delta_basis, "family": args.family, "require": args.require,
               "proof": PROOF_NOTE, "exit_status": status,
               "joints": [options.with_name(r.to_json(), robot) for r in report.joints]}
        if deltas.estimated_on is not None:
            out["delta_estimated_on"] = deltas.estimated_on
        if sim is not None:
            out["simulation"] = sim.metrics
        print(json.dumps(out, indent=2, default=str))
        return
    print(f"exo-verify: {gs.controller} gains from {gs.source}; Delta from {report.delta_basis}; {PROOF_NOTE}")
    if robot is not None:
        print(robot.joints_line())
    print("verdicts: proven = interval proof; numerically verified = LP + exchange + dense re-check "
          "(NOT a proof); not certified = family too small (says nothing about stability); "
          "refuted = necessary condition (exact) or a divergence witness (simulation evidence)")
    print(format_table(report.joints))
    print(f"required level: {args.require} -> exit {status}")
    if sim is not None:
        print()
        print(sim.format_table())


def run(args) -> int:
    budget = _check_options(args)
    gs = load_gains(args.gains, args.controller)
    if gs.controller == "ntsmc":
        raise InputError(f"{gs.source}: no Lyapunov analysis for NTSMC (the paper gives none); "
                         f"use 'exo-verify simulate' for these gains")
    from ..lyapunov import check_range, resolve_deltas, verify_gains

    options.check_robot_record(args, gs.robot, gs.source)
    model = options.robot_model(args, gs, simulates=args.simulate)
    deltas = resolve_deltas(args.delta, gs.n_joints, gs.delta, gs.source, model=model)
    for j in range(gs.n_joints):
        check_range(gs.controller, gs.joint(j), float(deltas.values[j]), j + 1)
    say = stage_printer("exo-verify", timed=True)
    say(f"{gs.n_joints} joint(s), controller {gs.controller}, family {args.family}, Delta from {deltas.basis}")
    report = verify_gains(gs, deltas.values, family=args.family, bisect=False,
                          bracket=args.bracket, progress=say,
                          workers=default_workers(),
                          budget=budget, delta_basis=deltas.basis)
    status = report.exit_status(args.require)
    sim = None
    if args.simulate:
        from ..simulate.experiments import simulate_gains

        say(f"simulating {model.robot.label} with these gains")
        sim = simulate_gains(gs, model=model)
    if args.certificate:
        _write_certificate(args.certificate, report, say, args.robot)
    _print(args, gs, deltas, report, status, sim, options.named_robot(args, gs.n_joints, model))
    return status

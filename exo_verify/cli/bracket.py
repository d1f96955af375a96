"""``exo-verify bracket --controller dic --gains FILE``: only the Delta bracket of every joint.

Per joint: the largest Delta with an interval proof and the smallest Delta refuted (the necessary
bound k3, exact, or a divergence witness), their ratio, and where the Delta asked (``--delta`` or
the gains file's) lies.  A Delta asked above the proven end and below k3 gets a proof attempt of its
own, which becomes the proven end when it holds (:func:`exo_verify.lyapunov.bracket.proven_at_asked`).
No paper conditions and no verdict at one Delta: the fast path for CI and for synthesis.
``--certificate OUT.json`` writes the proof of every proven end and every witness, which
``exo-verify check`` replays.

Exit status: 0 when every joint's Delta asked lies in its proven range (or no Delta is given), 1
when some does not, 2 for unusable input.
"""

from __future__ import annotations

import json

from ..errors import InputError
from ..gains import load_gains
from ..progress import stage_printer
from . import options


def add_arguments(parser) -> None:
    options.add_controller(parser, lyapunov=True)
    parser.add_argument("--gains", required=True, help="gains file (YAML)")
    parser.add_argument("--joints", metavar="LIST", help="joints to bracket, e.g. 1,3 (default: all)")
    options.add_delta(parser)
    options.add_family(parser)
    parser.add_argument("--json", action="store_true", help="machine-readable brackets on stdout")
    parser.add_argument("--certificate", metavar="OUT.json",
                        help="write the proof of every proven end and every divergence witness")
    options.add_robot(parser)
    options.add_accept_other_robot(parser)


def parse_joints(text, n: int) -> list:
    """1-based joint numbers from "1,3,5" (all ``n`` when ``text`` is None); InputError otherwise."""
    if text is None:
        return list(range(1, n + 1))
    try:
        joints = [int(v) for v in str(text).split(",")]
    except ValueError:
        raise InputError(f"--joints: expected a comma list of joint numbers, got {text!r}") from None
    bad = [j for j in joints if not 1 <= j <= n]
    if bad:
        raise InputError(f"--joints: joint {bad[0]} is not in 1..{n} (the gains file has {n} joints)")
    if len(set(joints)) != len(joints):
        raise InputError(f"--joints: a joint is listed twice in {text!r}")
    return joints


def _deltas(args, gs, model):
    """The Delta asked (:class:`~exo_verify.lyapunov.Deltas`), or None when none is given."""
    if args.delta is None and gs.delta is None:
        return None
    from ..lyapunov import resolve_deltas

    return resolve_deltas(args.delta, gs.n_joints, gs.delta, gs.source, model=model)


def _row(j, g, b, delta) -> str:
    p = "none" if b.proven.delta is None else f"{b.proven.delta:.4g}"
    r = "none" if b.refuted is None else f"{b.refuted:.4g}"
    ratio = "-" if b.ratio is None else f"{b.ratio:.3g}"
    place = "-" if delta is None else b.place(float(delta))
    return (f"{j:>5}  {g['k1']:>7.4g} {g['k2']:>7.4g} {g['k3']:>7.4g}  {p:>9} {b.proven.family or '-':<6} "
            f"{r:>9} {b.refuted_by or '-':<20} {ratio:>6}  {place}")


def _print_table(gs, joints, brackets, deltas, asked, robot) -> None:
    print(f"exo-verify bracket: {gs.controller} gains from {gs.source}")
    if robot is not None:
        print(robot.joints_line())
    if asked is not None and asked.estimated_on is not None:
        print(f"Delta asked from {asked.basis}")
    head = (f"{'joint':>5}  {'k1':>7} {'k2':>7} {'k3':>7}  {'proven':>9} {'family':<6} {'refuted':>9} "
            f"{'refuted by':<20} {'ratio':>6}  Delta asked")
    print(head)
    print("-" * len(head))
    for j, b in zip(joints, brackets):
        print(_row(j, gs.joint(j - 1), b, None if deltas is None else deltas[j - 1]))
    print()
    for j, b in zip(joints, brackets):
        print(f"joint {j}: proven end: {b.proven.basis}")
        print(f"joint {j}: refuted end: {b.refuted_basis}")
    print("proven: largest Delta with an interval proof (it holds for every smaller Delta); refuted: smallest "
          "Delta refuted (k3 by the necessary condition, exact; or a divergence witness, simulation evidence)")


def _status(brackets, joints, deltas) -> int:
    if deltas is None:
        return 0
    ok = all(b.proven.delta is not None and float(deltas[j - 1]) <= b.proven.delta for j, b in zip(joints, brackets))
    return 0 if ok else 1


def run(args) -> int:
    options.check_family(args.family)
    if args.certificate is not None:
        from ..validation import check_output_file

        check_output_file(args.certificate, "--certificate")
    gs = load_gains(args.gains, args.controller)
    if gs.controller not in options.controllers(lyapunov=True):
        raise InputError(f"{gs.source}: no Lyapunov analysis for {gs.controller} (brackets exist for dic and 3sta)")
    joints = parse_joints(args.joints, gs.n_joints)
    options.check_robot_record(args, gs.robot, gs.source)
    model = options.robot_model(args, gs)
    asked = _deltas(args, gs, model)
    robot = options.named_robot(args, gs.n_joints, model)
    deltas = None if asked is None else asked.values
    from ..lyapunov.bracket import bracket_gains

    say = stage_printer("exo-verify bracket", timed=True)
    say(f"{len(joints)} joint(s), controller {gs.controller}, family {args.family}")
    brackets = bracket_gains(gs, joints, args.family,
                             progress=lambda done, total: say(f"{done} of {total} bracket end(s) found"),
                             asked=None if deltas is None else [float(deltas[j - 1]) for j in joints])
    status = _status(brackets, joints, deltas)
    if args.certificate:
        from ..lyapunov.bracket_certificate import write_bracket_certificate

        write_bracket_certificate(args.certificate, gs.controller,
                                  [(j, gs.joint(j - 1), b) for j, b in zip(joints, brackets)], args.robot)
        say(f"brackets of joint(s) {', '.join(map(str, joints))} written to {args.certificate}")
    if args.json:
        out = {"format": "exo-verify-bracket/1", "controller": gs.controller, "gains_file": gs.source,
               "family": args.family, "exit_status": status,
               "joints": [options.with_name({"joint": j, "gains": gs.joint(j - 1), "bracket": b.to_json(),
                                             "delta_asked": None if deltas is None else float(deltas[j - 1]),
                                             "place": None if deltas is None else b.place(float(deltas[j - 1]))},
                                            robot)
                          for j, b in zip(joints, brackets)]}
        if asked is not None and asked.estimated_on is not None:
            out["delta_source"], out["delta_estimated_on"] = asked.basis, asked.estimated_on
        print(json.dumps(out, indent=2))
    else:
        _print_table(gs, joints, brackets, deltas, asked, robot)
    return status

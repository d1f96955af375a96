"""``exo-verify check OUT.json``: check a certificate file.

A per-joint certificate (format 1) is checked by replaying the proof it records: every leaf box of
its bisection tree, with the independent checker (:mod:`exo_verify.lyapunov.independent`: its own
transcription of the error systems, V-dot derived in SymPy, exact rational bounds).  No recorded
number is trusted and no search is done.  A robot-level certificate (format 2) is re-proven with
the robot-level prover (which shares the prover's code; see the README), after its robot file was
found to have the recorded sha256; every premise is printed, and every claim (level, region, rates,
T) is re-derived from the premises and compared with the recorded one (docs/robot_level.md, section 7).
A per-joint certificate's robot record (:mod:`exo_verify.robot_identity`) must name ``--robot`` (the
shipped robot without it) unless ``--accept-other-robot``; one without the record is read with a note.
While a per-joint certificate is replayed, progress goes to stderr (``--no-progress``: none) as timed
lines: the recorded leaf boxes replayed of the total its trees name, per joint and over the file
(:func:`exo_verify.lyapunov.checker.replays`); unusable input is refused before the first of them.

Exit status: 0 every joint proven (and, for a robot certificate, every claim accepted); 1 some joint
not proven (the joint, the problem and the recorded box where it fails are named) or a robot claim
beyond what its premises give (the claim and both values are named); 2 unreadable or malformed
file, a family label that does not match the terms, Delta or gains outside the supported range, a
missing premise, an unknown scenario, a robot file whose sha256 is not the recorded one, a per-joint
certificate of another robot than ``--robot``.
"""

from __future__ import annotations

from ..errors import InputError
from . import options


def add_arguments(parser) -> None:
    parser.add_argument("certificate", metavar="OUT.json", help="certificate file written by --certificate")
    options.add_proof_budget(parser)
    options.add_robot(parser)
    options.add_accept_other_robot(parser)
    options.add_progress(parser)


def _exact(x) -> str:
    """A float as Python's shortest round-trip repr (the exact binary value reads back from it)."""
    return repr(float(x))


def run(args) -> int:
    from ..lyapunov import check
    from ..lyapunov.certificate import read_certificate_parts
    from ..lyapunov.checker import check_brackets, family_label, replays, validate_brackets, validate_entries
    from ..lyapunov.robot.certificate import load_format2
    from ..progress import CountedStages, stage_printer
    from ..validation import refuse_special_file

    refuse_special_file(args.certificate, "certificate file")   # a FIFO would block the read below
    robot = load_format2(args.certificate)
    if robot is not None:
        given = [o for o, v in (("--robot", args.robot), ("--accept-other-robot", args.accept_other_robot)) if v]
        if given:
            raise InputError(f"{', '.join(given)}: only for a per-joint certificate; a robot certificate names "
                             f"its robot file itself (robot.robot_file)")
        return _check_robot(args, robot, options.proof_budget(args))
    entries, brackets, recorded = read_certificate_parts(args.certificate)
    options.check_robot_record(args, recorded, f"certificate {args.certificate}")
    validate_entries(entries)
    named = _named_robot(args, recorded, [int(e["joint"]) for e in entries] + [int(b["joint"]) for b in brackets])
    try:
        validate_brackets(brackets)   # unusable input is refused before any progress line: exit 2 is one line
    except InputError as exc:
        raise InputError(f"certificate {args.certificate}: {exc}") from None
    progress = None
    if not args.no_progress:
        say = stage_printer("exo-verify check", timed=True)
        work = replays(entries, brackets)
        say(f"{len(entries)} joint(s)" + (f", {len(brackets)} bracket(s)" if brackets else "") +
            f": {sum(work.values())} recorded boxes to replay")
        progress = CountedStages(say, work, "boxes replayed")
    results = check(entries, progress)
    try:
        checked = check_brackets(brackets, [item.entry for item in results if item.ok], progress)
    except InputError as exc:
        raise InputError(f"certificate {args.certificate}: {exc}") from None
    status = 0
    if named is not None:
        print(named.joints_line())
    for item in results:
        ent, res = item.entry, item.result
        g = ent["gains"]
        head = (f"{_joint(ent['joint'], named)}: {ent['controller']} k1={_exact(g['k1'])} k2={_exact(g['k2'])} "
                f"k3={_exact(g['k3'])} delta={_exact(ent['delta'])} family={family_label(ent)} "
                f"({len(ent['terms'])} terms, {len(ent['coefficients'])} exact coefficients)")
        if item.ok:
            print(f"{head}: PROVEN by the replay of {res.n_leaves} recorded boxes: V >= {float(res.v_min):.6g}, "
                  f"worst V-dot <= {float(res.vdot_max):.6g} (exact rational bounds)")
            continue
        status = 1
        print(f"{head}: NOT PROVEN: {item.problem}")
    status = max(status, _print_brackets(checked, named))
    n_ok = sum(1 for item in results if item.ok)
    print(f"{n_ok} of {len(results)} joint(s) proven" +
          (f", {sum(c.ok for c in checked)} of {len(checked)} bracket(s) confirmed" if checked else "") +
          f"; the verdict rests on the independent replay of the recorded proof trees of {args.certificate} "
          f"(V-dot re-derived in SymPy, exact rational bounds)" +
          (" and of the witnesses (the checker's own integrator)" if checked else "") + ", not on its recorded numbers")
    return status


def _end(x) -> str:
    return "none" if x is None else _exact(x)


def _named_robot(args, recorded, listed):
    """The robot whose joint names label the output: the robot in use (``--robot``, else the shipped
    one) when the certificate records a robot or ``--robot`` is given, and the 1-based joints
    ``listed`` are joints of it; None otherwise.  An old certificate without the record, checked
    without ``--robot``, and one that lists joint 1 alone of a robot of several joints (it may come
    from a one-joint gains file, which stands for every joint) keep joint numbers only."""
    if recorded is None and args.robot is None:
        return None
    robot = options.named_robot(args, None)
    if not listed or not all(1 <= j <= robot.n for j in listed) or (set(listed) == {1} and robot.n > 1):
        return None
    return robot


def _joint(j, robot) -> str:
    """``joint 3 (elbow_joint)`` with the robot's name of 1-based joint ``j``, ``joint 3`` without a robot."""
    return f"joint {j}" if robot is None else f"joint {j} ({robot.joint_names[int(j) - 1]})"


def _print_brackets(checked, named=None) -> int:
    status = 0
    for c in checked:
        b = c.bracket
        head = (f"bracket of {_joint(b['joint'], named)}: proven {_end(b['proven'])}, refuted {_end(b['refuted'])} "
                f"({b['refuted_by'] or 'no refutation'})")
        if c.ok:
            parts = []
            if c.proven is not None:
                parts.append(f"proven end replayed on {c.proven.n_leaves} boxes")
            if b["refuted_by"] == "necessary condition":
                parts.append("refuted end is k3 (exact)")
            elif c.witness_text:
                parts.append(f"witness replayed: {c.witness_text}")
            print(f"{head}: CONFIRMED ({'; '.join(parts) or 'nothing to replay'})")
        else:
            status = 1
            print(f"{head}: NOT CONFIRMED: {'; '.join(c.problems)}")
    return status


def _check_robot(args, obj, budget) -> int:
    from ..lyapunov.robot.certificate import check_robot, read_robot_certificate
    from ..lyapunov.robot.premises import check_robot_files, premise_lines, proof_premise_lines
    from ..progress import stage_printer

    joints, robot = read_robot_certificate(obj, args.certificate)
    prem = robot["premises"]
    try:
        named = check_robot_files(prem)
    except InputError as exc:
        raise InputError(f"certificate {args.certificate}: {exc}") from None
    print(named.joints_line())
    for line in premise_lines(prem, joints[0]["controller"], int(robot["degree"])) + proof_premise_lines(joints, robot):
        print(line)
    res = check_robot(joints, robot, budget, stage_printer("exo-verify check", args.no_progress, timed=True))
    if not res["joints"]:
        print("NOT PROVEN before any joint proof:")
    for j in res["joints"]:
        print(f"{_joint(j['joint'], named if int(j['joint']) <= named.n else None)}: "
              f"{'PROVEN' if j['proven'] else 'NOT PROVEN'} ({j['n_boxes']} boxes): {j['reason']}")
    shown = [cl.text() for cl in res["claims"]]
    for line in shown:
        print(line)
    for prob in res["problems"]:
        if prob not in shown:
            print(f"  problem: {prob}")
    verdict = "PROVEN" if res["proven"] else "NOT PROVEN"
    count = {k: sum(cl.status == k for cl in res["claims"]) for k in ("confirmed", "conservative", "rejected")}
    print(f"robot certificate ({prem['scenario']}, eq. 31 {'on' if prem['disturbance'] else 'off'}, compensation "
          f"{'on' if prem['compensation'] else 'off'}, uncertainty scale {prem['uncertainty_scale']:g}, level "
          f"{float(robot['level']):.4g}): {verdict}; of {len(res['claims'])} claim(s) re-derived, {count['confirmed']} "
          f"confirmed, {count['conservative']} accepted as conservative (re-derived values above), {count['rejected']} "
          f"rejected; "
          f"the verdict rests on the re-proof of every joint, the exact small-gain check, the model bounds "
          f"re-derived on the region and the claims re-derived from the premises, not on the recorded results")
    return 0 if res["proven"] else 1

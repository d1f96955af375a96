"""``exo-verify check OUT.json``: check a certificate file.

A per-joint certificate (format 1) is checked by replaying the proof it records: every leaf box of
its bisection tree, with the independent checker (:mod:`exo_verify.lyapunov.independent`: its own
transcription of the error systems, V-dot derived in SymPy, exact rational bounds).  No recorded
number is trusted and no search is done.  A robot-level certificate (format 2) is re-proven with
the robot-level prover (which shares the prover's code; see the README).

Exit status: 0 every joint proven; 1 some joint not proven (the joint, the problem and the recorded
box where it fails are named); 2 unreadable or malformed file, a family label that does not match
the terms, Delta or gains outside the supported range.
"""

from __future__ import annotations

from . import options


def add_arguments(parser) -> None:
    parser.add_argument("certificate", metavar="OUT.json", help="certificate file written by --certificate")
    options.add_proof_budget(parser)


def _exact(x) -> str:
    """A float as Python's shortest round-trip repr (the exact binary value reads back from it)."""
    return repr(float(x))


def run(args) -> int:
    from ..lyapunov import check
    from ..lyapunov.certificate import read_certificate_full
    from ..lyapunov.checker import check_brackets, family_label, validate_entries
    from ..lyapunov.robot.certificate import load_format2
    from ..validation import refuse_special_file

    refuse_special_file(args.certificate, "certificate file")   # a FIFO would block the read below
    robot = load_format2(args.certificate)
    if robot is not None:
        return _check_robot(args, robot, options.proof_budget(args))
    entries, brackets = read_certificate_full(args.certificate)
    validate_entries(entries)
    results = check(entries)
    checked = check_brackets(brackets, [item.entry for item in results if item.ok])
    status = 0
    for item in results:
        ent, res = item.entry, item.result
        g = ent["gains"]
        head = (f"joint {ent['joint']}: {ent['controller']} k1={_exact(g['k1'])} k2={_exact(g['k2'])} "
                f"k3={_exact(g['k3'])} delta={_exact(ent['delta'])} family={family_label(ent)} "
                f"({len(ent['terms'])} terms, {len(ent['coefficients'])} exact coefficients)")
        if item.ok:
            print(f"{head}: PROVEN by the replay of {res.n_leaves} recorded boxes: V >= {float(res.v_min):.6g}, "
                  f"worst V-dot <= {float(res.vdot_max):.6g} (exact rational bounds)")
            continue
        status = 1
        print(f"{head}: NOT PROVEN: {item.problem}")
    status = max(status, _print_brackets(checked))
    n_ok = sum(1 for item in results if item.ok)
    print(f"{n_ok} of {len(results)} joint(s) proven" +
          (f", {sum(c.ok for c in checked)} of {len(checked)} bracket(s) confirmed" if checked else "") +
          f"; the verdict rests on the independent replay of the recorded proof trees of {args.certificate} "
          f"(V-dot re-derived in SymPy, exact rational bounds)" +
          (" and of the witnesses (the checker's own integrator)" if checked else "") + ", not on its recorded numbers")
    return status


def _end(x) -> str:
    return "none" if x is None else _exact(x)


def _print_brackets(checked) -> int:
    status = 0
    for c in checked:
        b = c.bracket
        head = (f"bracket of joint {b['joint']}: proven {_end(b['proven'])}, refuted {_end(b['refuted'])} "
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

    joints, robot = read_robot_certificate(obj, args.certificate)
    res = check_robot(joints, robot, budget)
    if not res["joints"]:
        print("NOT PROVEN before any joint proof:")
    for j in res["joints"]:
        print(f"joint {j['joint']}: {'PROVEN' if j['proven'] else 'NOT PROVEN'} ({j['n_boxes']} boxes): {j['reason']}")
    for prob in res["problems"]:
        print(f"  problem: {prob}")
    verdict = "PROVEN" if res["proven"] else "NOT PROVEN"
    print(f"robot certificate ({robot['scenario']}, uncertainty scale {robot['uncertainty_scale']:g}, level "
          f"{float(robot['level']):.4g}): {verdict}; the verdict rests on the re-proof of every joint, the exact "
          f"small-gain check and the model bounds re-derived on the region, not on the recorded results")
    return 0 if res["proven"] else 1


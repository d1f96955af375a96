"""``exo-verify check OUT.json``: re-verify a certificate file.

The file's recorded proof fields are not trusted: :func:`exo_verify.lyapunov.check` re-derives
every joint's V and V-dot from the listed terms and the controller's law and re-runs the
interval proof on the exact coefficients of the file (the prover's code, not the LP search's).

Exit status: 0 every joint proven; 1 some joint not proven (the joint and a box where the
proof fails are named), or a recorded margin that the re-run does not reproduce;
2 unreadable or malformed file.
"""

from __future__ import annotations

from . import options


def add_arguments(parser) -> None:
    parser.add_argument("certificate", metavar="OUT.json", help="certificate file written by --certificate")
    options.add_proof_budget(parser)


def _box(box, coords) -> str:
    return ", ".join(f"{n} in [{lo:.6g}, {hi:.6g}]" for n, (lo, hi) in zip(coords, box))


def run(args) -> int:
    from ..lyapunov import check, read_certificate
    from ..lyapunov.terms import COORDINATES

    budget = options.proof_budget(args)
    from ..lyapunov.robot.certificate import load_format2

    robot = load_format2(args.certificate)
    if robot is not None:
        return _check_robot(args, robot, budget)
    results = check(read_certificate(args.certificate), budget)
    status = 0
    for item in results:
        ent, res = item.entry, item.result
        g = ent["gains"]
        head = (f"joint {ent['joint']}: {ent['controller']} k1={g['k1']:g} k2={g['k2']:g} k3={g['k3']:g} "
                f"delta={ent['delta']:g} family={ent['family']} ({len(ent['terms'])} terms)")
        if item.ok:
            print(f"{head}: PROVEN, margin {res.margin:.6g} (V >= {res.v_min:.6g}, worst V-dot <= "
                  f"{res.vdot_max:.6g}), {res.n_boxes} boxes, {res.seconds:.2f} s")
            continue
        status = 1
        print(f"{head}: NOT PROVEN: {item.problem}: {res.reason}")
        if res.failing_box is not None:
            print(f"  joint {ent['joint']}: proof fails on the box {_box(res.failing_box, COORDINATES[ent['controller']])}")
    n_ok = sum(1 for item in results if item.ok)
    print(f"{n_ok} of {len(results)} joint(s) proven; the verdict rests on the interval re-proof "
          f"of the exact coefficients in {args.certificate}, not on its recorded proof fields")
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


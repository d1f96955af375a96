"""The cross-check table: our model against independent implementations, robot by robot.

For each robot: the largest relative error max|ours - ref| / max|ref| (per state, then the worst
state) of M, C, G, inverse and forward dynamics, and the number of random states.  References:
Pinocchio (crba, computeCoriolisMatrix, computeGeneralizedGravity, rnea, aba) on the tests' own
translation of DH / modified-DH tables, Pinocchio's URDF parser (buildModelFromUrdf) for URDF
robots, and roboticstoolbox-python's rne / inertia / gravload / accel for the PUMA 560.  The same
comparisons run in the test suite (tests/test_joint_conventions.py, test_urdf_robots.py,
test_real_dh_data.py, test_puma560.py), where each must stay below 1e-9.

Run:  python benchmarks/cross_check_robots.py [--states 1000] [--markdown]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))    # the tests' independent oracles and helpers

QUANTITIES = ("M", "C", "G", "inverse_dynamics", "forward_dynamics")


def rows(n_states: int):
    import pinocchio as pin
    import yaml
    from pinocchio_reference import PinocchioReference
    from robot_compare import compare
    from test_joint_conventions import dh_to_mdh
    from test_real_dh_data import real_data
    from urdf_robots import arm_urdf

    from exo_verify.symbolic_model import build_model
    from exo_verify.symbolic_model.robot import robot_from_dict

    asym = yaml.safe_load((ROOT / "examples" / "robots" / "asymmetric5.yaml").read_text())
    yaml_robots = {
        "exo5 (DH, shipped)": build_model(),
        "asymmetric5 (DH)": build_model(robot_from_dict(asym, "asymmetric5.yaml")),
        "asymmetric5 (modified DH twin)": build_model(robot_from_dict(dh_to_mdh(asym), "asymmetric5 mdh")),
        "real DH data (base, tool, massless, point mass, armature, friction)":
            build_model(robot_from_dict(real_data(), "real data")),
    }
    for name, model in yaml_robots.items():
        yield name, "Pinocchio (test translation)", compare(model, PinocchioReference(model.robot), n_states, seed=1,
                                                            q_range=7.0), n_states
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("ur5", "panda", "kinova", "ur10"):
            path = arm_urdf(name, Path(tmp))
            model = build_model(str(path))
            ref = PinocchioReference(model.robot, pin.buildModelFromUrdf(str(path)))
            yield f"{name} (URDF, {model.n} joints)", "Pinocchio buildModelFromUrdf", compare(model, ref, n_states,
                                                                                             seed=2), n_states
    import roboticstoolbox as rtb
    from test_puma560 import corrected_pair, puma_errors

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        puma = rtb.models.DH.Puma560()
    worst = puma_errors(*corrected_pair(puma), n_states=n_states)
    yield "PUMA 560 (DH, link 3 Izz corrected; armature, friction)", "roboticstoolbox-python", worst, n_states


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=1000)
    args = ap.parse_args(argv)
    print("| robot | reference | " + " | ".join(QUANTITIES) + " | states |")
    print("|---|---|" + "---|" * len(QUANTITIES) + "---|")
    for name, ref, worst, n in rows(args.states):
        cells = [f"{worst[q]:.1e}" if q in worst else "-" for q in QUANTITIES]
        print(f"| {name} | {ref} | " + " | ".join(cells) + f" | {n} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

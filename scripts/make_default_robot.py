"""Derive the shipped default robot file exo_verify/data/exo5.yaml from its sources.

The paper does not publish the exoskeleton's DH table or inertial parameters (it points to
its references [23, 24]).  This script builds a plausible, fully documented substitute:

* Human segments: an adult of height H = 1.75 m and body mass BM = 75 kg.
  - segment masses, COM locations (fraction of segment length from the proximal joint) and
    transverse radii of gyration about the COM (fraction of segment length) from
    D. A. Winter, "Biomechanics and Motor Control of Human Movement", 4th ed., Wiley 2009,
    Table 4.1 (upper arm 0.028 BM, 0.436, 0.322; forearm 0.016 BM, 0.430, 0.303;
    hand 0.006 BM, 0.506, 0.297);
  - segment lengths as fractions of height from Drillis & Contini (1966), as reproduced
    in Winter 2009, Fig. 4.1 (upper arm 0.186 H, forearm 0.146 H, hand 0.108 H).
  - longitudinal moment of inertia: ASSUMPTION, a solid cylinder of radius 0.045 m
    (upper arm), 0.040 m (forearm), 0.030 m (hand): I = m r^2 / 2.
* Exoskeleton links: ASSUMPTION (no source; plausible aluminium links of a 5-DOF
  upper-limb exoskeleton): masses 0.8, 0.8, 1.0, 0.8, 0.3 kg for links 1..5, modelled as
  uniform slender bodies (rod of the segment length, or a 0.10 m bracket for links 1, 2)
  with a cross-section of radius 0.03 m; their COM at the middle of the link.
* Kinematics: ASSUMPTION, intersecting shoulder axes (a = d = 0 between joints 1-3),
  upper arm along joint 3's axis, elbow and wrist axes parallel.  Base frame: x0 points
  down (along gravity), z0 is the shoulder flexion/extension axis (lateral), y0 = z0 x x0
  (forward).  At q = 0 the arm hangs straight down.
* Limits: the paper's Table 5 (shoulder flexion/extension -45..90 deg, abduction/adduction
  0..90, internal/external rotation -90..90, elbow flexion/extension 0..125, wrist
  flexion/extension -75..75).
* Uncertainty (eq. 2): ASSUMPTION, the paper does not state its size: +-10 % mass, +-5 %
  COM position, +-10 % inertia tensor, for every link.

Run:  python scripts/make_default_robot.py > exo_verify/data/exo5.yaml
"""

import math

import numpy as np

H, BM = 1.75, 75.0
HUMAN = {  # name: (mass fraction, length fraction of H, com fraction from proximal, rho fraction, cylinder radius)
    "upper_arm": (0.028, 0.186, 0.436, 0.322, 0.045),
    "forearm": (0.016, 0.146, 0.430, 0.303, 0.040),
    "hand": (0.006, 0.108, 0.506, 0.297, 0.030),
}
EXO_MASS = [0.8, 0.8, 1.0, 0.8, 0.3]
EXO_RADIUS = 0.03
BRACKET = 0.10
DEG = math.pi / 180


def rod_inertia(m, length, radius, axis):
    """Uniform cylinder about its COM; axis = index of the long axis."""
    trans = m * (3 * radius**2 + length**2) / 12
    inertia = np.eye(3) * trans
    inertia[axis, axis] = m * radius**2 / 2
    return inertia


def combine(parts):
    """Combine (mass, com (3,), inertia about own COM) bodies into one rigid body."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * np.asarray(p[1]) for p in parts) / m
    inertia = np.zeros((3, 3))
    for mi, ci, Ii in parts:
        r = np.asarray(ci) - c
        inertia += Ii + mi * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return m, c, inertia


def human(name, direction, axis):
    """Human segment body; direction: unit vector from the distal frame origin to the proximal joint."""
    mf, lf, cf, rf, radius = HUMAN[name]
    L, m = lf * H, mf * BM
    com = np.asarray(direction) * (1 - cf) * L
    inertia = np.eye(3) * m * (rf * L) ** 2
    inertia[axis, axis] = m * radius**2 / 2
    return L, (m, com, inertia)


def main():
    Lu, hu = human("upper_arm", [0, -1, 0], 1)   # frame 3 at the elbow, shoulder at -Lu y3
    Lf, hf = human("forearm", [-1, 0, 0], 0)     # frame 4 at the wrist, elbow at -Lf x4
    Lh, hh = human("hand", [-1, 0, 0], 0)        # frame 5 at the hand tip
    exo = [
        (EXO_MASS[0], [0, 0, -BRACKET / 2], rod_inertia(EXO_MASS[0], BRACKET, EXO_RADIUS, 2)),
        (EXO_MASS[1], [0, BRACKET / 2, 0], rod_inertia(EXO_MASS[1], BRACKET, EXO_RADIUS, 1)),
        (EXO_MASS[2], [0, -Lu / 2, 0], rod_inertia(EXO_MASS[2], Lu, EXO_RADIUS, 1)),
        (EXO_MASS[3], [-Lf / 2, 0, 0], rod_inertia(EXO_MASS[3], Lf, EXO_RADIUS, 0)),
        (EXO_MASS[4], [-Lh / 2, 0, 0], rod_inertia(EXO_MASS[4], Lh, EXO_RADIUS, 0)),
    ]
    bodies = [combine([exo[0]]), combine([exo[1]]), combine([exo[2], hu]), combine([exo[3], hf]),
              combine([exo[4], hh])]
    links = [
        ("shoulder_flexion_extension", dict(a=0.0, alpha=-math.pi / 2, d=0.0, offset=0.0), (-45, 90)),
        ("shoulder_abduction_adduction", dict(a=0.0, alpha=math.pi / 2, d=0.0, offset=math.pi / 2), (0, 90)),
        ("shoulder_internal_external_rotation", dict(a=0.0, alpha=math.pi / 2, d=Lu, offset=0.0), (-90, 90)),
        ("elbow_flexion_extension", dict(a=Lf, alpha=0.0, d=0.0, offset=math.pi / 2), (0, 125)),
        ("wrist_flexion_extension", dict(a=Lh, alpha=0.0, d=0.0, offset=0.0), (-75, 75)),
    ]
    print("# " + __doc__.strip().replace("\n", "\n# "))
    print("name: exo5-upper-limb")
    print("gravity: [9.81, 0.0, 0.0]   # base frame x0 points down")
    print("convention: dh")
    print("links:")
    for (name, dh, lim), (m, c, inertia) in zip(links, bodies):
        print(f"  - name: {name}")
        print("    dh: {" + ", ".join(f"{k}: {v:.17g}" for k, v in dh.items()) + "}")
        print(f"    mass: {m:.10g}")
        print(f"    com: [{', '.join(f'{x:.10g}' for x in c)}]")
        rows = ", ".join("[" + ", ".join(f"{x:.10g}" for x in row) + "]" for row in inertia)
        print(f"    inertia: [{rows}]")
        print(f"    limits: [{lim[0] * DEG:.17g}, {lim[1] * DEG:.17g}]   # deg {lim[0]} .. {lim[1]} (Table 5)")
        print("    uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}")


if __name__ == "__main__":
    main()

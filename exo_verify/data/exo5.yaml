# Derive the shipped default robot file exo_verify/data/exo5.yaml from its sources.
# 
# The paper does not publish the exoskeleton's DH table or inertial parameters (it points to
# its references [23, 24]).  This script builds a plausible, fully documented substitute:
# 
# * Human segments: an adult of height H = 1.75 m and body mass BM = 75 kg.
#   - segment masses, COM locations (fraction of segment length from the proximal joint) and
#     transverse radii of gyration about the COM (fraction of segment length) from
#     D. A. Winter, "Biomechanics and Motor Control of Human Movement", 4th ed., Wiley 2009,
#     Table 4.1 (upper arm 0.028 BM, 0.436, 0.322; forearm 0.016 BM, 0.430, 0.303;
#     hand 0.006 BM, 0.506, 0.297);
#   - segment lengths as fractions of height from Drillis & Contini (1966), as reproduced
#     in Winter 2009, Fig. 4.1 (upper arm 0.186 H, forearm 0.146 H, hand 0.108 H).
#   - longitudinal moment of inertia: ASSUMPTION, a solid cylinder of radius 0.045 m
#     (upper arm), 0.040 m (forearm), 0.030 m (hand): I = m r^2 / 2.
# * Exoskeleton links: ASSUMPTION (no source; plausible aluminium links of a 5-DOF
#   upper-limb exoskeleton): masses 0.8, 0.8, 1.0, 0.8, 0.3 kg for links 1..5, modelled as
#   uniform slender bodies (rod of the segment length, or a 0.10 m bracket for links 1, 2)
#   with a cross-section of radius 0.03 m; their COM at the middle of the link.
# * Kinematics: ASSUMPTION, intersecting shoulder axes (a = d = 0 between joints 1-3),
#   upper arm along joint 3's axis, elbow and wrist axes parallel.  Base frame: x0 points
#   down (along gravity), z0 is the shoulder flexion/extension axis (lateral), y0 = z0 x x0
#   (forward).  At q = 0 the arm hangs straight down.
# * Limits: the paper's Table 5 (shoulder flexion/extension -45..90 deg, abduction/adduction
#   0..90, internal/external rotation -90..90, elbow flexion/extension 0..125, wrist
#   flexion/extension -75..75).
# * Uncertainty (eq. 2): ASSUMPTION, the paper does not state its size: +-10 % mass, +-5 %
#   COM position, +-10 % inertia tensor, for every link.
# 
# Run:  python scripts/make_default_robot.py > exo_verify/data/exo5.yaml
name: exo5-upper-limb
gravity: [9.81, 0.0, 0.0]   # base frame x0 points down
convention: dh
links:
  - name: shoulder_flexion_extension
    dh: {a: 0, alpha: -1.5707963267948966, d: 0, offset: 0}
    mass: 0.8
    com: [0, 0, -0.05]
    inertia: [[0.0008466666667, 0, 0], [0, 0.0008466666667, 0], [0, 0, 0.00036]]
    limits: [-0.78539816339744828, 1.5707963267948966]   # deg -45 .. 90 (Table 5)
    uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}
  - name: shoulder_abduction_adduction
    dh: {a: 0, alpha: 1.5707963267948966, d: 0, offset: 1.5707963267948966}
    mass: 0.8
    com: [0, 0.05, 0]
    inertia: [[0.0008466666667, 0, 0], [0, 0.00036, 0], [0, 0, 0.0008466666667]]
    limits: [0, 1.5707963267948966]   # deg 0 .. 90 (Table 5)
    uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}
  - name: shoulder_internal_external_rotation
    dh: {a: 0, alpha: 1.5707963267948966, d: 0.32550000000000001, offset: 0}
    mass: 3.1
    com: [0, -0.176862, 0]
    inertia: [[0.0324173947, 0, 0], [0, 0.00257625, 0], [0, 0, 0.0324173947]]
    limits: [-1.5707963267948966, 1.5707963267948966]   # deg -90 .. 90 (Table 5)
    uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}
  - name: elbow_flexion_extension
    dh: {a: 0.2555, alpha: 0, d: 0, offset: 1.5707963267948966}
    mass: 2
    com: [-0.138481, 0, 0]
    inertia: [[0.00132, 0, 0], [0, 0.01187753318, 0], [0, 0, 0.01187753318]]
    limits: [0, 2.1816615649929121]   # deg 0 .. 125 (Table 5)
    uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}
  - name: wrist_flexion_extension
    dh: {a: 0.189, alpha: 0, d: 0, offset: 0}
    mass: 0.75
    com: [-0.0938196, 0, 0]
    inertia: [[0.0003375, 0, 0], [0, 0.002378667632, 0], [0, 0, 0.002378667632]]
    limits: [-1.3089969389957472, 1.3089969389957472]   # deg -75 .. 75 (Table 5)
    uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}

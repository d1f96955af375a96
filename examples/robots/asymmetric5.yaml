# A deliberately asymmetric 5-DOF test robot: every DH parameter nonzero, off-diagonal
# inertias, COMs off every axis. Used by the tests as a second model checked against Pinocchio.
name: asymmetric5
gravity: [0.7, -1.9, -9.6]
convention: dh
links:
  - name: joint1
    dh: {a: 0.268783, alpha: 1.378428, d: 0.272248, offset: -0.549586}
    mass: 1.250416
    com: [0.149421, -0.197894, 0.128491]
    inertia: [[0.020527805, 0.000936978, -0.000897979], [0.000936978, 0.022892238, -0.002962013], [-0.000897979, -0.002962013, 0.025714817]]
    limits: [-2.5, 2.5]
    uncertainty: {mass: 0.2, com: 0.1, inertia: 0.2}
  - name: joint2
    dh: {a: 0.226592, alpha: 2.477501, d: 0.179444, offset: 0.585324}
    mass: 2.055448
    com: [0.195584, -0.113877, -0.135915]
    inertia: [[0.039729713, -0.002043700, -0.007868478], [-0.002043700, 0.030087378, 0.002863579], [-0.007868478, 0.002863579, 0.036113413]]
    limits: [-2.5, 2.5]
    uncertainty: {mass: 0.2, com: 0.1, inertia: 0.2}
  - name: joint3
    dh: {a: 0.270229, alpha: -0.015633, d: 0.168812, offset: -0.504970}
    mass: 0.529485
    com: [-0.123039, 0.076813, -0.119757]
    inertia: [[0.030184161, 0.000008606, -0.007610676], [0.000008606, 0.019062838, -0.002613532], [-0.007610676, -0.002613532, 0.022673710]]
    limits: [-2.5, 2.5]
    uncertainty: {mass: 0.2, com: 0.1, inertia: 0.2}
  - name: joint4
    dh: {a: 0.228427, alpha: 0.698586, d: 0.258731, offset: 0.483542}
    mass: 0.728739
    com: [0.016458, 0.003109, 0.148536]
    inertia: [[0.020455112, 0.003472967, 0.000925560], [0.003472967, 0.018764801, 0.000088692], [0.000925560, 0.000088692, 0.025214803]]
    limits: [-2.5, 2.5]
    uncertainty: {mass: 0.2, com: 0.1, inertia: 0.2}
  - name: joint5
    dh: {a: 0.335718, alpha: 2.393739, d: 0.132450, offset: 0.179983}
    mass: 2.012641
    com: [0.055199, 0.070580, -0.139685]
    inertia: [[0.018029254, -0.000338084, -0.007108905], [-0.000338084, 0.018810577, 0.002081566], [-0.007108905, 0.002081566, 0.026473403]]
    limits: [-2.5, 2.5]
    uncertainty: {mass: 0.2, com: 0.1, inertia: 0.2}

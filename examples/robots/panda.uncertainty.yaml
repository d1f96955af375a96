# Side file of panda.urdf (read by exo-verify beside it): uncertainty and frozen joints.
default: {mass: 0.1, com: 0.05, inertia: 0.1}   # relative half-widths of every body (the exoskeleton's)
freeze:
  panda_finger_joint1: 0.04   # m, fingers open; panda_finger_joint2 mimics it and is frozen with it

# Side file of ur5.urdf (read by exo-verify beside it): the uncertainty set of eq. (2).
default: {mass: 0.1, com: 0.05, inertia: 0.1}   # relative half-widths of every body (the exoskeleton's)

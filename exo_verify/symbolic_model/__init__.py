"""The exoskeleton's dynamics, derived symbolically from a robot description.

    from exo_verify.symbolic_model import build_model
    model = build_model()            # the shipped 5-DOF exoskeleton
    model.M(q), model.C(q, dq), model.G(q)
    model.inverse_dynamics(q, dq, ddq), model.forward_dynamics(q, dq, tau)

The robot description is data (:mod:`.robot`); derivation (:mod:`.model`,
:mod:`.recursive`, :mod:`.lagrange`) and code generation (:mod:`.codegen`) are
functions of it.
"""

from .model import Model, build_model
from .robot import RobotDescription
from .robot_file import load_robot

__all__ = ["Model", "RobotDescription", "build_model", "load_robot"]

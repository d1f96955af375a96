"""The model: CasADi functions of a robot description.

:func:`build_model` derives, once, parametric functions of (q, dq, ddq, tau, p) from a
:class:`~.robot.RobotDescription` and binds the nominal parameters:

* inverse dynamics  tau = M(q) ddq + C(q, dq) dq + G(q)   (recursive Newton-Euler)
* M(q)              = d tau / d ddq                         (exact: tau is affine in ddq)
* G(q)              = tau(q, 0, 0)
* C(q, dq)          = 1/2 (dM/dt + J - J^T),  J = d(M dq)/dq  -- this is exactly the
  Christoffel form C_ij = sum_k Gamma_ijk dq_k, written with two directional derivatives
  instead of n^3 partial derivatives, so dM/dt - 2C is skew-symmetric
* forward dynamics  ddq = M^-1 (tau - C dq - G)             (by the LDL^T factorisation of M,
  :mod:`.linalg`; an external torque F_ext of eq. 1 enters as tau - F_ext)
* energies          T = 1/2 dq^T M dq,  P = -sum m_i gravity . p_ci

Units: rad, rad/s, rad/s^2, N m, kg, m, J.  The Lagrange form (:mod:`.lagrange`) is the
reference these functions are tested against.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Optional

import casadi as ca
import numpy as np

from . import parameters
from .lagrange import energies, lagrange_functions
from .linalg import spd_solve
from .recursive import rnea
from .robot import RobotDescription
from .robot_file import load_robot

_OPTS = {"cse": True}


def parametric_functions(robot: RobotDescription) -> SimpleNamespace:
    """casadi.Functions of the dynamics with the parameter vector ``p`` as last input."""
    n, n_p = robot.n, parameters.PER_LINK * robot.n
    q, dq, ddq, tau, p = (ca.SX.sym(s, k) for s, k in (("q", n), ("dq", n), ("ddq", n), ("tau", n), ("p", n_p)))
    zero = ca.SX.zeros(n)
    tau_id = rnea(robot, q, dq, ddq, p)
    M = ca.jacobian(tau_id, ddq)
    h = ca.substitute(tau_id, ddq, zero)         # C dq + G
    G = ca.substitute(h, dq, zero)
    J = ca.jacobian(M @ dq, q)
    C = 0.5 * (ca.jtimes(M, q, dq) + J - J.T)
    ddq_fd = spd_solve(M, tau - h)              # LDL^T: M is symmetric positive definite
    _, P = energies(robot, q, zero, p)
    T = 0.5 * ca.dot(dq, M @ dq)

    def fn(name, ins, outs, in_names, out_names):
        return ca.Function(name, ins, outs, in_names, out_names, _OPTS)

    return SimpleNamespace(
        M=fn("M", [q, p], [M], ["q", "p"], ["M"]),
        C=fn("C", [q, dq, p], [C], ["q", "dq", "p"], ["C"]),
        G=fn("G", [q, p], [G], ["q", "p"], ["G"]),
        inverse_dynamics=fn("inverse_dynamics", [q, dq, ddq, p], [tau_id], ["q", "dq", "ddq", "p"], ["tau"]),
        forward_dynamics=fn("forward_dynamics", [q, dq, tau, p], [ddq_fd], ["q", "dq", "tau", "p"], ["ddq"]),
        kinetic_energy=fn("kinetic_energy", [q, dq, p], [T], ["q", "dq", "p"], ["T"]),
        potential_energy=fn("potential_energy", [q, p], [P], ["q", "p"], ["P"]),
    )


def bind(f: ca.Function, p_value) -> ca.Function:
    """``f`` with its last input (the parameter vector) fixed to ``p_value``."""
    ins = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in() - 1)]
    outs = f.call(ins + [ca.DM(p_value)])
    return ca.Function(f.name(), ins, outs, [f.name_in(i) for i in range(f.n_in() - 1)],
                       [f.name_out(i) for i in range(f.n_out())], _OPTS)


@dataclass
class Model:
    """Dynamics of a robot description; nominal parameters bound.

    Attributes
    ----------
    robot : RobotDescription
        The loaded description (data).
    p_nominal : ndarray, shape (10 n,)
        Nominal inertial parameters (layout in :mod:`.parameters`).
    parametric : namespace of casadi.Function
        ``M(q,p)``, ``C(q,dq,p)``, ``G(q,p)``, ``inverse_dynamics(q,dq,ddq,p)``,
        ``forward_dynamics(q,dq,tau,p)``, ``kinetic_energy(q,dq,p)``, ``potential_energy(q,p)``.
    M, C, G, inverse_dynamics, forward_dynamics, kinetic_energy, potential_energy : casadi.Function
        The same with ``p = p_nominal``: inputs (q), (q, dq), (q), (q, dq, ddq), (q, dq, tau), (q, dq), (q).
    """

    robot: RobotDescription
    p_nominal: np.ndarray
    parametric: SimpleNamespace
    _reference: Optional[dict] = field(default=None, repr=False)

    def __post_init__(self):
        for name in ("M", "C", "G", "inverse_dynamics", "forward_dynamics", "kinetic_energy", "potential_energy"):
            setattr(self, name, bind(getattr(self.parametric, name), self.p_nominal))

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def reference(self) -> dict:
        """Lagrange-derived reference Functions ``M(q,p)``, ``C(q,dq,p)``, ``G(q,p)``, ``energy`` (built lazily)."""
        if self._reference is None:
            self._reference = lagrange_functions(self.robot)
        return self._reference

    def perturbed_parameters(self, u) -> np.ndarray:
        """Parameters of a true plant, u in [-1, 1]^(3 n) (see :func:`.parameters.perturbed`)."""
        return parameters.perturbed(self.robot, u)

    def sample_parameters(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` true plants drawn uniformly from the uncertainty set, shape (n, 10 n_joints)."""
        return parameters.sample(self.robot, rng, n)

    def functions(self) -> list:
        """The nominal model Functions exported by code generation, in a fixed order."""
        return [self.M, self.C, self.G, self.inverse_dynamics, self.forward_dynamics]

    def instruction_counts(self) -> dict:
        """``Function.n_instructions()`` (after common-subexpression elimination) per nominal Function."""
        return {f.name(): f.n_instructions() for f in self.functions()}


def build_model(path: Optional[str] = None) -> Model:
    """Derive the model of a robot file (``None``: the shipped 5-DOF exoskeleton).

    Raises :class:`~exo_verify.errors.InputError` for an unusable file (one line naming
    the file, the field and the problem); nothing is built in that case.
    """
    robot = path if isinstance(path, RobotDescription) else load_robot(path)
    return Model(robot, parameters.nominal(robot), parametric_functions(robot))

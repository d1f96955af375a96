"""The Lagrange derivation (the reference form of the dynamics, eq. 1).

Kinetic energy from link velocities and angular velocities, potential energy from
the COM heights:

    T(q, dq) = sum_i 1/2 m_i |v_ci|^2 + 1/2 w_i^T R_i I_i R_i^T w_i
    P(q)     = - sum_i m_i gravity . p_ci
    M(q)     = d^2 T / d dq^2
    C_ij     = sum_k Gamma_ijk dq_k,  Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)
               (Christoffel symbols of the first kind, so dM/dt - 2C is skew-symmetric)
    G(q)     = dP / dq

These expressions are large (see the project notes); they are the reference that the
recursive fast path is tested against and the source of ``exo-verify model --latex``.
"""

from __future__ import annotations

import casadi as ca

from . import parameters
from .kinematics import frames_and_axes


def _link_states(robot, q, dq, p):
    frames, axes = frames_and_axes(robot, q)
    w = ca.DM.zeros(3, 1)
    for i, (R, o) in enumerate(frames):
        w = w + axes[i] * dq[i]
        m, c, inertia = parameters.unpack(p, i)
        pc = o + R @ ca.vertcat(*c)
        inertia = ca.vertcat(*[ca.horzcat(*row) for row in inertia])
        yield m, pc, R, inertia, w


def energies(robot, q, dq, p):
    """(kinetic T [J], potential P [J]) as SX scalars."""
    g = ca.DM(robot.gravity)
    T, P = 0, 0
    for m, pc, R, inertia, w in _link_states(robot, q, dq, p):
        v = ca.jtimes(pc, q, dq)
        T = T + 0.5 * m * ca.dot(v, v) + 0.5 * ca.dot(w, R @ inertia @ R.T @ w)
        P = P - m * ca.dot(g, pc)
    for i, link in enumerate(robot.links):
        if link.armature:   # the rotors' kinetic energy, 1/2 Jm G^2 dq^2 (friction is not in T, P)
            T = T + 0.5 * link.armature * dq[i] ** 2
    return T, P


def mass_matrix(robot, q, dq, p):
    """M(q) = Hessian of T with respect to dq (SX, n x n)."""
    T, _ = energies(robot, q, dq, p)
    return ca.hessian(T, dq)[0]


def christoffel_coriolis(M, q, dq):
    """C(q, dq) from the Christoffel symbols of the first kind of M(q), entry by entry."""
    n = q.shape[0]
    dM = [ca.jacobian(M[:, j], q) for j in range(n)]  # dM[j][i, k] = dM_ij / dq_k
    rows = []
    for i in range(n):
        row = []
        for j in range(n):
            cij = 0
            for k in range(n):
                gamma = 0.5 * (dM[j][i, k] + dM[k][i, j] - dM[k][j, i])
                cij = cij + gamma * dq[k]
            row.append(cij)
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


def gravity_vector(robot, q, p):
    """G(q) = dP/dq (SX, n x 1)."""
    _, P = energies(robot, q, ca.SX.zeros(robot.n), p)
    return ca.gradient(P, q)


def lagrange_functions(robot):
    """Reference casadi.Functions ``M(q,p)``, ``C(q,dq,p)``, ``G(q,p)``, ``energy(q,dq,p)->(T,P)``."""
    n, n_p = robot.n, parameters.PER_LINK * robot.n
    q, dq, p = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("p", n_p)
    M = mass_matrix(robot, q, dq, p)
    C = christoffel_coriolis(M, q, dq)
    G = gravity_vector(robot, q, p)
    T, P = energies(robot, q, dq, p)
    opts = {"cse": True}
    return {
        "M": ca.Function("M_lagrange", [q, p], [M], ["q", "p"], ["M"], opts),
        "C": ca.Function("C_lagrange", [q, dq, p], [C], ["q", "dq", "p"], ["C"], opts),
        "G": ca.Function("G_lagrange", [q, p], [G], ["q", "p"], ["G"], opts),
        "energy": ca.Function("energy_lagrange", [q, dq, p], [T, P], ["q", "dq", "p"], ["T", "P"], opts),
    }

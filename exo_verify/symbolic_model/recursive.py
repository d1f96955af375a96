"""Recursive Newton-Euler inverse dynamics in link coordinates (the fast path).

The Lagrange form of :mod:`.lagrange` is the reference; this recursive evaluation of
the same equations gives expressions about twenty times smaller, which is what the
compiled functions and the simulation loops use.  Tests check that both agree (and
agree with Pinocchio).

Recursion (all vectors of link i in frame i; b_i = z_{i-1} in frame i, p_i = origin of
frame i relative to frame i-1 in frame i, both constant for standard DH):

    w_i  = R_i^T w_{i-1} + b_i dq_i
    dw_i = R_i^T dw_{i-1} + b_i ddq_i + (R_i^T w_{i-1}) x b_i dq_i
    a_i  = R_i^T a_{i-1} + dw_i x p_i + w_i x (w_i x p_i),      a_0 = -gravity
    F_i  = m_i (a_i + dw_i x c_i + w_i x (w_i x c_i)),  N_i = I_i dw_i + w_i x I_i w_i
    f_i  = R_{i+1} f_{i+1} + F_i
    n_i  = R_{i+1} n_{i+1} + (p_i + c_i) x F_i + p_i x (R_{i+1} f_{i+1}) + N_i
    tau_i = b_i . n_i
"""

from __future__ import annotations

import casadi as ca

from . import parameters
from .kinematics import dh_rotation, local_axis, local_offset


def rnea(robot, q, dq, ddq, p, gravity=None):
    """Joint torques tau = M(q) ddq + C(q, dq) dq + G(q), SX column (n,).

    Parameters: q, dq, ddq (n,) rad, rad/s, rad/s^2; p the parameter vector (see
    :mod:`.parameters`); gravity overrides the robot's gravity vector (m/s^2, base frame).
    """
    g = ca.DM(robot.gravity) if gravity is None else gravity
    n = robot.n
    w, dw, a = ca.DM.zeros(3, 1), ca.DM.zeros(3, 1), -g
    rots, forces, torques, offsets, coms = [], [], [], [], []
    for i, link in enumerate(robot.links):
        R = dh_rotation(q[i] + link.offset, link)
        Rt = R.T
        b, pi = local_axis(link), local_offset(link)
        w_prev = Rt @ w
        w = w_prev + b * dq[i]
        dw = Rt @ dw + b * ddq[i] + ca.cross(w_prev, b * dq[i])
        a = Rt @ a + ca.cross(dw, pi) + ca.cross(w, ca.cross(w, pi))
        m, c, I = parameters.unpack(p, i)
        c = ca.vertcat(*c)
        I = ca.vertcat(*[ca.horzcat(*row) for row in I])
        ac = a + ca.cross(dw, c) + ca.cross(w, ca.cross(w, c))
        forces.append(m * ac)
        torques.append(I @ dw + ca.cross(w, I @ w))
        rots.append(R)
        offsets.append(pi)
        coms.append(c)
    tau = [None] * n
    f_next, n_next = ca.DM.zeros(3, 1), ca.DM.zeros(3, 1)
    for i in reversed(range(n)):
        R_next = rots[i + 1] if i + 1 < n else ca.DM.eye(3)
        f_child = R_next @ f_next
        n_i = R_next @ n_next + ca.cross(offsets[i] + coms[i], forces[i]) + ca.cross(offsets[i], f_child) + torques[i]
        f_next, n_next = f_child + forces[i], n_i
        tau[i] = ca.dot(local_axis(robot.links[i]), n_i)
    return ca.vertcat(*tau)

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

General joints (:mod:`.joints`, T_i = A_i Rot(axis_i, q_i) B_i): the same recursion about the
joint point J_i (origin of the joint frame, on the axis): with p_A the offset of J_i from
origin i-1 (frame i-1) and p_B that of origin i from J_i (frame i),

    a_J  = a_{i-1} + dw_{i-1} x p_A + w_{i-1} x (w_{i-1} x p_A)
    a_i  = R_i^T a_J + dw_i x p_B + w_i x (w_i x p_B)
    n_i  = R_{i+1} n_{i+1} + (p_B + c_i) x F_i + (p_B + p_A,{i+1}) x (R_{i+1} f_{i+1}) + N_i

Drive terms (per joint, nominal, not part of the uncertain parameter vector): the reflected
motor inertia ``armature`` = Jm G^2 (kg m^2), viscous friction ``viscous`` (N m s/rad) and
Coulomb friction ``coulomb`` (N m) add ``armature ddq + viscous dq + coulomb sign(dq)`` to the
joint torque; so the armature lands on M's diagonal, friction in inverse and forward dynamics
(not in C or G).  Coulomb friction is the discontinuous ``sign`` (sign(0) = 0: at rest it
exerts no torque; no stiction model), which the interval walker encloses exactly; an asymmetric
pair (torque at dq > 0, torque at dq < 0, as in the Puma 560 data of Corke and Armstrong) is
supported too.
"""

from __future__ import annotations

import casadi as ca

from . import joints, parameters
from .kinematics import dh_rotation, local_axis, local_offset


def rnea(robot, q, dq, ddq, p, gravity=None):
    """Joint torques tau = M(q) ddq + C(q, dq) dq + G(q), SX column (n,).

    Parameters: q, dq, ddq (n,) rad, rad/s, rad/s^2; p the parameter vector (see
    :mod:`.parameters`); gravity overrides the robot's gravity vector (m/s^2, world frame).
    """
    g = ca.DM(robot.gravity) if gravity is None else gravity
    tau = _rnea_dh(robot, q, dq, ddq, p, g) if robot.is_plain_dh else _rnea_general(robot, q, dq, ddq, p, g)
    drive = [(i, link) for i, link in enumerate(robot.links)
             if link.armature or link.viscous or link.coulomb or link.coulomb_negative]
    for i, link in drive:
        tau[i] = tau[i] + link.armature * ddq[i] + link.viscous * dq[i] + coulomb_torque(link, dq[i])
    return tau


def coulomb_torque(link, dq):
    """``coulomb sign(dq)``; asymmetric (``coulomb_negative`` set): coulomb at dq > 0,
    coulomb_negative at dq < 0, 0 at rest, written with s = sign(dq) as c+ (s + s^2)/2 + c- (s^2 - s)/2."""
    s = ca.sign(dq)
    if link.coulomb_negative is None:
        return link.coulomb * s
    return link.coulomb * 0.5 * (s + s * s) + link.coulomb_negative * 0.5 * (s * s - s)


def _rnea_dh(robot, q, dq, ddq, p, g):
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
        m, c, inertia = parameters.unpack(p, i)
        c = ca.vertcat(*c)
        inertia = ca.vertcat(*[ca.horzcat(*row) for row in inertia])
        ac = a + ca.cross(dw, c) + ca.cross(w, ca.cross(w, c))
        forces.append(m * ac)
        torques.append(inertia @ dw + ca.cross(w, inertia @ w))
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


def _body(p, i: int, w, dw, a):
    m, c, inertia = parameters.unpack(p, i)
    c = ca.vertcat(*c)
    inertia = ca.vertcat(*[ca.horzcat(*row) for row in inertia])
    ac = a + ca.cross(dw, c) + ca.cross(w, ca.cross(w, c))
    return m * ac, inertia @ dw + ca.cross(w, inertia @ w), c


def _rnea_general(robot, q, dq, ddq, p, g):
    """Newton-Euler for the general joint model (see the module docstring)."""
    n, geometry = robot.n, joints.robot_geometry(robot)
    w, dw, a = ca.DM.zeros(3, 1), ca.DM.zeros(3, 1), -g
    rots, forces, torques, consts, coms = [], [], [], [], []
    for i in range(n):
        R = joints.link_rotation(geometry[i], q[i])
        Rt = R.T
        b, pB, pA = joints.link_constants(geometry[i])
        aJ = a + ca.cross(dw, pA) + ca.cross(w, ca.cross(w, pA)) if float(ca.norm_2(pA)) > 0 else a
        w_prev = Rt @ w
        w = w_prev + b * dq[i]
        dw = Rt @ dw + b * ddq[i] + ca.cross(w_prev, b * dq[i])
        a = Rt @ aJ + ca.cross(dw, pB) + ca.cross(w, ca.cross(w, pB))
        F, N, c = _body(p, i, w, dw, a)
        forces.append(F)
        torques.append(N)
        rots.append(R)
        consts.append((b, pB, pA))
        coms.append(c)
    tau = [None] * n
    f_next, n_next = ca.DM.zeros(3, 1), ca.DM.zeros(3, 1)
    for i in reversed(range(n)):
        b, pB, _ = consts[i]
        R_next, pA_next = (rots[i + 1], consts[i + 1][2]) if i + 1 < n else (ca.DM.eye(3), ca.DM.zeros(3, 1))
        f_child = R_next @ f_next
        n_i = R_next @ n_next + ca.cross(pB + coms[i], forces[i]) + ca.cross(pB + pA_next, f_child) + torques[i]
        f_next, n_next = f_child + forces[i], n_i
        tau[i] = ca.dot(b, n_i)
    return ca.vertcat(*tau)

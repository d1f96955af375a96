"""The general joint model: T_i(q) = A_i Rot(axis_i, q_i) B_i, with fixed transforms A_i, B_i.

Every supported convention is one factorization of the link transform ``T_i`` (frame i in
frame i-1) into a fixed transform ``A_i`` (from frame i-1 to the joint frame, whose origin lies
on the joint axis), a rotation by ``q_i`` about the constant unit ``axis_i`` (joint-frame
coordinates) and a fixed transform ``B_i`` (from the rotated joint frame to link frame i, which
carries the link's COM and inertia):

* standard DH ``Rz(q + offset) Tz(d) Tx(a) Rx(alpha)``:
  ``A = I``, ``axis = z``, ``B = Rz(offset) Tz(d) Tx(a) Rx(alpha)`` (Rz(q) and Rz(offset)
  commute);
* modified DH (Craig) ``Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i + offset_i) Tz(d_i)``:
  ``A = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(offset_i)``, ``axis = z``, ``B = Tz(d_i)``;
* URDF ``origin(xyz, rpy) Rot(axis, q)``: ``A = origin``, ``axis`` the joint's axis, ``B = I``
  (fixed joints are merged into the parent body when the file is read).

A robot's base frame (a fixed transform before the first joint) is folded into ``A_1``; the
tool frame (after the last joint) carries no mass and does not enter the dynamics.

Transforms here are numeric ``(R, p)`` pairs: ``R`` a 3x3 numpy array, ``p`` a (3,) array;
``x_parent = R x_child + p``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def rot_x(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rot_z(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


IDENTITY = (np.eye(3), np.zeros(3))


def compose(first, second):
    """The transform ``first * second``."""
    (R1, p1), (R2, p2) = first, second
    return R1 @ R2, p1 + R1 @ p2


def as_tuple(transform) -> tuple:
    R, p = transform
    return (tuple(tuple(float(x) for x in row) for row in np.asarray(R)), tuple(float(x) for x in p))


def as_arrays(transform):
    R, p = transform
    return np.array(R, dtype=float), np.array(p, dtype=float)


def joint_geometry(link, convention: str):
    """(A, axis, B) of a link: numeric transforms and the unit axis (see the module docstring)."""
    if convention == "dh":
        B = compose((rot_z(link.offset), np.array([0.0, 0.0, link.d])),
                    (rot_x(link.alpha), np.array([link.a, 0.0, 0.0])))
        return IDENTITY, np.array([0.0, 0.0, 1.0]), B
    if convention == "mdh":
        A = compose((rot_x(link.alpha), np.zeros(3)), (rot_z(link.offset), np.array([link.a, 0.0, 0.0])))
        return A, np.array([0.0, 0.0, 1.0]), (np.eye(3), np.array([0.0, 0.0, link.d]))
    A, axis, B = link.geometry
    return as_arrays(A), np.array(axis, dtype=float), as_arrays(B)


def robot_geometry(robot) -> list:
    """[(A_i, axis_i, B_i)] of every joint, the base frame folded into A_1."""
    out = [joint_geometry(link, robot.convention) for link in robot.links]
    if robot.base is not None:
        A, axis, B = out[0]
        out[0] = (compose(as_arrays(robot.base), A), axis, B)
    return out


def axis_rotation(axis: np.ndarray, q):
    """Rot(axis, q), 3x3 CasADi (Rodrigues; exact Rz, Ry, Rx forms for signed coordinate axes)."""
    c, s = ca.cos(q), ca.sin(q)
    for k in range(3):
        if abs(abs(axis[k]) - 1.0) == 0.0:
            s_k = s if axis[k] > 0 else -s
            if k == 0:
                rows = [[1, 0, 0], [0, c, -s_k], [0, s_k, c]]
            elif k == 1:
                rows = [[c, 0, s_k], [0, 1, 0], [-s_k, 0, c]]
            else:
                rows = [[c, -s_k, 0], [s_k, c, 0], [0, 0, 1]]
            return ca.vertcat(*[ca.horzcat(*row) for row in rows])
    K = ca.DM([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return c * ca.DM.eye(3) + s * K + (1 - c) * ca.DM(np.outer(axis, axis))


def _mat(R: np.ndarray):
    """A numeric rotation as DM, with exact zeros and ones kept (so CasADi drops those products)."""
    return ca.DM(np.where(np.abs(R) < 1e-15, 0.0, R))


def link_rotation(geometry, q):
    """^{i-1}R_i(q) = R_A Rot(axis, q) R_B, 3x3 CasADi."""
    (RA, _), axis, (RB, _) = geometry
    Rq = axis_rotation(axis, q)
    if not np.array_equal(RA, np.eye(3)):
        Rq = _mat(RA) @ Rq
    if not np.array_equal(RB, np.eye(3)):
        Rq = Rq @ _mat(RB)
    return Rq


def link_constants(geometry):
    """(b, p_B, p_A): the joint axis in frame i, the origin of frame i relative to the joint point
    in frame i, and the joint point relative to the origin of frame i-1 in frame i-1 (all DM)."""
    (_, pA), axis, (RB, pB) = geometry
    return ca.DM(RB.T @ axis), ca.DM(RB.T @ pB), ca.DM(pA)

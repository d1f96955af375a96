"""Kinematics in CasADi SX: standard DH, and the general joint model of :mod:`.joints`.

Standard DH: ``T_i = T_{i-1} Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha)`` (the original, compact
form, used for plain DH robots); every other robot: ``T_i = T_{i-1} A_i Rot(axis_i, q_i) B_i``.
Written with CasADi elementwise operations so the same code serves the symbolic
derivations (SX) and numeric checks (DM).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from . import joints
from .robot import Link


def dh_frame(ct, st, ca_, sa, a, d):
    """Standard DH link transform from cos/sin of theta (= q + offset) and of alpha, written once.

    Returns (R, p): the rotation ^{i-1}R_i as 3 rows of 3 entries and the origin of frame i in
    frame i-1 coordinates as 3 entries; the entries are whatever type the inputs are (CasADi,
    SymPy or floats), so the symbolic model and the LaTeX form share this one transform.
    """
    R = [[ct, -st * ca_, st * sa],
         [st, ct * ca_, -ct * sa],
         [0, sa, ca_]]
    return R, [a * ct, a * st, d]


def dh_rotation(theta, link: Link):
    """Rotation ^{i-1}R_i of a standard DH link, 3x3 SX."""
    R, _ = dh_frame(ca.cos(theta), ca.sin(theta), ca.cos(link.alpha), ca.sin(link.alpha), link.a, link.d)
    return ca.vertcat(*[ca.horzcat(*row) for row in R])


def dh_translation(theta, link: Link):
    """Origin of frame i in frame i-1 coordinates, 3x1."""
    _, p = dh_frame(ca.cos(theta), ca.sin(theta), ca.cos(link.alpha), ca.sin(link.alpha), link.a, link.d)
    return ca.vertcat(*p)


def local_offset(link: Link):
    """Origin of frame i relative to frame i-1, expressed in frame i: (a, d sin alpha, d cos alpha)."""
    return ca.DM([link.a, link.d * ca.sin(link.alpha), link.d * ca.cos(link.alpha)])


def local_axis(link: Link):
    """Axis z_{i-1} of joint i expressed in frame i: (0, sin alpha, cos alpha)."""
    return ca.DM([0.0, ca.sin(link.alpha), ca.cos(link.alpha)])


def forward_kinematics(robot, q):
    """Rotations R_i (3x3) and origins o_i (3x1) of every link frame in the base frame."""
    return frames_and_axes(robot, q)[0]


def frames_and_axes(robot, q):
    """(frames, axes): the link frames (R_i, o_i) in the base frame and each joint's unit axis there."""
    if robot.is_plain_dh:
        R, o = ca.DM.eye(3), ca.DM.zeros(3, 1)
        frames, axes = [], []
        for i, link in enumerate(robot.links):
            axes.append(R[:, 2] if i else ca.DM([0, 0, 1]))
            theta = q[i] + link.offset
            o = o + R @ dh_translation(theta, link)
            R = R @ dh_rotation(theta, link)
            frames.append((R, o))
        return frames, axes
    R, o = ca.DM.eye(3), ca.DM.zeros(3, 1)
    frames, axes = [], []
    for i, geometry in enumerate(joints.robot_geometry(robot)):
        (RA, pA), axis, (_, pB) = geometry
        o = o + R @ ca.DM(pA)
        axes.append(R @ ca.DM(RA @ axis))
        Ri = joints.link_rotation(geometry, q[i])
        o = o + R @ (ca.DM(RA) @ joints.axis_rotation(axis, q[i]) @ ca.DM(pB))
        R = R @ Ri
        frames.append((R, o))
    return frames, axes


def tool_frame(robot, q):
    """(R, o) of the tool frame (the last link frame times the tool transform) in the base frame."""
    R, o = forward_kinematics(robot, q)[-1]
    if robot.tool is None:
        return R, o
    Rt, pt = joints.as_arrays(robot.tool)
    return R @ ca.DM(Rt), o + R @ ca.DM(np.asarray(pt))

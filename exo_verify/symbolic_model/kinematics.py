"""Denavit-Hartenberg kinematics in CasADi SX.

Standard DH: ``T_i = T_{i-1} Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha)``.
Written with CasADi elementwise operations so the same code serves the symbolic
derivations (SX) and numeric checks (DM).
"""

from __future__ import annotations

import casadi as ca

from .robot import Link


def dh_rotation(theta, link: Link):
    """Rotation ^{i-1}R_i of a standard DH link, 3x3 SX."""
    ct, st = ca.cos(theta), ca.sin(theta)
    ca_, sa = ca.cos(link.alpha), ca.sin(link.alpha)
    return ca.vertcat(
        ca.horzcat(ct, -st * ca_, st * sa),
        ca.horzcat(st, ct * ca_, -ct * sa),
        ca.horzcat(0, sa, ca_),
    )


def dh_translation(theta, link: Link):
    """Origin of frame i in frame i-1 coordinates, 3x1."""
    return ca.vertcat(link.a * ca.cos(theta), link.a * ca.sin(theta), link.d)


def local_offset(link: Link):
    """Origin of frame i relative to frame i-1, expressed in frame i: (a, d sin alpha, d cos alpha)."""
    return ca.DM([link.a, link.d * ca.sin(link.alpha), link.d * ca.cos(link.alpha)])


def local_axis(link: Link):
    """Axis z_{i-1} of joint i expressed in frame i: (0, sin alpha, cos alpha)."""
    return ca.DM([0.0, ca.sin(link.alpha), ca.cos(link.alpha)])


def forward_kinematics(robot, q):
    """Rotations R_i (3x3) and origins o_i (3x1) of every link frame in the base frame."""
    R, o = ca.DM.eye(3), ca.DM.zeros(3, 1)
    frames = []
    for i, link in enumerate(robot.links):
        theta = q[i] + link.offset
        o = o + R @ dh_translation(theta, link)
        R = R @ dh_rotation(theta, link)
        frames.append((R, o))
    return frames

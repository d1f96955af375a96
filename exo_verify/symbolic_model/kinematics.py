"""Denavit-Hartenberg kinematics in CasADi SX.

Standard DH: ``T_i = T_{i-1} Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha)``.
Written with CasADi elementwise operations so the same code serves the symbolic
derivations (SX) and numeric checks (DM).
"""

from __future__ import annotations

import casadi as ca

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
    R, o = ca.DM.eye(3), ca.DM.zeros(3, 1)
    frames = []
    for i, link in enumerate(robot.links):
        theta = q[i] + link.offset
        o = o + R @ dh_translation(theta, link)
        R = R @ dh_rotation(theta, link)
        frames.append((R, o))
    return frames

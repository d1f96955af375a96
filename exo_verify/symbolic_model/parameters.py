"""The inertial parameter vector p and the uncertainty set of eq. (2).

Layout: 10 entries per link, links in chain order::

    p[10 i : 10 i + 10] = [m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]

(mass in kg; COM in m, link frame i; inertia about the COM in kg m^2, link-i axes).
The derivation takes p as a symbolic input, so the nominal model and every perturbed
"true" plant come from one derivation.
"""

from __future__ import annotations

import numpy as np

from .robot import RobotDescription

PER_LINK = 10
NAMES = ("m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")


def unpack(p, i: int):
    """(mass, com (3,), inertia (3x3 list of lists)) of link ``i`` from a (symbolic or numeric) p."""
    b = PER_LINK * i
    m = p[b]
    com = [p[b + 1], p[b + 2], p[b + 3]]
    ixx, ixy, ixz, iyy, iyz, izz = (p[b + k] for k in range(4, 10))
    inertia = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
    return m, com, inertia


def nominal(robot: RobotDescription) -> np.ndarray:
    """Nominal parameter vector, shape (10 n,)."""
    rows = []
    for link in robot.links:
        inertia = np.array(link.inertia)
        rows.append([link.mass, *link.com, inertia[0, 0], inertia[0, 1], inertia[0, 2], inertia[1, 1], inertia[1, 2],
                     inertia[2, 2]])
    return np.array(rows, dtype=float).ravel()


def perturbed(robot: RobotDescription, u) -> np.ndarray:
    """Parameters of a "true" plant: u in [-1, 1]^(3 n), per link (mass, com, inertia) factors.

    mass -> m (1 + r_m u_m), com -> com (1 + r_c u_c), inertia -> I (1 + r_I u_I), with
    the relative half-widths r of the link's ``uncertainty`` block.
    """
    u = np.asarray(u, dtype=float).reshape(robot.n, 3)
    if np.any(np.abs(u) > 1):
        raise ValueError("perturbation factors must lie in [-1, 1]")
    p = nominal(robot).reshape(robot.n, PER_LINK).copy()
    rel = np.column_stack([robot.uncertainty[k] for k in ("mass", "com", "inertia")])
    scale = 1.0 + rel * u
    p[:, 0] *= scale[:, 0]
    p[:, 1:4] *= scale[:, 1:2]
    p[:, 4:10] *= scale[:, 2:3]
    return p.ravel()


def sample(robot: RobotDescription, rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` true plants drawn uniformly from the uncertainty set, shape (n, 10 n_links)."""
    return np.array([perturbed(robot, rng.uniform(-1, 1, 3 * robot.n)) for _ in range(n)])

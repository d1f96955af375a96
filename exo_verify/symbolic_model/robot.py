"""The robot description: a serial chain of revolute joints read from YAML.

The description is *data* (a frozen :class:`RobotDescription`); derivation, code
generation, verification and simulation are functions of it.

File format (angles in radians, lengths in metres, masses in kg, inertias in kg m^2)::

    name: my-arm
    gravity: [0, 0, -9.81]          # gravity vector in the base frame, m/s^2
    convention: dh                  # standard Denavit-Hartenberg
    links:
      - name: upper_arm
        dh: {a: 0.0, alpha: 1.5708, d: 0.3, offset: 0.0}
        mass: 2.1
        com: [0.0, -0.18, 0.0]      # centre of mass in link frame i
        inertia: [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]   # about the COM, link-i axes
        limits: [-1.57, 1.57]       # joint range [lower, upper], rad
        uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}   # relative half-widths

Standard DH: frame i = frame i-1 * Rz(q_i + offset) * Tz(d) * Tx(a) * Rx(alpha);
joint i turns about the z axis of frame i-1; link i carries frame i.

The ``uncertainty`` block defines the set of "true" plants of eq. (2): the mass is
``m (1 + mass*u_m)``, the COM ``com (1 + com*u_c)``, the inertia tensor
``I (1 + inertia*u_I)`` with ``u_* in [-1, 1]`` (scaling the whole tensor keeps it
positive definite and physically consistent).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import InputError
from ..validation import number, read_yaml, unknown_keys

CONVENTIONS = ("dh",)
TOP_KEYS = {"name", "gravity", "convention", "links", "description", "sources", "assumptions"}
LINK_KEYS = {"name", "dh", "mass", "com", "inertia", "limits", "uncertainty", "notes"}
DH_KEYS = ("a", "alpha", "d", "offset")
UNCERTAINTY_KEYS = ("mass", "com", "inertia")


@dataclass(frozen=True)
class Link:
    """One link and the joint that drives it (SI units, radians)."""

    name: str
    a: float
    alpha: float
    d: float
    offset: float
    mass: float
    com: tuple        # (3,) m, in link frame
    inertia: tuple    # 3x3 nested tuples, kg m^2, about the COM in link axes
    limits: tuple     # (lower, upper) rad
    uncertainty: tuple  # (mass, com, inertia) relative half-widths


@dataclass(frozen=True)
class RobotDescription:
    """A validated serial robot. Use :func:`load_robot` to build one from a file."""

    name: str
    gravity: tuple
    convention: str
    links: tuple
    source: str = "<memory>"

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    @property
    def joint_names(self) -> list:
        return [link.name for link in self.links]

    @property
    def limits(self) -> np.ndarray:
        """Joint ranges, shape (n, 2), rad."""
        return np.array([link.limits for link in self.links], dtype=float)

    @property
    def uncertainty(self) -> dict:
        """Relative half-widths per link: {"mass": (n,), "com": (n,), "inertia": (n,)}."""
        arr = np.array([link.uncertainty for link in self.links], dtype=float)
        return {key: arr[:, i] for i, key in enumerate(UNCERTAINTY_KEYS)}


_num = number


def _vec(value, n: int, where: str) -> tuple:
    if not isinstance(value, (list, tuple)):
        raise InputError(f"{where}: expected a list of {n} numbers, got {value!r}")
    if len(value) != n:
        raise InputError(f"{where}: expected {n} numbers, got {len(value)}")
    return tuple(_num(v, f"{where}[{i}]") for i, v in enumerate(value))


def _inertia(value, where: str) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise InputError(f"{where}: expected a 3x3 matrix (three rows of three numbers)")
    mat = np.array([_vec(row, 3, f"{where}[{i}]") for i, row in enumerate(value)])
    if not np.allclose(mat, mat.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(mat).max())):
        raise InputError(f"{where}: inertia matrix is not symmetric")
    eig = np.linalg.eigvalsh(mat)
    if eig.min() <= 0:
        raise InputError(f"{where}: inertia matrix is not positive definite (eigenvalues {eig.round(6).tolist()})")
    # triangle inequality of principal moments: a physically realisable body
    if 2 * eig.max() > eig.sum() * (1 + 1e-9):
        raise InputError(f"{where}: principal moments {eig.round(6).tolist()} violate the triangle inequality "
                         f"(no rigid body has this inertia)")
    return tuple(tuple(float(x) for x in row) for row in mat)


def _require(mapping: dict, key: str, where: str):
    if key not in mapping:
        raise InputError(f"{where}: missing field '{key}'")
    return mapping[key]


def _parse_link(raw, i: int, where: str) -> Link:
    w = f"{where}: links[{i}]"
    if not isinstance(raw, dict):
        raise InputError(f"{w}: expected a mapping")
    unknown = unknown_keys(raw, LINK_KEYS)
    if unknown:
        raise InputError(f"{w}: unknown field(s) {', '.join(unknown)}")
    name = _require(raw, "name", w)
    if not isinstance(name, str) or not name:
        raise InputError(f"{w}.name: expected a non-empty string")
    dh = _require(raw, "dh", w)
    if not isinstance(dh, dict):
        raise InputError(f"{w}.dh: expected a mapping with a, alpha, d, offset")
    extra = unknown_keys(dh, DH_KEYS)
    if extra:
        raise InputError(f"{w}.dh: unknown field(s) {', '.join(extra)}")
    a, alpha, d, offset = (_num(_require(dh, k, f"{w}.dh"), f"{w}.dh.{k}") for k in DH_KEYS)
    mass = _num(_require(raw, "mass", w), f"{w}.mass")
    if mass <= 0:
        raise InputError(f"{w}.mass: must be positive, got {mass}")
    com = _vec(_require(raw, "com", w), 3, f"{w}.com")
    inertia = _inertia(_require(raw, "inertia", w), f"{w}.inertia")
    limits = _vec(_require(raw, "limits", w), 2, f"{w}.limits")
    if limits[0] >= limits[1]:
        raise InputError(f"{w}.limits: lower {limits[0]} must be below upper {limits[1]} (reversed?)")
    if max(abs(limits[0]), abs(limits[1])) > 2 * 3.141592653589793:
        raise InputError(f"{w}.limits: {list(limits)} exceeds one turn; angles are in radians (degrees given?)")
    unc = _require(raw, "uncertainty", w)
    if not isinstance(unc, dict):
        raise InputError(f"{w}.uncertainty: expected a mapping with mass, com, inertia")
    extra = unknown_keys(unc, UNCERTAINTY_KEYS)
    if extra:
        raise InputError(f"{w}.uncertainty: unknown field(s) {', '.join(extra)}")
    rel = tuple(_num(_require(unc, k, f"{w}.uncertainty"), f"{w}.uncertainty.{k}") for k in UNCERTAINTY_KEYS)
    for k, r in zip(UNCERTAINTY_KEYS, rel):
        if not 0 <= r < 1:
            raise InputError(f"{w}.uncertainty.{k}: relative perturbation must be in [0, 1), got {r}")
    return Link(name, a, alpha, d, offset, mass, com, inertia, limits, rel)


def robot_from_dict(data, source: str = "<memory>") -> RobotDescription:
    """Validate a parsed robot mapping (see the module docstring for the format)."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping with name, gravity, convention, links")
    unknown = unknown_keys(data, TOP_KEYS)
    if unknown:
        raise InputError(f"{source}: unknown field(s) {', '.join(unknown)}")
    name = _require(data, "name", source)
    if not isinstance(name, str) or not name:
        raise InputError(f"{source}: name: expected a non-empty string")
    gravity = _vec(_require(data, "gravity", source), 3, f"{source}: gravity")
    convention = _require(data, "convention", source)
    if convention not in CONVENTIONS:
        raise InputError(f"{source}: convention: unknown convention {convention!r} (supported: {', '.join(CONVENTIONS)})")
    links = _require(data, "links", source)
    if not isinstance(links, list) or not links:
        raise InputError(f"{source}: links: expected a non-empty list")
    parsed = tuple(_parse_link(raw, i, source) for i, raw in enumerate(links))
    names = [link.name for link in parsed]
    if len(set(names)) != len(names):
        raise InputError(f"{source}: links: link names must be unique")
    return RobotDescription(name, gravity, convention, parsed, source)


def default_robot_path() -> Path:
    """Path of the shipped default robot file (the 5-DOF exoskeleton)."""
    return Path(str(resources.files("exo_verify") / "data" / "exo5.yaml"))


def load_robot(path: Optional[str] = None) -> RobotDescription:
    """Load and validate a robot file; ``None`` loads the shipped 5-DOF exoskeleton.

    Raises
    ------
    InputError
        One line naming the file, the field and what is wrong.
    """
    p = default_robot_path() if path is None else path   # not Path(""): that is the current directory
    return robot_from_dict(read_yaml(p, "robot file"), str(p))

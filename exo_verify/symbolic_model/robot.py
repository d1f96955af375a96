"""The robot description: a serial chain of revolute joints read from YAML.

The description is *data* (a frozen :class:`RobotDescription`); derivation, code
generation, verification and simulation are functions of it.

File format (angles in radians, lengths in metres, masses in kg, inertias in kg m^2)::

    name: my-arm
    gravity: [0, 0, -9.81]          # gravity vector in the world frame, m/s^2
    base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}   # optional: DH frame 0 in the world (m, rad)
    tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}   # optional: tool frame in the last link frame
    convention: dh                  # standard Denavit-Hartenberg (or mdh: modified, Craig)
    links:
      - name: upper_arm
        dh: {a: 0.0, alpha: 1.5708, d: 0.3, offset: 0.0}
        mass: 2.1
        com: [0.0, -0.18, 0.0]      # centre of mass in link frame i
        inertia: [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]   # about the COM, link-i axes
        limits: [-1.57, 1.57]       # joint range [lower, upper], rad
        uncertainty: {mass: 0.1, com: 0.05, inertia: 0.1}   # relative half-widths
        drive: {motor_inertia: 2.0e-4, gear_ratio: 62.6}    # optional: armature = Jm G^2 (kg m^2)
        friction: {viscous: 1.5, coulomb: 0.4}             # optional, joint side: N m s/rad, N m
                                      # (asymmetric: coulomb: [0.4, -0.45], torques at dq > 0 and dq < 0)

Massless links (mass 0, inertia 0) and point masses (inertia 0) are accepted; the last link
must carry mass.  Limits up to two turns each way are accepted.  ``drive`` may instead give
``armature`` directly.  Friction torque ``viscous dq + coulomb sign(dq)`` (see :mod:`.recursive`).

Standard DH (``convention: dh``): frame i = frame i-1 * Rz(q_i + offset) * Tz(d) * Tx(a) * Rx(alpha);
joint i turns about the z axis of frame i-1; link i carries frame i.

Modified DH (``convention: mdh``, Craig): frame i = frame i-1 * Rx(alpha) * Tx(a) * Rz(q_i + offset)
* Tz(d), i.e. the ``dh`` row of link i holds Craig's (a_{i-1}, alpha_{i-1}, d_i, theta_i offset);
joint i turns about the z axis of frame i; link i carries frame i (COM and inertia in it).

A URDF file (``*.urdf``) is read by :mod:`.urdf`; :func:`.robot_file.load_robot` reads either.
Every convention is one factorization of the general joint model of :mod:`.joints`.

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
from ..validation import (
    MAX_LENGTH,
    bounded,
    check_gravity,
    check_inertia_scale,
    check_limits,
    check_mass,
    number,
    unknown_keys,
)

CONVENTIONS = ("dh", "mdh")
TOP_KEYS = {"name", "gravity", "convention", "links", "description", "sources", "assumptions", "base", "tool"}
LINK_KEYS = {"name", "dh", "mass", "com", "inertia", "limits", "uncertainty", "notes", "drive", "friction"}
DRIVE_KEYS = ("armature", "motor_inertia", "gear_ratio")
FRICTION_KEYS = ("viscous", "coulomb")
FRAME_KEYS = ("xyz", "rpy")
DH_KEYS = ("a", "alpha", "d", "offset")
UNCERTAINTY_KEYS = ("mass", "com", "inertia")
#: The paper's wording of the shipped exoskeleton's joints (figures), keyed by the joint names of
#: its file (``data/exo5.yaml``); every other robot is labelled by the names in its file.
SHIPPED_JOINT_LABELS = {
    "shoulder_flexion_extension": "shoulder flex./ext.",
    "shoulder_abduction_adduction": "shoulder abd./add.",
    "shoulder_internal_external_rotation": "shoulder int./ext. rot.",
    "elbow_flexion_extension": "elbow flex./ext.",
    "wrist_flexion_extension": "wrist flex./ext.",
}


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
    geometry: Optional[tuple] = None   # URDF joints: (A, axis, B) of .joints, transforms as (R, p) tuples
    armature: float = 0.0   # reflected motor inertia Jm G^2, kg m^2 (added to M's diagonal)
    viscous: float = 0.0    # viscous friction, N m s/rad (torque -viscous dq)
    coulomb: float = 0.0    # Coulomb friction, N m: joint torque coulomb sign(dq) is needed to overcome it
    coulomb_negative: Optional[float] = None   # asymmetric Coulomb: the (<= 0) torque at dq < 0


@dataclass(frozen=True)
class RobotDescription:
    """A validated serial robot. Use :func:`.robot_file.load_robot` to build one from a file."""

    name: str
    gravity: tuple
    convention: str
    links: tuple
    source: str = "<memory>"
    base: Optional[tuple] = None   # fixed transform (R, p) before the first joint
    tool: Optional[tuple] = None   # fixed transform (R, p) after the last joint (no mass)
    notes: tuple = ()              # statements every report should carry (e.g. a default uncertainty)
    frozen: tuple = ()             # URDF joints frozen at a value: ((name, value), ...) (see .urdf)

    @property
    def is_plain_dh(self) -> bool:
        """Standard DH without a base frame: the original (and most compact) derivation applies."""
        return self.convention == "dh" and self.base is None

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    @property
    def is_shipped(self) -> bool:
        """Read from the shipped default robot file (the paper's 5-DOF exoskeleton)."""
        return self.source != "<memory>" and Path(self.source).resolve() == default_robot_path().resolve()

    @property
    def label(self) -> str:
        """What a report calls this robot: "the shipped exoskeleton", or its name and file."""
        return "the shipped exoskeleton" if self.is_shipped else f"robot '{self.name}' ({self.source})"

    @property
    def joint_names(self) -> list:
        """The joint names of the file, in joint order: URDF joint names, YAML link names."""
        return [link.name for link in self.links]

    @property
    def joint_labels(self) -> list:
        """What figures call the joints: the paper's wording on the shipped exoskeleton
        (:data:`SHIPPED_JOINT_LABELS`), the joint names of the file on any other robot."""
        wording = SHIPPED_JOINT_LABELS if self.is_shipped else {}
        return [wording.get(name, name) for name in self.joint_names]

    def joint_title(self, j: int) -> str:
        """Title of 0-based joint ``j`` in a figure, e.g. "joint 4 (elbow flex./ext.)"."""
        return f"joint {j + 1} ({self.joint_labels[j]})"

    def joints_line(self) -> str:
        """One line for reports: the robot and its numbered joint names ("1 j1, 2 j2")."""
        names = ", ".join(f"{j + 1} {name}" for j, name in enumerate(self.joint_names))
        return f"joints of {self.label}: {names}"

    def joints_json(self) -> list:
        """The joints for JSON reports: ``[{"joint": 1, "name": ...}, ...]`` (1-based, file order)."""
        return [{"joint": j + 1, "name": name} for j, name in enumerate(self.joint_names)]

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


def _vec(value, n: int, where: str, limit=None, unit: str = "m", label: str = "") -> tuple:
    """``n`` finite numbers (at most ``limit`` in magnitude); ``label`` follows the field in messages."""
    if not isinstance(value, (list, tuple)):
        raise InputError(f"{where}{label}: expected a list of {n} numbers, got {value!r}")
    if len(value) != n:
        raise InputError(f"{where}{label}: expected {n} numbers, got {len(value)}")
    if limit is not None:
        return tuple(bounded(v, f"{where}[{i}]{label}", limit, unit) for i, v in enumerate(value))
    return tuple(_num(v, f"{where}[{i}]{label}") for i, v in enumerate(value))


def check_inertia(mat: np.ndarray, where: str, mass=None) -> None:
    """Refuse a symmetric 3x3 inertia that no rigid body has (zero, a point mass, is accepted).

    Positive definite, and the principal moments satisfy the triangle inequalities
    I_a + I_b >= I_c; the message says which one fails and by how much.  With the link's ``mass``,
    also plausible in scale (:func:`~exo_verify.validation.check_inertia_scale`).
    """
    if not np.allclose(mat, mat.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(mat).max())):
        raise InputError(f"{where}: inertia matrix is not symmetric")
    if not np.any(mat):
        return
    eig = np.linalg.eigvalsh(mat)
    with np.errstate(over="ignore"):    # moments near the float limit: the message rounds them
        _refuse_unphysical(eig, where)
        if mass:    # a nonzero inertia with mass 0 is the caller's message
            check_inertia_scale(eig, mass, where)


def _refuse_unphysical(eig: np.ndarray, where: str) -> None:
    if eig.min() <= 0:
        raise InputError(f"{where}: inertia matrix is not positive definite (eigenvalues {eig.round(6).tolist()})")
    # triangle inequality of principal moments: a physically realisable body
    if 2 * eig.max() > eig.sum() * (1 + 1e-9):
        a, b, c = eig
        raise InputError(f"{where}: principal moments {eig.round(6).tolist()} violate the triangle inequality "
                         f"I1 + I2 >= I3: {a:.6g} + {b:.6g} < {c:.6g} by {c - a - b:.3g} kg m^2 "
                         f"({(c - a - b) / c:.1%} of I3); no rigid body has this inertia (the data are not physical)")


def _inertia(value, where: str, mass: float) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise InputError(f"{where}: expected a 3x3 matrix (three rows of three numbers)")
    mat = np.array([_vec(row, 3, f"{where}[{i}]") for i, row in enumerate(value)])
    check_inertia(mat, where, mass)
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
    for k, v in (("a", a), ("d", d)):
        bounded(v, f"{w}.dh.{k} (link '{name}')", MAX_LENGTH, "m")
    mass = _num(_require(raw, "mass", w), f"{w}.mass")
    check_mass(mass, f"{w}.mass (link '{name}')")
    com = _vec(_require(raw, "com", w), 3, f"{w}.com", MAX_LENGTH, label=f" (link '{name}')")
    inertia = _inertia(_require(raw, "inertia", w), f"{w}.inertia (link '{name}')", mass)
    if mass == 0 and any(any(row) for row in inertia):
        raise InputError(f"{w}.mass: 0 with a nonzero inertia (a massless link needs inertia 0)")
    limits = _vec(_require(raw, "limits", w), 2, f"{w}.limits")
    check_limits(*limits, f"{w}.limits (link '{name}')")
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
    armature, viscous, coulomb = _drive(raw, w)
    coulomb, coulomb_negative = (coulomb, None) if not isinstance(coulomb, tuple) else coulomb
    return Link(name, a, alpha, d, offset, mass, com, inertia, limits, rel, armature=armature,
                viscous=viscous, coulomb=coulomb, coulomb_negative=coulomb_negative)


def _block(raw, key: str, keys, w: str) -> dict:
    """An optional mapping of non-negative numbers with the given keys."""
    block = raw.get(key)
    if block is None:
        return {}
    if not isinstance(block, dict):
        raise InputError(f"{w}.{key}: expected a mapping with {', '.join(keys)}")
    extra = unknown_keys(block, keys)
    if extra:
        raise InputError(f"{w}.{key}: unknown field(s) {', '.join(extra)}")
    out = {k: _num(v, f"{w}.{key}.{k}") for k, v in block.items()}
    for k, v in out.items():
        if v < 0 and k != "gear_ratio":
            raise InputError(f"{w}.{key}.{k}: must not be negative, got {v}")
    return out


def _drive(raw, w: str) -> tuple:
    """(armature, viscous, coulomb): ``drive: {armature}`` or ``drive: {motor_inertia, gear_ratio}``
    (armature = Jm G^2), ``friction: {viscous, coulomb}`` at the joint (N m s/rad, N m)."""
    drive = _block(raw, "drive", DRIVE_KEYS, w)
    if "armature" in drive and len(drive) > 1:
        raise InputError(f"{w}.drive: give either armature or motor_inertia with gear_ratio, not both")
    if "armature" in drive:
        armature = drive["armature"]
    elif drive:
        if set(drive) != {"motor_inertia", "gear_ratio"}:
            raise InputError(f"{w}.drive: motor_inertia and gear_ratio go together")
        with np.errstate(over="ignore"):
            armature = float(np.float64(drive["motor_inertia"]) * np.float64(drive["gear_ratio"]) ** 2)
        if not np.isfinite(armature):
            raise InputError(f"{w}.drive: motor_inertia * gear_ratio^2 is not a finite number")
    else:
        armature = 0.0
    raw_friction = raw.get("friction")
    coulomb = raw_friction.get("coulomb") if isinstance(raw_friction, dict) else None
    if isinstance(coulomb, (list, tuple)):   # asymmetric: [torque at dq > 0, torque at dq < 0]
        pair = _vec(coulomb, 2, f"{w}.friction.coulomb")
        if pair[0] < 0 or pair[1] > 0:
            raise InputError(f"{w}.friction.coulomb: [positive-velocity torque >= 0, negative-velocity torque <= 0] "
                             f"expected, got {list(pair)}")
        raw = {"friction": {k: v for k, v in raw_friction.items() if k != "coulomb"}}
    friction = _block(raw, "friction", FRICTION_KEYS, w)
    if isinstance(coulomb, (list, tuple)):
        return armature, friction.get("viscous", 0.0), pair
    return armature, friction.get("viscous", 0.0), friction.get("coulomb", 0.0)


def _frame(data, key: str, source: str):
    """An optional fixed transform ``{xyz: [x, y, z], rpy: [roll, pitch, yaw]}`` as (R, p) tuples."""
    block = data.get(key)
    if block is None:
        return None
    w = f"{source}: {key}"
    if not isinstance(block, dict) or unknown_keys(block, FRAME_KEYS):
        raise InputError(f"{w}: expected a mapping with xyz (m) and rpy (rad, URDF roll-pitch-yaw)")
    from .joints import as_tuple, rpy

    xyz = _vec(block.get("xyz", [0, 0, 0]), 3, f"{w}.xyz", MAX_LENGTH)
    angles = _vec(block.get("rpy", [0, 0, 0]), 3, f"{w}.rpy")
    return as_tuple((rpy(*angles), np.array(xyz)))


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
    check_gravity(gravity, f"{source}: gravity")
    convention = _require(data, "convention", source)
    if convention not in CONVENTIONS:
        raise InputError(f"{source}: convention: unknown convention {convention!r} "
                         f"(supported: {', '.join(CONVENTIONS)})")
    links = _require(data, "links", source)
    if not isinstance(links, list) or not links:
        raise InputError(f"{source}: links: expected a non-empty list")
    parsed = tuple(_parse_link(raw, i, source) for i, raw in enumerate(links))
    names = [link.name for link in parsed]
    if len(set(names)) != len(names):
        raise InputError(f"{source}: links: link names must be unique")
    if parsed[-1].mass == 0:
        raise InputError(f"{source}: links[{len(parsed) - 1}].mass: the last link is massless, so its joint "
                         f"moves nothing (M would be singular)")
    return RobotDescription(name, gravity, convention, parsed, source,
                            base=_frame(data, "base", source), tool=_frame(data, "tool", source))


def default_robot_path() -> Path:
    """Path of the shipped default robot file (the 5-DOF exoskeleton)."""
    return Path(str(resources.files("exo_verify") / "data" / "exo5.yaml"))

"""Robots from URDF files (parsed with yourdfpy; meshes are never loaded).

Supported: a serial chain of ``revolute`` and ``continuous`` joints; ``fixed`` joints are merged
into the parent body (masses added, COMs averaged, inertias moved to the common COM with the
parallel axis theorem after rotating them by the inertial origin's rpy and the fixed joints'
origins).  Joint origins (xyz, rpy) and axes (any unit direction) enter the general joint model
of :mod:`.joints` as ``A = origin``, ``B = I``; each joint's body frame is its child link's
frame.  Link parameters are expressed in that frame.

* ``<limit lower upper>`` gives the joint range; a ``continuous`` joint (or a revolute one
  without a limit tag) gets the range [-pi, pi] (every configuration of a joint without stops).
* ``<dynamics damping friction>`` gives the viscous (N m s/rad) and Coulomb (N m) friction
  of the joint (see :mod:`.recursive`).
* Refused, with one line naming the file and the element: malformed XML, floating or planar
  joints, prismatic or mimic joints that are not frozen (below), a link with two parents (a
  loop), a joint whose parent or child link is not defined, several root links, a branch with
  moving joints on two sides (not a serial chain), a non-positive-definite inertia or one
  violating the triangle inequality, a positive mass with a zero inertia tensor, negative
  masses, a joint that moves no mass at all.
* Missing mesh files do not matter (only the kinematic and inertial elements are read).

The side file ``<stem>.uncertainty.yaml`` beside the URDF gives the uncertainty set of eq. (2)
and may freeze joints at a value (a gripper's fingers): see :mod:`.urdf_side`.
Gravity is [0, 0, -9.81] m/s^2 in the root link's frame (URDF does not state it).
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..validation import (
    MAX_LENGTH,
    bounded,
    check_limits,
    check_mass,
    number,
    read_text,
)
from . import joints
from .robot import Link, RobotDescription, check_inertia
from .urdf_side import DEFAULT_UNCERTAINTY, frozen_joints, side_file, uncertainty_file, uncertainty_of

__all__ = ["DEFAULT_UNCERTAINTY", "load_urdf", "uncertainty_file"]

GRAVITY = (0.0, 0.0, -9.81)
MOVING = ("revolute", "continuous")
REFUSED = ("prismatic", "floating", "planar")
AXIS_LENGTH = (1e-6, 1e6)   # an axis of another length is a typo, not a direction
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
#: attributes read as numbers (a list of them, space-separated) wherever they appear in a link or joint
NUMERIC = ("xyz", "rpy", "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "lower", "upper", "effort",
           "velocity", "damping", "friction", "radius", "length", "size", "scale", "multiplier", "offset")


def _walk(el, tags):
    """(tag path below the link or joint, element) of ``el``'s descendants."""
    for sub in el:
        yield tags + (sub.tag,), sub
        yield from _walk(sub, tags + (sub.tag,))


def _check_elements(path: str, root) -> None:
    """Every link and joint named once, every number of theirs finite, origins, COM offsets and masses
    plausible (see :mod:`exo_verify.validation`): one line naming the element and the value."""
    seen = {}
    for el in root:
        if el.tag not in ("link", "joint"):
            continue
        name = el.get("name")
        where = f"{path}: {el.tag} '{name}'"
        if (el.tag, name) in seen:
            raise InputError(f"{where}: defined twice (a {el.tag} name must be unique)")
        seen[el.tag, name] = el
        for tags, sub in _walk(el, ()):
            for attr in NUMERIC:
                text = sub.get(attr)
                if text is None:
                    continue
                w = f"{where} {' '.join(tags + (attr,))}"
                count = 3 if attr in ("xyz", "rpy", "size") else len(text.split()) if attr == "scale" else 1
                if len(text.split()) != count or not count:
                    raise InputError(f"{w}: expected {count or 'a'} number{'s' if count != 1 else ''}, got {text!r}")
                for v in text.split():
                    number(v, w)
        origins = [el.find("origin")] if el.tag == "joint" else el.findall("inertial/origin")
        for origin in origins:
            for v in ((origin.get("xyz") or "").split() if origin is not None else ()):
                bounded(v, f"{where} {'inertial ' if el.tag == 'link' else ''}origin xyz", MAX_LENGTH, "m")
        for mass in el.findall("inertial/mass"):
            if mass.get("value") is None:
                raise InputError(f"{where} inertial mass: no value attribute")
            check_mass(number(mass.get("value"), f"{where} inertial mass"), f"{where} inertial mass")
        for inertia in el.findall("inertial/inertia"):   # urdfdom refuses a partial tensor; yourdfpy reads 0
            missing = [k for k in INERTIA_KEYS if inertia.get(k) is None]
            if missing:
                raise InputError(f"{where} inertial inertia: missing {', '.join(missing)}")


def _transform(matrix, where: str):
    """(R, p) of a 4x4 homogeneous matrix (identity for None); InputError naming ``where`` when a value
    of the origin (xyz or rpy) is not finite."""
    if matrix is None:
        return np.eye(3), np.zeros(3)
    m = np.asarray(matrix, dtype=float)
    if not np.all(np.isfinite(m)):
        raise InputError(f"{where} origin: every xyz and rpy value must be finite")
    return m[:3, :3].copy(), m[:3, 3].copy()


def _parse(path: str):
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: robot file not found")
    text = read_text(p, "robot file")
    try:
        root = ET.fromstring(text.encode("utf-8"))   # strict well-formedness check first: yourdfpy would recover
    except ET.ParseError as err:
        raise InputError(f"{path}: malformed XML: {err}") from None
    _check_elements(path, root)
    try:
        import yourdfpy
    except ImportError:
        raise InputError(f"{path}: reading URDF files needs the package yourdfpy (pip install yourdfpy)") from None
    try:
        # non-finite origins make trimesh warn while it builds their matrices; the checks below name them
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            urdf = yourdfpy.URDF.load(str(p), build_scene_graph=False, build_collision_scene_graph=False,
                                      load_meshes=False, load_collision_meshes=False)
    except Exception as err:   # yourdfpy raises assorted types on bad elements
        raise InputError(f"{path}: unusable URDF: {type(err).__name__}: {err}") from None
    return urdf.robot


class _Body:
    """Inertial parts gathered in one body frame: [(mass, com (3,), inertia about the com (3x3))]."""

    def __init__(self):
        self.parts = []

    def add(self, path, link, T):
        inertial = link.inertial
        if inertial is None or inertial.mass is None:
            return
        where = f"{path}: link '{link.name}' inertial"
        mass = number(inertial.mass, f"{where} mass")
        inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, dtype=float)
        check_mass(mass, where)
        if not np.any(inertia):
            if mass > 0:
                raise InputError(f"{where}: zero inertia tensor with mass {mass} kg (not a rigid body; "
                                 f"give the link's inertia)")
            return   # a massless placeholder link
        if mass == 0:
            raise InputError(f"{where}: a nonzero inertia tensor with zero mass")
        check_inertia(inertia, f"{where} inertia", mass)
        R, c = joints.compose(T, _transform(inertial.origin, where))
        self.parts.append((mass, c, R @ inertia @ R.T))

    def combined(self):
        """(mass, com, inertia about the com) of the whole body (zeros when massless)."""
        mass = sum(m for m, _, _ in self.parts)
        if mass == 0:
            return 0.0, np.zeros(3), np.zeros((3, 3))
        com = sum(m * c for m, c, _ in self.parts) / mass
        inertia = np.zeros((3, 3))
        for m, c, Ik in self.parts:
            d = c - com
            inertia += Ik + m * (d @ d * np.eye(3) - np.outer(d, d))
        return mass, com, 0.5 * (inertia + inertia.T)


def _tree(path, robot, frozen=None):
    frozen = frozen or {}
    links = {link.name: link for link in robot.links}
    parent_of, children = {}, {name: [] for name in links}
    for j in robot.joints:
        where = f"{path}: joint '{j.name}'"
        for role, name in (("parent", j.parent), ("child", j.child)):
            if name not in links:
                raise InputError(f"{where}: {role} link '{name}' is not defined")
        side = uncertainty_file(path).name
        if j.type in REFUSED and j.name not in frozen:
            hint = f"; freeze it in {side} (freeze: {{{j.name}: VALUE}})" if j.type == "prismatic" else ""
            raise InputError(f"{where}: {j.type} joints are not supported (only revolute, continuous and fixed){hint}")
        if j.type not in MOVING + REFUSED + ("fixed",):
            raise InputError(f"{where}: unknown joint type {j.type!r}")
        if j.mimic is not None and j.name not in frozen:
            raise InputError(f"{where}: mimic joints are not supported (joint coupled to '{j.mimic.joint}'); "
                             f"freeze it or '{j.mimic.joint}' in {side} (freeze: {{NAME: VALUE}})")
        if j.child in parent_of:
            raise InputError(f"{path}: link '{j.child}' has two parents (joints '{parent_of[j.child].name}' and "
                             f"'{j.name}'): a closed loop, not a serial chain")
        parent_of[j.child] = j
        children[j.parent].append(j)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        problem = ("no root link (every link has a parent: a loop)" if not roots
                   else "several root links: " + ", ".join(roots))
        raise InputError(f"{path}: {problem}")
    return links, children, roots[0]


def _motion(path: str, j, value: float):
    """The transform of joint ``j``'s motion at ``value`` (rotation about or translation along its axis)."""
    axis = _axis(j, f"{path}: joint '{j.name}'")
    if j.type == "prismatic":
        return np.eye(3), axis * value
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(value) * K + (1 - math.cos(value)) * (K @ K), np.zeros(3)


def load_urdf(path: str, freeze=None, freeze_where: str = "freeze") -> RobotDescription:
    """A :class:`~.robot.RobotDescription` of a serial URDF arm (see the module docstring); ``freeze``
    ({joint name: value}, named ``freeze_where`` in messages) freezes joints on top of the side file's."""
    robot = _parse(path)
    side = side_file(path)
    frozen = frozen_joints(path, side, robot, freeze, freeze_where)
    links, children, root = _tree(path, robot, frozen)
    chain = []          # [(joint, A transform, body)]
    body, T, name = _Body(), joints.IDENTITY, root
    stack = [(root, joints.IDENTITY)]
    while True:
        moving = None
        while stack:    # gather the body: the link and everything fixed to it
            name, T = stack.pop()
            body.add(path, links[name], T)
            for j in children[name]:
                origin = joints.compose(T, _transform(j.origin, f"{path}: joint '{j.name}'"))
                if j.name in frozen:
                    origin = joints.compose(origin, _motion(path, j, frozen[j.name]))
                if j.type == "fixed" or j.name in frozen:
                    stack.append((j.child, origin))
                elif moving is not None:
                    raise InputError(f"{path}: joints '{moving[0].name}' and '{j.name}' both move a branch of one "
                                     f"body: a tree, not a serial chain")
                else:
                    moving = (j, origin)
        if chain:
            chain[-1] = chain[-1][:2] + (body,)
        if moving is None:
            break
        chain.append(moving + (None,))
        body, stack = _Body(), [(moving[0].child, joints.IDENTITY)]
    if not chain:
        if frozen:
            where = freeze_where if freeze else f"{uncertainty_file(path)}: freeze"
            raise InputError(f"{where}: every moving joint of {path} is frozen "
                             f"({', '.join(frozen)}): nothing moves")
        raise InputError(f"{path}: no revolute or continuous joint: nothing moves")
    names = [j.name for j, _, _ in chain]
    uncertainty, notes = uncertainty_of(path, names, side)
    if frozen:
        notes += (f"frozen joints ({uncertainty_file(path).name}{' and ' + freeze_where if freeze else ''}): "
                  + ", ".join(f"{k} = {v:g}" for k, v in frozen.items()),)
    out = []
    for (j, A, b), rel in zip(chain, uncertainty):
        mass, com, inertia = b.combined()
        out.append(_link(path, j, A, mass, com, inertia, rel))
    if out[-1].mass == 0:
        raise InputError(f"{path}: joint '{out[-1].name}' moves no mass (its body and all after it are massless)")
    return RobotDescription(robot.name or Path(path).stem, GRAVITY, "urdf", tuple(out), path, notes=notes,
                            frozen=tuple(frozen.items()))


def _axis(j, where: str) -> np.ndarray:
    """The joint's unit axis (URDF's default x when none is given)."""
    axis = np.array([1.0, 0.0, 0.0] if j.axis is None else j.axis, dtype=float)
    top = float(np.abs(axis).max())
    if not math.isfinite(top) or top == 0:
        raise InputError(f"{where}: axis {axis.tolist()} is not a direction")
    length = top * float(np.linalg.norm(axis / top))   # scaled first: a huge axis's norm would overflow
    if not AXIS_LENGTH[0] <= length <= AXIS_LENGTH[1]:
        raise InputError(f"{where}: axis {axis.tolist()} has length {length:g}; a joint axis is a unit direction "
                         f"(lengths {AXIS_LENGTH[0]:g} to {AXIS_LENGTH[1]:g} are normalised)")
    return axis / length


def _link(path, j, A, mass, com, inertia, rel) -> Link:
    where = f"{path}: joint '{j.name}'"
    axis = _axis(j, where)
    if j.type == "continuous" or j.limit is None or j.limit.lower is None or j.limit.upper is None:
        limits = (-math.pi, math.pi)
    else:
        limits = (number(j.limit.lower, f"{where} limit lower"), number(j.limit.upper, f"{where} limit upper"))
        check_limits(*limits, f"{where} limit")
    dyn = j.dynamics
    viscous = 0.0 if dyn is None or dyn.damping is None else number(dyn.damping, f"{where} dynamics damping")
    coulomb = 0.0 if dyn is None or dyn.friction is None else number(dyn.friction, f"{where} dynamics friction")
    if viscous < 0 or coulomb < 0:
        raise InputError(f"{where}: dynamics damping and friction must not be negative")
    geometry = (joints.as_tuple(A), tuple(float(x) for x in axis), joints.as_tuple(joints.IDENTITY))
    return Link(j.name, 0.0, 0.0, 0.0, 0.0, float(mass), tuple(float(x) for x in com),
                tuple(tuple(float(x) for x in row) for row in inertia), limits, rel, geometry,
                viscous=viscous, coulomb=coulomb)

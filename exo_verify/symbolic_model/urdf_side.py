"""The side file of a URDF robot: its uncertainty set and its frozen joints.

The uncertainty set of eq. (2) comes from ``<stem>.uncertainty.yaml`` beside the URDF::

    default: {mass: 0.1, com: 0.05, inertia: 0.1}     # relative half-widths, every joint's body
    joints:                                           # optional, per joint (body) by joint name
      shoulder_pan_joint: {mass: 0.2, com: 0.1, inertia: 0.2}

Without that file (or without its ``default``) every body gets :data:`DEFAULT_UNCERTAINTY` (+-10 %
mass, +-5 % COM, +-10 % inertia) and the robot carries a note saying so (shown in ``exo-verify
model`` and reports).

**Frozen joints.** The same side file may freeze joints at a value (a gripper's fingers)::

    freeze: {panda_finger_joint1: 0.04}     # joint name: value (rad for revolute, m for prismatic)

A frozen joint is read as a fixed joint whose origin includes its motion at the value (revolute
and continuous: the rotation about its axis by the value; prismatic: the translation along its
axis), so its child body is merged into the parent like any fixed joint's.  Its ``<mimic>``
relation is dropped.  A joint that mimics a frozen joint is frozen with it, at ``multiplier *
value + offset`` (unless the file freezes it at a value of its own).  A frozen joint must exist and
move (not fixed, floating or planar), its value must be finite and within the joint's
``<limit>`` (a joint without limits: within two turns); freezing every moving joint leaves
nothing to verify.  ``load_robot(path, freeze={...})`` (``--freeze-joints NAME=VALUE,...`` on the
command line) freezes joints on top of the side file's, its values winning.  The frozen joints and
values are part of the robot: the side file's sha256
and the ``frozen`` field of the robot record of gains files and certificates
(:mod:`exo_verify.robot_identity`) name them, and the robot carries a note listing them.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..validation import MAX_LENGTH, MAX_LIMIT, number, read_yaml, unknown_keys
from .robot import UNCERTAINTY_KEYS

DEFAULT_UNCERTAINTY = (0.1, 0.05, 0.1)
#: the joint types that move along one coordinate (a value freezes them)
FREEZABLE = ("revolute", "continuous", "prismatic")
SIDE_KEYS = {"default", "joints", "freeze"}


def uncertainty_file(path) -> Path:
    """The uncertainty file read beside the URDF ``path`` when it exists (arm.urdf -> arm.uncertainty.yaml)."""
    return Path(path).parent / f"{Path(path).stem}.uncertainty.yaml"


def side_file(path: str):
    """The parsed side file beside the URDF ``path`` (a mapping), or None when there is none."""
    side = uncertainty_file(path)
    if not side.is_file():
        return None
    data = read_yaml(side, "uncertainty file")
    if not isinstance(data, dict) or unknown_keys(data, SIDE_KEYS):
        raise InputError(f"{side}: expected a mapping with 'default' and optionally 'joints' and 'freeze'")
    return data


def joint_range(path: str, j) -> tuple:
    """The range a joint's value may take: its ``<limit>``, or two turns without one."""
    where = f"{path}: joint '{j.name}'"
    if j.type == "continuous" or j.limit is None or j.limit.lower is None or j.limit.upper is None:
        return (-MAX_LIMIT, MAX_LIMIT) if j.type != "prismatic" else (-MAX_LENGTH, MAX_LENGTH)
    return number(j.limit.lower, f"{where} limit lower"), number(j.limit.upper, f"{where} limit upper")


def _requested(path: str, data, override, origin: str) -> dict:
    """{name: (value, where)} of the side file's ``freeze`` and of ``override`` (which wins)."""
    out = {}
    raw = None if data is None else data.get("freeze")
    sources = [] if raw is None else [(raw, f"{uncertainty_file(path)}: freeze", ".")]
    sources += [] if override is None else [(override, origin, ": ")]
    for mapping, where, sep in sources:
        if not isinstance(mapping, dict):
            raise InputError(f"{where}: expected a mapping from joint names to values, got {mapping!r}")
        for name, value in mapping.items():
            out[name] = (value, f"{where}{sep}{name}", where)
    return out


def frozen_joints(path: str, data, robot, override=None, origin: str = "freeze") -> dict:
    """{joint name: value} of the side file's ``freeze`` and of ``override`` ({name: value}, e.g. from
    ``--freeze-joints``, named ``origin`` in messages; it wins over the side file), in URDF order,
    mimic followers of frozen joints included (see the module docstring)."""
    requested = _requested(path, data, override, origin)
    by_name = {j.name: j for j in robot.joints}
    unknown = [(str(k), top) for k, (_, _, top) in requested.items() if k not in by_name]
    if unknown:
        raise InputError(f"{unknown[0][1]}: no joint named {', '.join(k for k, _ in unknown)} in {path}")
    given, where = {}, {}
    for name, (value, w, _) in requested.items():
        j = by_name[name]
        if j.type not in FREEZABLE:
            raise InputError(f"{w}: a {j.type} joint cannot be frozen (only revolute, continuous "
                             f"and prismatic joints move along one coordinate)")
        given[name], where[name] = number(value, w), w
    out = {}
    for j in robot.joints:   # a follower of a frozen leader, frozen with it
        if j.name in given:
            out[j.name] = (given[j.name], None, where[j.name])
        elif j.mimic is not None and j.mimic.joint in given and j.type in FREEZABLE:
            m = 1.0 if j.mimic.multiplier is None else number(j.mimic.multiplier, f"{path}: joint '{j.name}' mimic")
            o = 0.0 if j.mimic.offset is None else number(j.mimic.offset, f"{path}: joint '{j.name}' mimic")
            lead = where[j.mimic.joint]
            out[j.name] = (m * given[j.mimic.joint] + o, j.mimic.joint, lead[:lead.rindex(j.mimic.joint)] + j.name)
    for name, (value, leader, w) in out.items():
        lower, upper = joint_range(path, by_name[name])
        if not lower <= value <= upper:
            how = f" (mimics '{leader}', frozen at {given[leader]:g})" if leader else ""
            raise InputError(f"{w}: {value:g}{how} is outside the joint's range [{lower:g}, {upper:g}]")
    return {name: value for name, (value, _, _) in out.items()}


def uncertainty_of(path: str, joint_names: list, data=None):
    """Per-body relative half-widths and the notes to carry (see the module docstring); ``data``: the
    parsed side file (None: there is none)."""
    side = uncertainty_file(path)
    if data is None or data.get("default") is None:
        r = DEFAULT_UNCERTAINTY
        why = (f"no {side.name} beside {Path(path).name}" if data is None else f"no default in {side.name}")
        note = (f"uncertainty: default +-{r[0]:.0%} mass, +-{r[1]:.0%} COM, +-{r[2]:.0%} inertia on every body "
                f"({why})")
        if data is None:
            return [r] * len(joint_names), (note,)
        data = dict(data, default=dict(zip(UNCERTAINTY_KEYS, r)))
    else:
        note = None
    where = str(side)

    def block(raw, w):
        if not isinstance(raw, dict) or unknown_keys(raw, UNCERTAINTY_KEYS) or len(raw) != 3:
            raise InputError(f"{w}: expected a mapping with mass, com, inertia")
        rel = tuple(number(raw[k], f"{w}.{k}") for k in UNCERTAINTY_KEYS)
        for k, v in zip(UNCERTAINTY_KEYS, rel):
            if not 0 <= v < 1:
                raise InputError(f"{w}.{k}: relative perturbation must be in [0, 1), got {v}")
        return rel

    default = block(data.get("default"), f"{where}: default")
    per = data.get("joints") or {}
    if not isinstance(per, dict):
        raise InputError(f"{where}: joints: expected a mapping from joint names to mass, com, inertia")
    unknown = unknown_keys(per, joint_names)
    if unknown:
        raise InputError(f"{where}: joints: no moving joint named {', '.join(unknown)}")
    return ([block(per[name], f"{where}: joints.{name}") if name in per else default for name in joint_names],
            () if note is None else (note,))

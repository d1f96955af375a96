"""The robot a gains file or a per-joint certificate belongs to: its ``robot`` record.

Gains files written by ``exo-verify search`` and certificates (format 1) carry::

    robot:
      name: exo5-upper-limb          # the robot file's name field
      file: null                     # the robot file as given (null: the shipped robot)
      sha256: 7cb3...                # sha256 of the description file's bytes (the shipped file too)
      uncertainty_sha256: null       # a URDF's uncertainty file beside it (null: none, or a YAML robot)
      frozen: {panda_finger_joint1: 0.04}   # only when the robot has frozen joints (URDF side file)

This module holds the record's shape (:func:`read_record`), its text and the comparison of a
recorded robot with the robot in use (:func:`compare_records`); the record of a robot file is
computed by :func:`exo_verify.lyapunov.robot_record.robot_record` (the sha256 of the robot
certificates' premises).  A mismatch is an :class:`~exo_verify.errors.InputError` (exit 2, one
line naming both robots) unless it is accepted, and then a note says so; a file without the record
(written before it existed) is read with a note.
"""

from __future__ import annotations

from typing import Optional

from .errors import InputError

#: the fields of a ``robot`` record, every one required
RECORD_FIELDS = ("name", "file", "sha256", "uncertainty_sha256")
#: the optional field: the frozen joints, {name: value} (absent: none frozen)
FROZEN_FIELD = "frozen"
#: the option that accepts a file of another robot
ACCEPT_OPTION = "--accept-other-robot"


def _sha(x, where: str, nullable: bool = False):
    if x is None and nullable:
        return None
    if not (isinstance(x, str) and len(x) == 64 and all(ch in "0123456789abcdef" for ch in x)):
        raise InputError(f"{where}: expected a sha256 (64 lowercase hexadecimal digits)"
                         f"{' or null' if nullable else ''}, got {x!r}")
    return x


def read_record(obj, where: str) -> dict:
    """The validated ``robot`` record ``obj`` (``where``: the file and field, for messages)."""
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected a mapping with the fields {', '.join(RECORD_FIELDS)}")
    missing = [k for k in RECORD_FIELDS if k not in obj]
    extra = sorted(str(k) for k in obj if k not in RECORD_FIELDS + (FROZEN_FIELD,))
    if missing or extra:
        raise InputError(f"{where}: " + "; ".join(
            ([f"missing field(s) {', '.join(missing)}"] if missing else [])
            + ([f"unknown field(s) {', '.join(extra)}"] if extra else [])))
    if not (isinstance(obj["name"], str) and obj["name"]):
        raise InputError(f"{where}.name: expected a non-empty string, got {obj['name']!r}")
    if obj["file"] is not None and not (isinstance(obj["file"], str) and obj["file"]):
        raise InputError(f"{where}.file: expected a file name or null (the shipped robot), got {obj['file']!r}")
    out = {"name": obj["name"], "file": obj["file"], "sha256": _sha(obj["sha256"], f"{where}.sha256"),
           "uncertainty_sha256": _sha(obj["uncertainty_sha256"], f"{where}.uncertainty_sha256", nullable=True)}
    frozen = read_frozen(obj.get(FROZEN_FIELD), f"{where}.{FROZEN_FIELD}")
    return dict(out, **({FROZEN_FIELD: frozen} if frozen else {}))


def read_frozen(obj, where: str) -> dict:
    """The ``frozen`` field: {joint name: finite number} (None: no joint frozen)."""
    from .validation import number

    if obj is None:
        return {}
    if not isinstance(obj, dict) or not all(isinstance(k, str) and k for k in obj):
        raise InputError(f"{where}: expected a mapping from joint names to values, got {obj!r}")
    return {k: number(v, f"{where}.{k}") for k, v in obj.items()}


def frozen_of(record: dict) -> dict:
    """The frozen joints of a record ({} when none)."""
    return dict(record.get(FROZEN_FIELD) or {})


def describe(record: dict) -> str:
    """``'ur5' (ur5.urdf)`` or ``'exo5-upper-limb' (the shipped robot)``."""
    return f"{record['name']!r} ({'the shipped robot' if record['file'] is None else record['file']})"


def _key(record: dict) -> tuple:
    return record["sha256"], frozen_of(record), record["uncertainty_sha256"]


def same_robot(recorded: dict, current: dict) -> bool:
    """The same description bytes, frozen joints and uncertainty file (names and paths may differ)."""
    return _key(recorded) == _key(current)


def _frozen_text(record: dict) -> str:
    frozen = frozen_of(record)
    return ", ".join(f"{k} = {v:g}" for k, v in frozen.items()) if frozen else "none"


def compare_records(recorded: Optional[dict], current: dict, source: str, accept: bool = False) -> Optional[str]:
    """The note to print for the file ``source`` whose record is ``recorded`` used with the robot
    ``current``, or None (the same robot).

    Raises
    ------
    InputError
        the robots differ and ``accept`` is false: one line naming both robots and the option
        that accepts it.
    """
    if recorded is None:
        return (f"note: {source} does not say which robot it belongs to (written before the robot record); "
                f"used with robot {describe(current)}")
    if same_robot(recorded, current):
        return None
    if recorded["sha256"] != current["sha256"]:
        what = "sha256 differs"
    elif frozen_of(recorded) != frozen_of(current):
        what = f"frozen joints differ: {_frozen_text(recorded)} recorded, {_frozen_text(current)} here"
    else:
        what = "uncertainty file differs"
    if not accept:
        raise InputError(f"{source}: robot: the file belongs to robot {describe(recorded)}, not to robot "
                         f"{describe(current)} used here ({what}); pass {ACCEPT_OPTION} to use it anyway")
    return (f"note: {ACCEPT_OPTION}: {source} belongs to robot {describe(recorded)} and is used with robot "
            f"{describe(current)} ({what})")

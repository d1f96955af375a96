"""The ``robot`` record of a robot file (:mod:`exo_verify.robot_identity`), with the sha256 of the
robot certificates' premises (:func:`exo_verify.lyapunov.robot.premises.robot_digests`)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from ..errors import InputError
from ..robot_identity import compare_records


def _shipped(robot_file) -> bool:
    from ..symbolic_model.robot import default_robot_path

    return robot_file is None or Path(robot_file).resolve() == default_robot_path().resolve()


def robot_record(robot_file=None, name: Optional[str] = None, frozen: tuple = ()) -> dict:
    """The record ``{name, file, sha256, uncertainty_sha256}`` of ``robot_file`` (None: the shipped
    robot; or a loaded description), with ``frozen`` ({joint: value}) when joints are frozen; ``name``
    and ``frozen`` (the description's) when the caller has the description loaded, else it is loaded."""
    from ..symbolic_model.robot import RobotDescription
    from .robot.premises import robot_digests

    if isinstance(robot_file, RobotDescription):   # a description loaded with --freeze-joints
        robot_file, name, frozen = robot_file.source, robot_file.name, robot_file.frozen
    file = None if _shipped(robot_file) else str(robot_file)
    if name is None:   # loaded first: a missing or malformed robot file gets the robot file's messages
        from ..symbolic_model import load_robot

        robot = load_robot(file)
        name, frozen = robot.name, robot.frozen
    try:
        digests = robot_digests(file)
    except OSError as exc:
        raise InputError(f"{robot_file}: cannot read the robot file ({exc.strerror or exc})") from None
    out = {"name": name, "file": file, "sha256": digests["robot_sha256"],
           "uncertainty_sha256": digests.get("robot_uncertainty_sha256")}
    return dict(out, frozen=dict(frozen)) if frozen else out


def model_record(model) -> Optional[dict]:
    """The record of the robot of ``model`` (a :class:`~exo_verify.symbolic_model.Model`; None: the
    shipped robot), or None for a robot built in memory (no file to name)."""
    if model is None:
        return robot_record(None)
    if not Path(str(model.robot.source)).is_file():
        return None
    return robot_record(model.robot.source, model.robot.name, model.robot.frozen)


def check_record(recorded: Optional[dict], robot_file, source: str, accept: bool = False) -> Optional[str]:
    """:func:`~exo_verify.robot_identity.compare_records` of ``recorded`` with the robot file in use."""
    return compare_records(recorded, robot_record(robot_file), source, accept)

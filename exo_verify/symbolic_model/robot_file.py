"""A robot file read by its suffix: YAML (:mod:`.robot`) or URDF (:mod:`.urdf`)."""

from __future__ import annotations

from ..errors import InputError
from ..validation import read_yaml
from .robot import RobotDescription, default_robot_path, robot_from_dict
from .urdf import load_urdf


def load_robot(path=None, freeze=None, origin: str = "freeze") -> RobotDescription:
    """Load and validate a robot file; ``None`` loads the shipped 5-DOF exoskeleton (a
    :class:`~.robot.RobotDescription` is returned as it is).

    ``freeze``: {joint name: value} of a URDF robot's joints to freeze, on top of its side file's
    (:mod:`.urdf_side`); ``origin`` names it in messages (``--freeze-joints`` on the command line).

    Raises
    ------
    InputError
        One line naming the file, the field and what is wrong.
    """
    if isinstance(path, RobotDescription):
        if not freeze:
            return path
        path = path.source
    p = default_robot_path() if path is None else path   # not Path(""): that is the current directory
    if str(p).lower().endswith(".urdf"):
        return load_urdf(str(p), freeze, origin)
    if freeze:
        raise InputError(f"{origin}: freezing joints needs a URDF robot; {p} is a YAML robot file "
                         f"(leave the joint out of its links instead)")
    return robot_from_dict(read_yaml(p, "robot file"), str(p))

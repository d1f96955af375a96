"""Where the URDFs of example-robot-data are, and arm-only copies of them (test-only)."""

from __future__ import annotations

import re
from importlib import metadata
from pathlib import Path

import pytest

FILES = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
}


def robots_dir() -> Path:
    """The ``robots`` folder that the pip package example-robot-data installs (skip when absent)."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data; the test extra)")
    for f in dist.files or ():
        s = str(f)
        if s.endswith(FILES["ur5"]):
            return Path(dist.locate_file(f)).parents[2]
    pytest.skip("example-robot-data installed without its robots folder")


def arm_urdf(name: str, tmp_dir: Path) -> Path:
    """A copy of the robot's URDF: Panda's two finger joints (prismatic, one a mimic) made fixed."""
    src = robots_dir() / FILES[name]
    if name != "panda":
        return src
    text = src.read_text()
    text = re.sub(r"<mimic[^>]*/>", "", text)
    text = re.sub(r'(<joint name="panda_finger_joint\d" type=)"prismatic"', r'\1"fixed"', text)
    out = tmp_dir / "panda_arm.urdf"
    out.write_text(text)
    return out

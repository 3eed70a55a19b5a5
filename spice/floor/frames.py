"""The two facts of a ROS tf frame that SPICE reads: whose base it is, and which way it faces.

The lab's robots published `map` -> `<robot>_base_link` (report 4.3.1); other stacks
name the child frame by namespace (`polybot03/base_link`, `/polybot03/base_link`). The
bag importer (`spice.ros2`) and the live bridge (`spice.robots`) read both with these.
"""

from __future__ import annotations

import math
import re

__all__ = ["base_robot", "yaw"]

_BASE = re.compile(r"^(?P<robot>.+?)[_/]base_link$")


def base_robot(frame: str) -> str | None:
    """The robot a base frame belongs to: `polybot03_base_link`, `/polybot03/base_link` ->
    `polybot03`; None for any other frame."""
    match = _BASE.match(frame.lstrip("/"))
    return None if match is None else match["robot"]


def yaw(qx: float, qy: float, qz: float, qw: float) -> float:
    """The rotation about z of a unit quaternion, radians in (-pi, pi]."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))

"""Planned paths from `/planned_paths` (`visualization_msgs/msg/MarkerArray`) as `PlanEmitted`.

The planners published every carrier's current plan as markers for RViz
(report 4.4.4). A marker is a plan when it is an added line strip in the
`map` frame whose namespace names a known carrier; its points (moved by the
marker's own pose, as RViz draws them) are the plan's waypoints. The text
`<planner> <start step>` (as `spice export --rosbag2` writes it) names the
planner; otherwise it is the `default` label the importer passes in (from
`--strategy`). A plan is one `PlanEmitted` when it differs from the carrier's
previous one: the array is republished with unchanged plans.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

from spice.events import Waypoint
from spice.ros2.markers import Marker
from spice.ros2.tf import yaw

__all__ = ["Plan", "plans_of"]

_LINE_STRIP = 4
_ADD = 0
_TEXT = re.compile(r"^\s*(?P<planner>[A-Za-z][\w\-]*)\s+(?P<step>\d+)\s*$")

#: (carrier, planner, start step, waypoints)
Plan = tuple[str, str, int, tuple[Waypoint, ...]]


def plans_of(
    markers: list[Marker], carrier_of: Callable[[str], str | None], default: str
) -> tuple[list[Plan], bool]:
    """The plans among a MarkerArray's markers, and whether every marker in it was one."""
    out: list[Plan] = []
    every = True
    for marker in markers:
        carrier = carrier_of(marker.ns)
        frame = marker.frame_id.lstrip("/")
        if (
            carrier is None
            or marker.type != _LINE_STRIP
            or marker.action != _ADD
            or frame not in ("map", "")
        ):
            every = False
            continue
        match = _TEXT.match(marker.text)
        planner, step = (match["planner"], int(match["step"])) if match else (default, 0)
        out.append((carrier, planner, step, _waypoints(marker)))
    return out, every


def _waypoints(marker: Marker) -> tuple[Waypoint, ...]:
    px, py, _, qx, qy, qz, qw = marker.pose
    if (qx, qy, qz) == (0.0, 0.0, 0.0) and px == py == 0.0:
        return tuple(Waypoint(x=x, y=y) for x, y in marker.points)
    theta = yaw(qx, qy, qz, qw) if (qx, qy, qz, qw) != (0.0, 0.0, 0.0, 0.0) else 0.0
    c, s = math.cos(theta), math.sin(theta)
    return tuple(Waypoint(x=px + c * x - s * y, y=py + s * x + c * y) for x, y in marker.points)

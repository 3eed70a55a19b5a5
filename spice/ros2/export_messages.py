"""ROS 2 messages for a simulated run's events, as the PolyBot stack published them.

Pure builders: each takes plain values and returns a message object of
rosbags' Humble type store with the `spice_msgs` types (`spice.ros2.types`),
ready for `serialize_cdr`. Times are bag times, integer nanoseconds since the
epoch.

The simulator names its states after the report (section 3.3.1); the real
stack's state machines used the names of `docs/recordings.md`.
`CARRIER_STATE_NAMES` maps one onto the other; a name it does not know is
published as it is. Workstations use the same names in both. The coarse
`RobotState.state` follows from the state: STARTUP and ERROR are their own
codes, a carrier ready for a job is MR_READY_FOR_JOB and a workstation ready
for robots WC_READY_FOR_ROBOTS; anything else is work in progress,
MR_PROCESSING_JOB.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import pairwise
from typing import Any

import numpy as np
import numpy.typing as npt

from spice.ros2.types import typestore

__all__ = [
    "CARRIER_STATE_NAMES",
    "ROBOT_TYPES",
    "base_frame",
    "nav_path",
    "occupancy_grid",
    "path_headings",
    "path_markers",
    "robot_id",
    "stamp",
    "state_transition",
    "task_data",
    "tf_message",
]

#: The simulator's carrier states -> the PolyBot stack's `internal_state` names.
CARRIER_STATE_NAMES: dict[str, str] = {
    "STARTUP": "STARTUP",
    "READY_FOR_TASK": "READY_FOR_JOB",
    "FIND_WORKSTATION": "FIND_WORKCELL",
    "REGISTER_WORK": "REGISTER_WORK",
    "ENQUEUED": "ENQUEUED",
    "ENTER_WORKSTATION": "ENTER_WORKCELL",
    "PROCESSING": "READY_FOR_PROCESS",
    "EXIT_WORKSTATION": "EXIT_WORKCELL",
    "ERROR": "ERROR",
}

#: `spice_msgs/msg/RobotType.type` of a carrier and of each workstation type.
ROBOT_TYPES: dict[str, int] = {
    "back_cover": 0,  # WORK_CELL_BACK_COVER
    "drill": 1,  # WORK_CELL_DRILL
    "fuses": 2,  # WORK_CELL_FUSES
    "lid": 3,  # WORK_CELL_TOP
    "carrier": 5,  # CARRIER_ROBOT
}
_ANY_WORKSTATION = 4  # WORK_CELL_ANY

# RobotState codes
_READY_FOR_JOB, _PROCESSING_JOB, _READY_FOR_ROBOTS, _STARTUP, _ERROR = range(5)

_LINE_STRIP = 4  # visualization_msgs/Marker.LINE_STRIP
_ADD = 0
_NS = 1_000_000_000


def _types() -> Any:
    return typestore().types


def stamp(t_ns: int) -> Any:
    """`builtin_interfaces/msg/Time` of a bag time."""
    sec, nanosec = divmod(t_ns, _NS)
    return _types()["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


def base_frame(carrier: str) -> str:
    """The tf frame a carrier publishes its pose as: `<carrier>_base_link`."""
    return f"{carrier}_base_link"


def _header(t_ns: int, frame: str = "map") -> Any:
    return _types()["std_msgs/msg/Header"](stamp=stamp(t_ns), frame_id=frame)


def _quaternion(yaw: float) -> Any:
    half = yaw / 2.0
    return _types()["geometry_msgs/msg/Quaternion"](
        x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)
    )


def _point(x: float, y: float) -> Any:
    return _types()["geometry_msgs/msg/Point"](x=x, y=y, z=0.0)


def _pose(x: float, y: float, yaw: float) -> Any:
    return _types()["geometry_msgs/msg/Pose"](position=_point(x, y), orientation=_quaternion(yaw))


def tf_message(t_ns: int, frames: Sequence[tuple[str, float, float, float]]) -> Any:
    """A `tf2_msgs/msg/TFMessage`: `map` -> each (child frame, x, y, yaw), stamped `t_ns`."""
    t = _types()
    transforms = [
        t["geometry_msgs/msg/TransformStamped"](
            header=_header(t_ns),
            child_frame_id=child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0),
                rotation=_quaternion(yaw),
            ),
        )
        for child, x, y, yaw in frames
    ]
    return t["tf2_msgs/msg/TFMessage"](transforms=transforms)


def robot_id(agent: str, kind: str) -> Any:
    """`spice_msgs/msg/Id` of an agent; `kind` is `carrier` or a workstation type."""
    t = _types()
    code = ROBOT_TYPES.get(kind, _ANY_WORKSTATION)
    return t["spice_msgs/msg/Id"](id=agent, robot_type=t["spice_msgs/msg/RobotType"](type=code))


def _robot_state(name: str, carrier: bool) -> Any:
    internal = CARRIER_STATE_NAMES.get(name, name) if carrier else name
    if internal == "STARTUP":
        code = _STARTUP
    elif internal == "ERROR":
        code = _ERROR
    elif internal == ("READY_FOR_JOB" if carrier else "READY_FOR_ROBOT"):
        code = _READY_FOR_JOB if carrier else _READY_FOR_ROBOTS
    else:
        code = _PROCESSING_JOB
    return _types()["spice_msgs/msg/RobotState"](state=code, internal_state=internal)


def state_transition(agent: str, kind: str, old: str, new: str) -> Any:
    """`spice_msgs/msg/RobotStateTransition` of an agent from `old` to `new` (simulator names)."""
    carrier = kind == "carrier"
    return _types()["spice_msgs/msg/RobotStateTransition"](
        old_state=_robot_state(old, carrier),
        new_state=_robot_state(new, carrier),
        id=robot_id(agent, kind),
    )


def task_data(t_ns: int, task_state: str, carrier: str, task_id: int, total_time: int) -> Any:
    """`spice_msgs/msg/TaskData`; `task_id` must fit uint8 and `total_time` int32."""
    return _types()["spice_msgs/msg/TaskData"](
        task_state=task_state,
        robot_id=robot_id(carrier, "carrier"),
        task_id=task_id,
        stamp=stamp(t_ns),
        total_time=total_time,
    )


def path_markers(
    t_ns: int,
    carrier: str,
    points: Sequence[tuple[float, float]],
    color: tuple[float, float, float],
    text: str,
) -> Any:
    """`visualization_msgs/msg/MarkerArray` holding one carrier's plan as a line strip.

    The marker's namespace is the carrier and its id 0, so a display replaces
    a carrier's previous plan with its next one; `text` names the planner.
    """
    t = _types()
    marker = t["visualization_msgs/msg/Marker"](
        header=_header(t_ns),
        ns=carrier,
        id=0,
        type=_LINE_STRIP,
        action=_ADD,
        pose=_pose(0.0, 0.0, 0.0),
        scale=t["geometry_msgs/msg/Vector3"](x=0.05, y=0.0, z=0.0),
        color=t["std_msgs/msg/ColorRGBA"](r=color[0], g=color[1], b=color[2], a=1.0),
        lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        frame_locked=False,
        points=[_point(x, y) for x, y in points],
        colors=[],
        texture_resource="",
        texture=t["sensor_msgs/msg/CompressedImage"](
            header=_header(t_ns), format="", data=np.zeros(0, dtype=np.uint8)
        ),
        uv_coordinates=[],
        text=text,
        mesh_resource="",
        mesh_file=t["visualization_msgs/msg/MeshFile"](
            filename="", data=np.zeros(0, dtype=np.uint8)
        ),
        mesh_use_embedded_materials=False,
    )
    return t["visualization_msgs/msg/MarkerArray"](markers=[marker])


def path_headings(points: Sequence[tuple[float, float]], start: float = 0.0) -> list[float]:
    """The yaw of each point of a path: along the segment that leaves it.

    A point whose segment has no length (a STAP wait in place, a repeated
    point) keeps the heading before it, the first ones `start` (the carrier's
    heading when it got the plan): a robot turns when it moves, not when it
    waits. The last point has no segment of its own and keeps the heading of
    the one before it, so the path ends facing the way it arrives.
    """
    headings: list[float] = []
    heading = start
    for (x0, y0), (x1, y1) in pairwise(points):
        if x1 != x0 or y1 != y0:
            heading = math.atan2(y1 - y0, x1 - x0)
        headings.append(heading)
    if points:
        headings.append(heading)
    return headings


def nav_path(t_ns: int, points: Sequence[tuple[float, float]], start: float = 0.0) -> Any:
    """`nav_msgs/msg/Path` in `map`: one PoseStamped per point, all stamped `t_ns` (the plan's
    time), each facing along the path (`path_headings`; `start` before the first move)."""
    t = _types()
    poses = [
        t["geometry_msgs/msg/PoseStamped"](header=_header(t_ns), pose=_pose(x, y, yaw))
        for (x, y), yaw in zip(points, path_headings(points, start), strict=True)
    ]
    return t["nav_msgs/msg/Path"](header=_header(t_ns), poses=poses)


def occupancy_grid(
    t_ns: int,
    cells: npt.NDArray[np.int8],
    resolution: float,
    origin: tuple[float, float, float],
) -> Any:
    """`nav_msgs/msg/OccupancyGrid` of a map; `cells[iy, ix]`, row 0 at the origin (as ROS)."""
    t = _types()
    height, width = cells.shape
    info = t["nav_msgs/msg/MapMetaData"](
        map_load_time=stamp(t_ns),
        resolution=resolution,
        width=width,
        height=height,
        origin=_pose(*origin),
    )
    data = np.ascontiguousarray(cells, dtype=np.int8).reshape(-1)
    return t["nav_msgs/msg/OccupancyGrid"](header=_header(t_ns), info=info, data=data)

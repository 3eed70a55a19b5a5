"""Events of an imported ROS 2 recording that keep what the bag held, as it held it.

`spice import` maps a bag onto the catalog's own events (`StateChanged`,
`Pose`, `TaskCompleted`, ...) and keeps beside them what those cannot hold:
the recorded state transitions and task milestones field for field, and every
message it does not map as its CDR bytes, so nothing of a recording is lost
(`spice.ros2.importer` has the mapping).
"""

from __future__ import annotations

from typing import ClassVar

from spice.events._base import Event

__all__ = ["RawMessage", "RecordedTaskData", "RecordedTransition"]


class RawMessage(Event, frozen=True, kw_only=True):
    """A recorded message kept as it was: its topic, type and CDR bytes.

    `reason` says why it was not mapped: `unmapped` (a topic SPICE has no event
    for), `unknown type` (no definition in the bag or in `spice.ros2.types`),
    `undecodable` (the bytes did not deserialize as their type) or `partly
    mapped` (a `/tf` message with frames besides the robots' base frames).
    `t_ns` is the bag time on the run clock; `data` is the serialized message
    including its 4-byte CDR encapsulation header.
    """

    topic: ClassVar[str] = "/ros/raw"

    ros_topic: str
    msgtype: str
    data: bytes
    reason: str


class RecordedTransition(Event, frozen=True, kw_only=True):
    """A `spice_msgs/msg/RobotStateTransition` as recorded (the `StateChanged` beside it
    has the project's state names).

    `source` and `agent` are the reporting agent's id; states are the coarse
    `RobotState.state` codes and the state machine's own `internal_state` strings.
    """

    topic: ClassVar[str] = "/ros/transition"

    ros_topic: str
    agent: str
    robot_type: int
    old_state: int
    old_internal: str
    new_state: int
    new_internal: str


class RecordedTaskData(Event, frozen=True, kw_only=True):
    """A `spice_msgs/msg/TaskData` milestone as recorded.

    `task_state` is `Task_start`, `Enqueue_start`, `Enqueue_done`, `Task_done`
    or `Error`; `total_time` the whole seconds the carrier's stack measured
    (enqueued time at `Enqueue_done`, task time at `Task_done`); `stamp_ns` the
    message's own stamp (ns since the epoch, the robot's clock).
    """

    topic: ClassVar[str] = "/ros/task_data"

    ros_topic: str
    carrier: str
    robot_type: int
    task_state: str
    task_id: int
    stamp_ns: int
    total_time: int

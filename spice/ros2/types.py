"""The `spice_msgs` and `spice_sim_msgs` message definitions and a type store that knows them.

A Humble `.db3` bag carries no message definitions, so the custom types of the
PolyBot stack ship here, in ROS 2 `.msg` syntax exactly as the lab's package
declared them (`SPICE_MSGS`). `SPICE_SIM_MSGS` is SPICE's own package, not the
lab's: what a simulated run knows and the lab's topics do not carry (contacts,
faults and the operator's rescues, the planners' refusals), so that a run
exported with `spice export --rosbag2` imports back whole. `typestore()` is
rosbags' Humble store with both registered; definitions found inside a bag
(MCAP storage) take precedence when an importer registers them over a copy of it.
"""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING, Any

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ["SPICE_MSGS", "SPICE_SIM_MSGS", "defines_as_humble", "spice_types", "typestore"]

#: `spice_msgs` definitions by full type name, in `.msg` syntax.
SPICE_MSGS: dict[str, str] = {
    "spice_msgs/msg/RobotType": """\
uint8 WORK_CELL_BACK_COVER = 0
uint8 WORK_CELL_DRILL = 1
uint8 WORK_CELL_FUSES = 2
uint8 WORK_CELL_TOP = 3
uint8 WORK_CELL_ANY = 4
uint8 CARRIER_ROBOT = 5
uint8 type
""",
    "spice_msgs/msg/Id": """\
string id
RobotType robot_type
""",
    "spice_msgs/msg/RobotState": """\
uint8 MR_READY_FOR_JOB = 0
uint8 MR_PROCESSING_JOB = 1
uint8 WC_READY_FOR_ROBOTS = 2
uint8 STARTUP = 3
uint8 ERROR = 4
uint8 state
string internal_state
""",
    "spice_msgs/msg/RobotStateTransition": """\
RobotState old_state
RobotState new_state
Id id
""",
    "spice_msgs/msg/TaskData": """\
string TASKSTART = 'Task_start'
string ENQUEUED = 'Enqueue_start'
string ENTERWORKCELL = 'Enqueue_done'
string TASKDONE = 'Task_done'
string ERROR = 'Error'
string task_state
Id robot_id
uint8 task_id
builtin_interfaces/Time stamp
int32 total_time
""",
    "spice_msgs/msg/Performance": """\
float32 cpu_usage
float32 mega_bit_upload
float32 mega_bit_download
float32 packet_loss_percent
uint32 packets_sent
uint32 packets_received
uint32 packets_sent_dropped
uint32 packets_received_dropped
""",
}

#: `spice_sim_msgs` definitions by full type name: SPICE's own, for simulated runs only.
#: `source` is the component that emitted the event (`sim`, `operator`, a planner).
SPICE_SIM_MSGS: dict[str, str] = {
    "spice_sim_msgs/msg/Contact": """\
# Two bodies touched: two carriers, or a carrier (a) and a wall or workstation (b).
builtin_interfaces/Time stamp
string source
string a
string b
float64 relative_speed
bool a_can_escape
bool b_can_escape
""",
    "spice_sim_msgs/msg/Fault": """\
# Something outside the system broke, or the operator stepped in (kind moved_clear).
# has_pose: the fault set the target's pose (x, y, theta in map), as a lift does.
builtin_interfaces/Time stamp
string source
string target
string kind
string detail
bool has_pose
float64 x
float64 y
float64 theta
""",
    "spice_sim_msgs/msg/PlanFailed": """\
# A planner found no path for now (reason wait: the carrier waits and asks again).
builtin_interfaces/Time stamp
string source
string carrier
string planner
string reason
""",
}


def spice_types() -> dict[str, object]:
    """The `spice_msgs` and `spice_sim_msgs` types parsed into rosbags' form, for `register`."""
    types: dict[str, object] = {}
    for name, text in (SPICE_MSGS | SPICE_SIM_MSGS).items():
        types.update(get_types_from_msg(text, name))
    return types


def defines_as_humble(store: Typestore, names: tuple[str, ...]) -> bool:
    """Whether `store` defines every type in `names` exactly as ROS 2 Humble does.

    The importer's struct decoders (tf, markers) read Humble's layouts; a bag that
    carries other definitions of these types is deserialized by the store instead.
    """
    humble = _humble_fielddefs()
    return all(store.fielddefs.get(name) == humble.get(name) for name in names)


@cache
def _humble_fielddefs() -> dict[str, Any]:
    return dict(get_typestore(Stores.ROS2_HUMBLE).fielddefs)


@cache
def _store() -> Typestore:
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(spice_types())  # type: ignore[arg-type]
    return store


def typestore() -> Typestore:
    """rosbags' Humble type store with the `spice_msgs` and `spice_sim_msgs` types registered.

    The store is shared; callers that register further types (definitions read
    from a bag) must do so on their own `get_typestore(Stores.ROS2_HUMBLE)`.
    """
    return _store()

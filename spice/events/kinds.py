"""The closed sets of names events carry: states, goal purposes, fault kinds.

On the wire these fields are strings (their JSON Schema says `string`, so
logs of other versions and imported recordings decode, and a name this
version does not know is reported, not refused by the decoder). Inside the
live system they are `Literal`s: components hold and compare them typed, so
mypy refuses a misspelt state, and names read from a log become typed
through the checked conversions below.
"""

from __future__ import annotations

from typing import Literal, TypeVar, get_args

from spice.errors import LogError

__all__ = [
    "ARRIVAL_POSES",
    "CARRIER_STATES",
    "FAULT_KINDS",
    "GOAL_PURPOSES",
    "STATION_STATES",
    "ArrivalPose",
    "CarrierStateName",
    "FaultKind",
    "GoalPurpose",
    "StationStateName",
    "arrival_pose",
    "carrier_state",
    "fault_kind",
    "goal_purpose",
    "station_state",
]

#: The carriers' state machine (report 3.3.1).
CarrierStateName = Literal[
    "STARTUP",
    "READY_FOR_TASK",
    "FIND_WORKSTATION",
    "REGISTER_WORK",
    "ENQUEUED",
    "ENTER_WORKSTATION",
    "PROCESSING",
    "EXIT_WORKSTATION",
    "ERROR",
]
#: The workstations' state machine (report 3.3.2).
StationStateName = Literal[
    "STARTUP", "READY_FOR_ROBOT", "ROBOT_ENTERING", "PROCESSING", "ROBOT_EXITING"
]
#: Why a carrier drives somewhere (`GoalSet.purpose`, `GoalReached.purpose`).
GoalPurpose = Literal["park", "queue", "processing", "exit"]
#: What a fault did (`FaultInjected.kind`): a link dropped or back, an operator's lift.
FaultKind = Literal["disconnect", "reconnect", "moved_clear"]
#: Which pose of its workstation a carrier reached (`CarrierArrived.at`).
ArrivalPose = Literal["processing", "exit"]

CARRIER_STATES: tuple[CarrierStateName, ...] = get_args(CarrierStateName)
STATION_STATES: tuple[StationStateName, ...] = get_args(StationStateName)
GOAL_PURPOSES: tuple[GoalPurpose, ...] = get_args(GoalPurpose)
FAULT_KINDS: tuple[FaultKind, ...] = get_args(FaultKind)
ARRIVAL_POSES: tuple[ArrivalPose, ...] = get_args(ArrivalPose)

_T = TypeVar("_T", bound=str)


class _Names(dict[str, _T]):
    """The values of one closed set by name: a lookup that gives the typed value."""

    def __init__(self, known: tuple[_T, ...], what: str) -> None:
        super().__init__((value, value) for value in known)
        self.what = what

    def typed(self, name: str) -> _T:
        found = self.get(name)
        if found is None:
            raise LogError(f"{name!r} is not a {self.what}; expected one of {', '.join(self)}")
        return found


_CARRIER = _Names(CARRIER_STATES, "carrier state")
_STATION = _Names(STATION_STATES, "workstation state")
_PURPOSE = _Names(GOAL_PURPOSES, "goal purpose")
_FAULT = _Names(FAULT_KINDS, "fault kind")
_ARRIVAL = _Names(ARRIVAL_POSES, "workstation pose")


def carrier_state(name: str) -> CarrierStateName:
    """`name` as a carrier state; LogError for a name that is not one."""
    return _CARRIER.typed(name)


def station_state(name: str) -> StationStateName:
    """`name` as a workstation state; LogError for a name that is not one."""
    return _STATION.typed(name)


def goal_purpose(name: str) -> GoalPurpose:
    """`name` as a goal's purpose; LogError for a name that is not one."""
    return _PURPOSE.typed(name)


def fault_kind(name: str) -> FaultKind:
    """`name` as a fault's kind; LogError for a name that is not one."""
    return _FAULT.typed(name)


def arrival_pose(name: str) -> ArrivalPose:
    """`name` as a workstation pose a carrier arrives at; LogError for another."""
    return _ARRIVAL.typed(name)

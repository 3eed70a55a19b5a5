"""The typed event catalog.

One frozen `msgspec.Struct` per event type, grouped by area (run, fleet,
production, traffic, sim, faults, ros); each names its MCAP topic and derives its
JSON Schema. Importing this package registers every type in `CATALOG`.
"""

from spice.events._base import CATALOG, MAX_SECONDS, Event, EventType, NonNegInt, event_type
from spice.events.faults import FaultInjected
from spice.events.fleet import (
    AgentLost,
    CarrierJoined,
    CarrierLeft,
    Heartbeat,
    Pose,
    Registered,
    RegistrationRejected,
    RegistrationRequested,
    StateChanged,
)
from spice.events.production import (
    CarrierArrived,
    CarrierCalled,
    CarrierReady,
    OrderReceived,
    ProcessingDone,
    ProcessingStarted,
    QueueAssigned,
    QueueMoved,
    QueueReleased,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
    WorkstationAssigned,
    WorkstationRequested,
    WorkstationUnavailable,
)
from spice.events.ros import RawMessage, RecordedTaskData, RecordedTransition
from spice.events.run import RunEnded, RunStarted, Version
from spice.events.schema import json_schema, schema_bytes
from spice.events.sim import Contact
from spice.events.traffic import (
    GoalReached,
    GoalSet,
    PlanEmitted,
    PlanFailed,
    StepAdvanced,
    Waypoint,
)

__all__ = [
    "CATALOG",
    "MAX_SECONDS",
    "AgentLost",
    "CarrierArrived",
    "CarrierCalled",
    "CarrierJoined",
    "CarrierLeft",
    "CarrierReady",
    "Contact",
    "Event",
    "EventType",
    "FaultInjected",
    "GoalReached",
    "GoalSet",
    "Heartbeat",
    "NonNegInt",
    "OrderReceived",
    "PlanEmitted",
    "PlanFailed",
    "Pose",
    "ProcessingDone",
    "ProcessingStarted",
    "QueueAssigned",
    "QueueMoved",
    "QueueReleased",
    "RawMessage",
    "RecordedTaskData",
    "RecordedTransition",
    "Registered",
    "RegistrationRejected",
    "RegistrationRequested",
    "RunEnded",
    "RunStarted",
    "StateChanged",
    "StepAdvanced",
    "TaskAborted",
    "TaskAssigned",
    "TaskCompleted",
    "Version",
    "Waypoint",
    "WorkstationAssigned",
    "WorkstationRequested",
    "WorkstationUnavailable",
    "event_type",
    "json_schema",
    "schema_bytes",
]

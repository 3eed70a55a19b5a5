"""The typed event catalog.

One frozen `msgspec.Struct` per event type, grouped by area (run, fleet,
production, traffic, sim, faults); each names its MCAP topic and derives its
JSON Schema. Importing this package registers every type in `CATALOG`.
"""

from spice.events._base import CATALOG, Event, EventType, NonNegInt, event_type
from spice.events.faults import FaultInjected
from spice.events.fleet import CarrierJoined, CarrierLeft, Pose, StateChanged
from spice.events.production import TaskAssigned, TaskCompleted
from spice.events.run import RunEnded, RunStarted, Version
from spice.events.schema import json_schema, schema_bytes
from spice.events.sim import Contact
from spice.events.traffic import PlanEmitted, Waypoint

__all__ = [
    "CATALOG",
    "CarrierJoined",
    "CarrierLeft",
    "Contact",
    "Event",
    "EventType",
    "FaultInjected",
    "NonNegInt",
    "PlanEmitted",
    "Pose",
    "RunEnded",
    "RunStarted",
    "StateChanged",
    "TaskAssigned",
    "TaskCompleted",
    "Version",
    "Waypoint",
    "event_type",
    "json_schema",
    "schema_bytes",
]

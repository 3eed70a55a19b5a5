"""The closed sets of names a run is configured with, as `Literal` types.

Each set is a `Literal` (for mypy) and the tuple of its values (for the
command line and error messages), defined once here. Traffic strategies are
an open set: they are registered (`spice.kernel.strategies`), not listed.
"""

from __future__ import annotations

from typing import Literal, get_args

__all__ = [
    "ALLOCATORS",
    "FLEETS",
    "QUEUES",
    "SCHEMES",
    "SCOPES",
    "AllocatorName",
    "FleetName",
    "QueueKind",
    "ReplayScope",
    "SchemeName",
]

#: Workstation allocators: the report's nearest, and one that weighs the queue.
AllocatorName = Literal["nearest", "shortest-wait"]
#: Queue point strategies (report 4.5): fixed points, or points moved by potential fields.
QueueKind = Literal["static", "dynamic"]
#: FPSP's priority schemes (report 4.4.4): by id, shortest remaining path, promote on failure.
SchemeName = Literal["fixed", "shortest-remaining", "promote-on-fail"]
#: What moves the carriers: the simulator, or ROS 2 robots over DDS (`spice.robots`).
FleetName = Literal["sim", "ros2"]
#: What a replay re-derives: everything, or the control system against the recorded plant.
ReplayScope = Literal["all", "control"]

ALLOCATORS: tuple[AllocatorName, ...] = get_args(AllocatorName)
FLEETS: tuple[FleetName, ...] = get_args(FleetName)
QUEUES: tuple[QueueKind, ...] = get_args(QueueKind)
SCHEMES: tuple[SchemeName, ...] = get_args(SchemeName)
SCOPES: tuple[ReplayScope, ...] = get_args(ReplayScope)

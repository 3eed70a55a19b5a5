"""The scenario as data: the floor, the workstations, the carriers, their start, faults."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from spice.floor import (
    OccupancyMap,
    Pose2D,
    QueueSide,
    WorkstationGeometry,
    load_map,
    workstation_geometry,
)

__all__ = [
    "DEFAULT_PROCESSING_S",
    "FAULT_KINDS",
    "WORKSTATION_TYPES",
    "Carriers",
    "Fault",
    "OrderSpec",
    "Scenario",
    "Workstation",
]

#: Workstation types of the report's product (3.3.2), sorted.
WORKSTATION_TYPES = ("back_cover", "drill", "fuses", "lid")
#: Processing time of a workstation (report 3.3.2: "a fixed amount of time (5 seconds)").
DEFAULT_PROCESSING_S = 5.0

#: What a scheduled fault does to a carrier: its link drops, or comes back.
FAULT_KINDS = ("disconnect", "reconnect")


@dataclass(frozen=True, slots=True)
class Workstation:
    """One workstation: where it stands, what it does and where its queue is."""

    id: str
    type: str
    x: float
    y: float
    heading: float
    processing_s: float
    queue_side: QueueSide

    def geometry(self) -> WorkstationGeometry:
        """Its gantry poses, footprint and static queue points."""
        return workstation_geometry(self.x, self.y, self.heading, self.queue_side)


@dataclass(frozen=True, slots=True)
class Carriers:
    """The fleet: `count` carriers named `prefix` + a zero-padded number from 01."""

    count: int
    prefix: str = "polybot"

    @property
    def ids(self) -> tuple[str, ...]:
        """The carrier ids in order, e.g. ('polybot01', 'polybot02', 'polybot03')."""
        width = max(2, len(str(self.count)))
        return tuple(f"{self.prefix}{n:0{width}d}" for n in range(1, self.count + 1))


@dataclass(frozen=True, slots=True)
class Fault:
    """A fault the scenario schedules: `kind` for `carrier`, `at_s` after the protocol's start."""

    carrier: str
    at_s: float
    kind: str
    for_s: float | None = None
    """With `disconnect`: the carrier reconnects this long after."""


@dataclass(frozen=True, slots=True)
class OrderSpec:
    """`[orders]` as the file gives it: `rate_per_min` and the `mix` of variant weights
    (None: all variants alike). `spice.production.orders.OrderStream` checks the names."""

    rate_per_min: float
    mix: tuple[tuple[str, float], ...] | None = None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; `floor` is the absolute path of the map YAML."""

    name: str
    source: Path
    floor: Path
    workstations: tuple[Workstation, ...]
    carriers: Carriers
    start: Pose2D
    params: Mapping[str, Any]
    faults: tuple[Fault, ...] = ()
    original_layout: tuple[Workstation, ...] = ()
    """Workstations as they stood before the layout was changed to fit STAP's cells
    (`[[original_layout]]`, report 5.3); the lab profile puts the path planners' runs there."""
    profile: str | None = None
    """The run profile of this scenario's runs where the run or campaign names none
    (`spice.profiles`); None: `ideal`."""
    orders: OrderSpec | None = None
    """The order stream (`[orders]`); None: every ready carrier gets the next variant."""
    starts: tuple[Pose2D, ...] = ()
    """One start pose per carrier (`[[starts]]`, in carrier order) where the floor has
    them spread over it; none: every carrier starts from `start`, one after another."""

    def start_poses(self) -> tuple[Pose2D, ...]:
        """Each carrier's start pose, in id order: its own of `starts`, else the shared one."""
        count = self.carriers.count
        return self.starts[:count] if self.starts else (self.start,) * count

    def with_original_layout(self) -> Scenario:
        """This scenario with the workstations of `original_layout` in their places."""
        moved = {ws.id: ws for ws in self.original_layout}
        if not moved:
            return self
        stations = tuple(moved.get(ws.id, ws) for ws in self.workstations)
        return dataclasses.replace(self, workstations=stations, original_layout=())

    def floor_map(self) -> OccupancyMap:
        """Load the floor map (the scenario was validated against it)."""
        return load_map(self.floor)

    def workstation(self, workstation_id: str) -> Workstation:
        """The workstation with this id (KeyError if there is none)."""
        for station in self.workstations:
            if station.id == workstation_id:
                return station
        raise KeyError(workstation_id)

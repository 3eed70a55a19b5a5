"""Checks that a layout of workstations and a start pose fit on a floor map.

Each check answers for a carrier of radius r (default the PolyBot's 0.22 m):
- a workstation's centre is on the map and its 1 m footprint covers only FREE
  cells (every cell whose centre is inside the square) and no other footprint;
- its entry and exit poses are not blocked in the map inflated by r;
- each static queue point is on the map, not blocked, at least r from every
  footprint (a carrier there would touch the lethal square otherwise) and at
  least `min_queue_gap` from every other workstation's queue points;
- the start pose is on the map, not blocked, at least r from every footprint
  and at least `min_queue_gap` from every queue point.
Problems come back in that order, one per failed check, so a caller can name
the entry of its own file that caused each.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spice.floor._frame import BoolArray, FloatArray, Pose2D
from spice.floor.grid import CARRIER_RADIUS, inflate
from spice.floor.occupancy import FREE, OccupancyMap
from spice.floor.polygon import point_in_polygon
from spice.floor.workstation_geometry import WorkstationGeometry, footprint_clearance

__all__ = ["MIN_QUEUE_GAP", "LayoutProblem", "layout_problems"]

#: Least distance between queue points of different workstations: two carriers
#: (2 x 0.22 m) and a little slack for localisation.
MIN_QUEUE_GAP = 0.5


@dataclass(frozen=True, slots=True)
class LayoutProblem:
    """One failed check: which workstation (None for the start pose), which field, why."""

    index: int | None
    field: str
    message: str
    start_index: int | None = None
    """For a problem of one of several start poses: which."""


def layout_problems(
    omap: OccupancyMap,
    stations: Sequence[tuple[str, WorkstationGeometry]],
    start: Pose2D,
    *,
    radius: float = CARRIER_RADIUS,
    min_queue_gap: float = MIN_QUEUE_GAP,
    starts: Sequence[Pose2D] = (),
) -> list[LayoutProblem]:
    """Every problem of placing `stations` (id, geometry) and `start` on `omap`; the
    problems of `starts` (more start poses, checked as `start` is) have `index` None and
    their place in `starts` as `start_index`."""
    checker = _Checker(omap, inflate(omap, radius), radius)
    problems: list[LayoutProblem] = []
    for index, (name, geometry) in enumerate(stations):
        problems += checker.station(index, name, geometry, stations[:index])
        problems += checker.queue(index, name, geometry, stations, min_queue_gap)
    problems += checker.start(start, stations, min_queue_gap)
    for k, pose in enumerate(starts):
        problems += [
            dataclasses.replace(p, start_index=k)
            for p in checker.start(pose, stations, min_queue_gap)
        ]
    return problems


class _Checker:
    def __init__(self, omap: OccupancyMap, blocked: BoolArray, radius: float) -> None:
        self.omap = omap
        self.blocked = blocked
        self.radius = radius
        # By id: the geometries live as long as the checker, and each station's
        # footprint is compared with every later one.
        self._footprints: dict[int, tuple[BoolArray, bool]] = {}

    def off_map(self, x: float, y: float) -> str | None:
        """The coordinate to blame ("x" or "y") when (x, y) is off the map, else None."""
        u, v = self.omap.world_to_raster(x, y)
        if not 0 <= u < self.omap.width:
            return "x"
        if not 0 <= v < self.omap.height:
            return "y"
        return None

    def is_blocked(self, x: float, y: float) -> bool:
        return not bool(self.omap.sample(~self.blocked, x, y))

    def footprint_cells(self, geometry: WorkstationGeometry) -> tuple[BoolArray, bool]:
        """Mask of the map cells whose centre is inside the footprint; whether all is on map."""
        known = self._footprints.get(id(geometry))
        if known is not None:
            return known
        width, height = self.omap.width, self.omap.height
        u, v = self.omap.world_to_raster(geometry.footprint[:, 0], geometry.footprint[:, 1])
        on_map = bool(u.min() >= 0 and v.min() >= 0)
        on_map = on_map and bool(u.max() <= width and v.max() <= height)
        # Only cells in the footprint's bounding box (and a cell around it) can be inside.
        u0, u1 = _span(u, width)
        v0, v1 = _span(v, height)
        ix, iy = np.meshgrid(np.arange(u0, u1), np.arange(v0, v1))
        x, y = self.omap.cell_to_world(ix, iy)
        cells = np.zeros((height, width), dtype=bool)
        cells[v0:v1, u0:u1] = point_in_polygon(x, y, geometry.footprint)
        self._footprints[id(geometry)] = cells, on_map
        return cells, on_map

    def station(
        self,
        index: int,
        name: str,
        geometry: WorkstationGeometry,
        before: Sequence[tuple[str, WorkstationGeometry]],
    ) -> list[LayoutProblem]:
        centre = geometry.processing
        where = f"({centre.x:.2f}, {centre.y:.2f})"
        coordinate = self.off_map(centre.x, centre.y)
        if coordinate is not None:
            return [LayoutProblem(index, coordinate, f"{name} at {where} is off the map.")]
        cells, on_map = self.footprint_cells(geometry)
        if not on_map:
            return [
                LayoutProblem(index, "", f"the 1 m footprint of {name} at {where} leaves the map.")
            ]
        walls = cells & (self.omap.data != FREE)
        if walls.any():
            wx, wy = self.omap.cell_to_world(*np.argwhere(walls)[0][::-1])
            return [
                LayoutProblem(
                    index,
                    "",
                    f"the 1 m footprint of {name} at {where} overlaps a wall or unknown space "
                    f"at ({float(wx):.2f}, {float(wy):.2f}).",
                )
            ]
        problems = []
        for other, other_geometry in before:
            if (cells & self.footprint_cells(other_geometry)[0]).any():
                problems.append(
                    LayoutProblem(index, "", f"the footprint of {name} overlaps that of {other}.")
                )
        for label, pose in (("entry", geometry.entry), ("exit", geometry.exit)):
            if self.is_blocked(pose.x, pose.y):
                problems.append(
                    LayoutProblem(
                        index,
                        "",
                        f"the {label} of {name} at ({pose.x:.2f}, {pose.y:.2f}) is within "
                        f"{self.radius} m of a wall or unknown space; a carrier cannot pass.",
                    )
                )
        return problems

    def queue(
        self,
        index: int,
        name: str,
        geometry: WorkstationGeometry,
        stations: Sequence[tuple[str, WorkstationGeometry]],
        min_gap: float,
    ) -> list[LayoutProblem]:
        problems = []
        for k, point in enumerate(geometry.queue_points):
            what = f"queue point {k} of {name} at ({point.x:.2f}, {point.y:.2f})"
            reason = self.spot_problem(point, stations)
            for other, other_geometry in stations[:index]:
                for j, theirs in enumerate(other_geometry.queue_points):
                    gap = math.hypot(point.x - theirs.x, point.y - theirs.y)
                    if reason is None and gap < min_gap:
                        reason = (
                            f"is {gap:.2f} m from queue point {j} of {other} (need {min_gap} m)"
                        )
            if reason is not None:
                message = f"{what} {reason}; try the other queue_side."
                problems.append(LayoutProblem(index, "queue_side", message))
        return problems

    def start(
        self, start: Pose2D, stations: Sequence[tuple[str, WorkstationGeometry]], min_gap: float
    ) -> list[LayoutProblem]:
        where = f"start pose ({start.x:.2f}, {start.y:.2f})"
        coordinate = self.off_map(start.x, start.y)
        if coordinate is not None:
            return [LayoutProblem(None, coordinate, f"{where} is off the map.")]
        reason = self.spot_problem(start, stations)
        for name, geometry in stations:
            for k, point in enumerate(geometry.queue_points):
                gap = math.hypot(start.x - point.x, start.y - point.y)
                if reason is None and gap < min_gap:
                    reason = f"is {gap:.2f} m from queue point {k} of {name} (need {min_gap} m)"
        return [] if reason is None else [LayoutProblem(None, "", f"{where} {reason}.")]

    def spot_problem(
        self, pose: Pose2D, stations: Sequence[tuple[str, WorkstationGeometry]]
    ) -> str | None:
        """Why a carrier cannot stand at `pose`, or None if it can."""
        if self.off_map(pose.x, pose.y) is not None:
            return "is off the map"
        if self.is_blocked(pose.x, pose.y):
            return f"is within {self.radius} m of a wall or unknown space"
        for name, geometry in stations:
            clearance = footprint_clearance(geometry, pose.x, pose.y)
            if clearance < self.radius:
                return f"is {clearance:.2f} m from the footprint of {name} (need {self.radius} m)"
        return None


def _span(coords: FloatArray, size: int) -> tuple[int, int]:
    """The cell indices [first, end) within `size` around raster coordinates `coords`."""
    first = max(0, math.floor(float(coords.min())) - 1)
    end = min(size, math.ceil(float(coords.max())) + 1)
    return first, max(first, end)

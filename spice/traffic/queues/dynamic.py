"""Dynamic queue points: each workstation's points roam a potential field (report 3.5, 4.5.2).

A `QueueField` per workstation holds the STATIC potential on a grid: Choset's
attraction to its entry plus repulsion from the map's obstacles, from every
workstation's footprint, entry and exit (its own included, to keep them free),
and +inf at invalid cells: outside the floor polygon (PNPOLY, 4.5.2), or where
a queued carrier would touch a wall or a footprint. The report refreshes this
part at 1 Hz; walls and workstations do not move during a run, so it is built
once and a new layout builds new fields.

The DYNAMIC part (report: 3 Hz) is repulsion from carriers not headed to this
workstation, from carriers' planned paths and from the other queue points. It
is evaluated only at the cells the points can reach in one update, so an
update costs microseconds, not a pass over the floor.

`step` moves each point to the cheapest valid cell within max_speed x dt of it
(4.5.2), facing the entry (3.5). The report searches a move_dist square; we
keep its inscribed disc, so no point outruns a carrier following it, even
diagonally. Points move one after another in queue order, each seeing the
others where they are now, so two points never jump into one spot together
(each move lowers the points' joint potential: a coordinate descent), and no
point moves to within `min_gap` of another. Like every potential field this
one has local minima (Choset 4.3): a point pushed along the ring of cheap
cells around its entry may settle elsewhere on it rather than where it was.

`QueueFloor` holds the fields of all workstations of a layout and steps
them all at once, as stepping each field in turn would, in one batch of
numpy calls: the way to drive the 12 points of the lab at 3 Hz (see
`bench/dynamic_queues.py`). Everything is pure: same inputs, same outputs,
no state between calls.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from dataclasses import field as _field
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from spice.floor import OccupancyMap, Pose2D, RasterFrame, WorkstationGeometry
from spice.floor import free_space_polygon as _polygon_of
from spice.scenario import Scenario
from spice.traffic.queues.params import QueueFieldParams
from spice.traffic.queues.potentials import attractive
from spice.traffic.queues.static import static_repulsion
from spice.traffic.queues.step import advance
from spice.traffic.queues.traffic import (
    PathPieces,
    Points,
    Traffic,
    as_points,
    path_pieces,
    peer_repulsion,
)

__all__ = ["QueueField", "QueueFloor", "queue_fields", "scenario_queue_floor"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class QueueField(RasterFrame):
    """One workstation's queue potential: `static[iy, ix]`, +inf where a point may not be.

    Shares the map's origin; `resolution` is the field's cell size. The array
    is read-only; equality is identity. Build with `queue_fields`.
    """

    static: FloatArray
    resolution: float
    origin: tuple[float, float, float]
    entry: Pose2D
    home: tuple[Pose2D, ...]
    """The workstation's static queue points (report 3.5), where its points start."""
    params: QueueFieldParams

    def __post_init__(self) -> None:
        static = np.array(self.static, dtype=np.float64)
        static.flags.writeable = False
        object.__setattr__(self, "static", static)

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) in cells."""
        return (int(self.static.shape[0]), int(self.static.shape[1]))

    def is_valid(self, x: npt.ArrayLike, y: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Whether a queue point may stand at world point (x, y); False off the field."""
        return self.sample(np.isfinite(self.static), x, y)

    def potential(
        self,
        x: npt.ArrayLike,
        y: npt.ArrayLike,
        carriers: Points = (),
        paths: Sequence[Points] = (),
        queue: Points = (),
    ) -> FloatArray:
        """The whole potential at the cells of world points (x, y); +inf where invalid.

        `queue` holds the positions of the queue points that repel (not the one
        asked about). For plots and tests; `step` evaluates only what it needs.
        """
        ix, iy = self.world_to_cell(x, y)
        inside = (ix >= 0) & (ix < self.width) & (iy >= 0) & (iy < self.height)
        at = self.static[np.clip(iy, 0, self.height - 1), np.clip(ix, 0, self.width - 1)]
        cx, cy = self.cell_to_world(ix, iy)
        cells = np.column_stack([np.ravel(cx), np.ravel(cy)])
        # Each cell is its own point (radius 0), all of this one workstation's group.
        traffic = Traffic.of(carriers, paths)
        each = np.arange(len(cells))
        extra = traffic.repulsion(cells, each, self.params, cells, 0 * each, 0.0)
        extra += peer_repulsion(cells, as_points(queue), self.params)
        return np.asarray(np.where(inside, at + extra.reshape(np.shape(at)), np.inf))

    def initial_points(self) -> tuple[Pose2D, ...]:
        """The static queue points, each moved to the nearest valid cell, facing the entry."""
        ix, iy = np.meshgrid(np.arange(self.width), np.arange(self.height))
        cx, cy = self.cell_to_world(ix, iy)
        points = []
        for home in self.home:
            dist = np.where(np.isfinite(self.static), np.hypot(cx - home.x, cy - home.y), np.inf)
            best = int(np.argmin(dist))  # ties: the lowest row, then column
            points.append(self.facing(float(cx.flat[best]), float(cy.flat[best])))
        return tuple(points)

    def step(
        self,
        points: Sequence[Pose2D],
        dt: float,
        carriers: Points = (),
        paths: Sequence[Points] = (),
        *,
        others: Points = (),
    ) -> tuple[Pose2D, ...]:
        """This workstation's queue points after `dt` seconds (report 4.5.2).

        `points` are in queue order; `carriers` are the positions of carriers
        NOT headed to this workstation and `paths` their planned paths, each an
        (N, 2) polyline (leave out those of carriers headed here: a point must
        not flee the carrier coming to it); `others` are queue points of other
        workstations. Each point moves to the cheapest valid cell centre within
        max_speed x dt (ties: lowest potential, then row, then column) or stays
        if it reaches none; a dt below resolution / max_speed (0.15 s at the
        defaults) moves nothing, so call at the report's 3 Hz or pass the time
        since the points last moved.
        """
        _check_dt(dt)
        xy = np.array([(p.x, p.y) for p in points], dtype=np.float64).reshape(-1, 2)
        moved = advance(
            self.static[None],
            self,
            self.params,
            xy,
            np.zeros(len(xy), dtype=np.int64),
            as_points(others),
            Traffic.of(carriers, paths),
            self.params.max_speed * dt,
        )
        return tuple(self.facing(float(x), float(y)) for x, y in moved)

    def facing(self, x: float, y: float) -> Pose2D:
        """A queue pose at (x, y) facing this workstation's entry (report 3.5)."""
        dx, dy = self.entry.x - x, self.entry.y - y
        theta = math.atan2(dy, dx) if (dx or dy) else self.entry.theta
        return Pose2D(x, y, theta)


def queue_fields(
    omap: OccupancyMap,
    stations: Sequence[WorkstationGeometry],
    params: QueueFieldParams | None = None,
    polygon: npt.ArrayLike | None = None,
) -> tuple[QueueField, ...]:
    """One queue field per workstation of `stations`, in their order.

    `polygon` is the floor's outline (default: `free_space_polygon(omap)`).
    Each field attracts to its own workstation's entry; the repulsion from
    walls and from all workstations is computed once and shared.
    """
    params = params or QueueFieldParams()
    outline = _polygon_of(omap) if polygon is None else polygon
    base = static_repulsion(omap, outline, stations, params)
    x, y = base.centres()
    fields = []
    for station in stations:
        entry = station.entry
        distance = np.hypot(x - entry.x, y - entry.y)
        pull = attractive(distance, params.entry_attraction, params.goal_threshold)
        static = base.values + pull  # inf stays inf: invalid cells stay invalid
        fields.append(
            QueueField(static, base.resolution, base.origin, entry, station.queue_points, params)
        )
    return tuple(fields)


@dataclass(frozen=True, eq=False)
class QueueFloor:
    """The queue fields of all workstations of a layout, by id, stepped together.

    `step` gives what stepping each field in turn (in the mapping's order)
    would give, each with the traffic not headed to it and the other
    workstations' points where they are by then, in one batch of numpy calls.
    """

    fields: Mapping[str, QueueField]
    statics: FloatArray = _field(init=False, repr=False)
    """(G, H, W): every field's static potential, in the mapping's order."""

    def __post_init__(self) -> None:
        fields = dict(self.fields)
        if not fields:
            raise ValueError("a queue floor needs at least one workstation's field")
        first = next(iter(fields.values()))
        for name, field in fields.items():
            if (field.shape, field.origin, field.resolution) != (
                first.shape,
                first.origin,
                first.resolution,
            ) or field.params != first.params:
                raise ValueError(f"the field of {name} is not on the same grid and params")
        statics = np.stack([field.static for field in fields.values()])
        statics.flags.writeable = False
        object.__setattr__(self, "fields", MappingProxyType(fields))
        object.__setattr__(self, "statics", statics)

    def initial_points(self) -> dict[str, tuple[Pose2D, ...]]:
        """Each workstation's `QueueField.initial_points`."""
        return {name: field.initial_points() for name, field in self.fields.items()}

    def step(
        self,
        points: Mapping[str, Sequence[Pose2D]],
        dt: float,
        carriers: Mapping[str, tuple[float, float]],
        paths: Mapping[str, Points] | None = None,
        headed: Mapping[str, str] | None = None,
    ) -> dict[str, tuple[Pose2D, ...]]:
        """Every workstation's queue points after `dt` seconds (report 4.5.2).

        `points` holds every workstation of the floor, each in queue order;
        `carriers` (positions) and `paths` (planned paths, (N, 2) polylines)
        are by carrier id; `headed` names the workstation a carrier is headed
        to, if any: it and its path do not repel that workstation's points.
        Moves, ties and `dt` as in `QueueField.step`.
        """
        _check_dt(dt)
        names = list(self.fields)
        paths = paths or {}
        traffic = self.traffic(
            carriers, {c: path_pieces(paths[c]) for c in paths if len(as_points(paths[c]))}, headed
        )
        queue = [points[name] for name in names]
        xy = np.array([(p.x, p.y) for pts in queue for p in pts], dtype=np.float64)
        group = np.repeat(np.arange(len(names)), [len(pts) for pts in queue])
        moved = self.advance(xy.reshape(-1, 2), group, dt, traffic)
        out, start = {}, 0
        for name, pts in zip(names, queue, strict=True):
            field = self.fields[name]
            out[name] = tuple(
                field.facing(float(x), float(y)) for x, y in moved[start : start + len(pts)]
            )
            start += len(pts)
        return out

    def traffic(
        self,
        carriers: Mapping[str, tuple[float, float]],
        paths: Mapping[str, PathPieces],
        headed: Mapping[str, str] | None = None,
    ) -> Traffic:
        """The repulsors of one update: carriers and their cut paths by id (see `step`)."""
        return self.carrier_traffic(self.path_traffic(paths, headed), carriers, headed)

    def path_traffic(
        self, paths: Mapping[str, PathPieces], headed: Mapping[str, str] | None = None
    ) -> Traffic:
        """`traffic` without carriers: the paths alone, by id (kept while no plan changes)."""
        index = {name: g for g, name in enumerate(self.fields)}
        headed = headed or {}
        lanes = sorted(paths)  # the order of the sums must not follow the caller's dicts
        return Traffic.of_pieces(
            [], [paths[c] for c in lanes], (), [index.get(headed.get(c, ""), -1) for c in lanes]
        )

    def carrier_traffic(
        self,
        lanes: Traffic,
        carriers: Mapping[str, tuple[float, float]],
        headed: Mapping[str, str] | None = None,
    ) -> Traffic:
        """`lanes` (a `path_traffic`) with the carriers of this update, by id."""
        index = {name: g for g, name in enumerate(self.fields)}
        headed = headed or {}
        ids = sorted(carriers)
        return lanes.with_carriers(
            [carriers[c] for c in ids], [index.get(headed.get(c, ""), -1) for c in ids]
        )

    def advance(
        self, xy: FloatArray, group: npt.NDArray[np.int64], dt: float, traffic: Traffic
    ) -> FloatArray:
        """`step` on arrays: the points (N, 2) in the mapping's order, `group[n]` the index
        of point n's workstation; their new positions."""
        _check_dt(dt)
        first = next(iter(self.fields.values()))
        reach = first.params.max_speed * dt
        return advance(
            self.statics, first, first.params, xy, group, np.empty((0, 2)), traffic, reach
        )


def scenario_queue_floor(scenario: Scenario) -> QueueFloor:
    """The queue floor of `scenario`: a field per workstation by id, with its params table."""
    params = QueueFieldParams.from_params(scenario.params)
    geometries = [station.geometry() for station in scenario.workstations]
    fields = queue_fields(scenario.floor_map(), geometries, params)
    return QueueFloor({s.id: field for s, field in zip(scenario.workstations, fields, strict=True)})


def _check_dt(dt: float) -> None:
    if not (math.isfinite(dt) and dt >= 0):
        raise ValueError(f"dt must be a non-negative number of seconds, not {dt}")

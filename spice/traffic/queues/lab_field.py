"""The dynamic queue points as the lab's own code moved them (report 3.5, 4.5.2, 5.3).

`spice.traffic.queues.dynamic` implements the report's text: Choset's potentials,
summed. The lab's implementation (`WorkCellQueuePositionManager.cpp` of the
PolyBot repository, with the values its `central_stack.launch.py` set for the
tests) computed something else, and the report's FPSP-DQ numbers come from that:

- Each repulsion is a cost on the 0.05 m costmap grid, grown ring by ring from
  its sources: at chessboard distance k cells, ``floor(slope / 2 / (1 + 0.05 k)^2)``,
  up to 255, and nothing once that falls below 5 (so a slope of 400 reaches 5.3 m).
  Sources and slopes: the lethal cells (walls and the workstations' squares,
  400, over the FPSP costmap's own costs, as the lab's copy of its global
  costmap had Nav2's inflation), every workstation's centre, entry and exit (400), every carrier
  but the point's own (300), every cell of every other carrier's plan (275),
  and the workstation's points already placed in this update (270).
- Layers combine by their maximum, not their sum; the attraction to the
  workstation's own entry is added to the static layers: ``0.5 * 0.048 * d^2``
  for d (in cells) beyond 5, ``5 * 0.048 * d - 0.6`` within (a little below 0 at the
  entry itself), and a sum below 0 or above 254 becomes 254.
- Every 0.3 s each point may move, but only once ``round(0.5 m/s * dt / 0.05 m)``
  (dt: time since it last moved) exceeds `MIN_MOVE_CELLS` 10: every 1.2 s, to the
  cheapest cell of the square of 12 cells either side (the lab's loop stops one
  short on the far side; on a tie the last cell scanned wins), inside the floor
  polygon, facing the entry.

Where SPICE differs, and why: the lab's rings stopped spreading at cells that
already cost more, so a repulsion did not reach past a costlier region; here
each is the same function of the chessboard distance everywhere, which only
differs where two layers cross. The lab's plans were every robot's last plan;
here, as for the report's fields, the plans of carriers still driving them.

What it changes (paper campaign, seeds 7, FPSP-DQ with 3 carriers): the points
stand about as far from their entries (median 1.1 m for the first), but jump
every 1.2 s by up to 0.6 m, and the drive from the queue point to the
processing pose takes 8.6 s instead of 7.2 s; the report found FPSP-DQ's
cycles slower than FPSP-SQ's with 3 robots and put it down to its queue
points (5.3). Pure: same inputs, same points.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from spice.floor import OccupancyMap, Pose2D, WorkstationGeometry
from spice.floor import free_space_polygon as _polygon_of
from spice.floor.costmap import LETHAL, build_costmap
from spice.floor.occupancy import FREE
from spice.floor.polygon import point_in_polygon

__all__ = ["LAB_SLOPES", "MIN_MOVE_CELLS", "PERIOD_NS", "LabQueueFloor"]

#: The lab's slopes (`central_stack.launch.py`), by repulsor, and the entry attraction.
LAB_SLOPES = {
    "wall": 400.0,
    "workstation": 400.0,
    "carrier": 300.0,
    "plan": 275.0,
    "queue": 270.0,
    "attraction": 0.048,
}
#: The lab's `min_move_dist`: a point moves once it may go more than this many cells.
MIN_MOVE_CELLS = 10
#: The lab's `q_max_vel`, m/s.
MAX_SPEED = 0.5
#: The queue position manager's timer; with the two above, points move every 4th tick.
TICK_NS = 300_000_000
PERIOD_NS = 1_200_000_000
"""How often the points move: the first timer tick at which the range exceeds 10 cells."""
_RANGE = round(MAX_SPEED * PERIOD_NS / 1e9 / 0.05)
_MAX_RING = 250  # the lab's recursion stops after 250 rings
_LANES_KEPT = 32  # plans whose repulsion stays cached: more than a fleet has at once

IntArray = npt.NDArray[np.int64]


def ring_cost(k: npt.ArrayLike, slope: float) -> IntArray:
    """The lab's cost at chessboard distance `k` cells from a source: 0 where it stopped.

    The lab's rings start at the source's neighbours and the second ring reaches back
    over the source, so the source's own cell costs what ring 2 does.
    """
    ring = np.asarray(k, dtype=np.float64)
    ring = np.where(ring == 0, 2.0, ring)
    cost = np.floor(0.5 * slope * (1.0 / (1.0 + ring * 0.05)) ** 2)
    cost = np.minimum(cost, 255.0)
    live = (ring >= 1) & (ring <= _MAX_RING) & (cost >= 5)
    return np.where(live, cost, 0.0).astype(np.int64)


@cache
def _ring_table(slope: float) -> IntArray:
    """`ring_cost` of every distance 0.._MAX_RING + 1 (all beyond cost 0): a lookup table."""
    table = ring_cost(np.arange(_MAX_RING + 2), slope)
    table.flags.writeable = False
    return table


def _rings(k: IntArray, slope: float) -> IntArray:
    """`ring_cost(k, slope)` of chessboard distances `k` (>= 0), by table."""
    return _ring_table(slope)[np.minimum(k, _MAX_RING + 1)]


def attraction(d_cells: npt.ArrayLike, slope: float) -> IntArray:
    """The lab's attraction at Euclidean distance `d_cells` (cells) from the entry."""
    d = np.asarray(d_cells, dtype=np.float64)
    threshold = 5.0  # the lab's "meters", compared with a distance in cells
    near = np.floor(threshold * slope * d - 0.5 * slope * threshold**2)
    far = np.floor(0.5 * slope * d**2)
    return np.where(d > threshold, far, near).astype(np.int64)


@dataclass(frozen=True, eq=False)
class _Station:
    entry_cell: tuple[int, int]
    entry: Pose2D
    static: IntArray
    """(H, W): walls, workstations and this one's attraction, 0..254."""
    home: tuple[Pose2D, ...]


class LabQueueFloor:
    """Every workstation's queue position manager as the lab ran them; `step` every 1.2 s."""

    period_ns = PERIOD_NS

    def __init__(
        self,
        omap: OccupancyMap,
        stations: Mapping[str, WorkstationGeometry],
        polygon: npt.ArrayLike | None = None,
    ) -> None:
        """The fields of `stations` (by id) on `omap`'s grid, inside the floor polygon."""
        self.frame = omap
        outline = _polygon_of(omap) if polygon is None else polygon
        ix, iy = np.meshgrid(np.arange(omap.width), np.arange(omap.height))
        # A plan's repulsion covers the grid; it is made once per plan (by its cells'
        # bytes), not once per update: `_plan_cost` is a pure function of them.
        self._lanes: OrderedDict[bytes, npt.NDArray[np.uint8]] = OrderedDict()
        cx, cy = omap.cell_to_world(ix, iy)
        self.viable = point_in_polygon(cx, cy, outline)
        costmap = build_costmap(omap, stations.values())
        core = np.asarray(omap.data) != FREE
        for g in stations.values():
            core |= point_in_polygon(cx, cy, g.footprint)
        rings = ndimage.distance_transform_cdt(~core, metric="chessboard")
        walls = np.maximum(costmap.cost.astype(np.int64), ring_cost(rings, LAB_SLOPES["wall"]))
        walls = np.where(costmap.cost == LETHAL, 254, walls)
        features = [(g.x, g.y) for g in _features(stations.values())]
        fx, fy = omap.world_to_cell([p[0] for p in features], [p[1] for p in features])
        ring = np.full(walls.shape, np.iinfo(np.int64).max)
        for x0, y0 in zip(fx.tolist(), fy.tolist(), strict=True):
            ring = np.minimum(ring, np.maximum(np.abs(ix - x0), np.abs(iy - y0)))
        base = np.maximum(walls, ring_cost(ring, LAB_SLOPES["workstation"]))
        self.stations: dict[str, _Station] = {}
        for ws, g in sorted(stations.items()):
            (ex,), (ey,) = omap.world_to_cell([g.entry.x], [g.entry.y])
            pull = attraction(np.hypot(ix - ex, iy - ey), LAB_SLOPES["attraction"])
            total = base + pull
            static = np.where(self.viable, np.where((total > 254) | (total < 0), 254, total), base)
            static.flags.writeable = False
            self.stations[ws] = _Station((int(ex), int(ey)), g.entry, static, g.queue_points)
        self._index = {ws: k for k, ws in enumerate(self.stations)}
        self._statics = np.stack([st.static for st in self.stations.values()])

    def initial_points(self) -> dict[str, tuple[Pose2D, ...]]:
        """Each workstation's static queue points, at their cells' centres, facing the entry."""
        out = {}
        for ws, st in self.stations.items():
            cells = [self._cell(p.x, p.y) for p in st.home]
            out[ws] = tuple(self._pose(st, c) for c in cells)
        return out

    def step(
        self,
        points: Mapping[str, Sequence[Pose2D]],
        dt: float,
        carriers: Mapping[str, tuple[float, float]],
        paths: Mapping[str, npt.ArrayLike] | None = None,
        headed: Mapping[str, str] | None = None,
        queued: Mapping[tuple[str, int], str] | None = None,
    ) -> dict[str, tuple[Pose2D, ...]]:
        """Every workstation's points after one of the lab's moves (`dt` is `PERIOD_NS`).

        `queued` names the carrier holding a point, (workstation, slot) -> carrier:
        neither it nor its plan repels that point. `headed` is unused: the lab's
        points were pushed by every other carrier, headed their way or not.
        """
        del dt, headed  # the lab's range is fixed by its period; see module docstring
        from spice.traffic.queues.lab_kernel import lab_cheapest_cells  # numba: only if used

        paths, queued = paths or {}, queued or {}
        names = sorted(set(carriers) | set(paths))
        ids = {c: k for k, c in enumerate(names)}
        robots = sorted(carriers)
        lanes = sorted(paths)
        order = sorted(points)
        at = [self._cell(p.x, p.y) for ws in order for p in points[ws]]
        station = [self._index[ws] for ws in order for _ in points[ws]]
        own = [
            ids.get(queued.get((ws, slot), ""), -1)
            for ws in order
            for slot in range(len(points[ws]))
        ]
        height, width = self.viable.shape
        cells = lab_cheapest_cells(
            self._statics,
            self.viable,
            np.array(at, dtype=np.int64).reshape(-1, 2),
            np.array(station, dtype=np.int64),
            np.array(own, dtype=np.int64),
            np.array([self._cell(*carriers[c]) for c in robots], dtype=np.int64).reshape(-1, 2),
            np.array([ids[c] for c in robots], dtype=np.int64),
            np.stack([self._plan_cost(paths[c]) for c in lanes])
            if lanes
            else np.zeros((0, height, width), dtype=np.uint8),
            np.array([ids[c] for c in lanes], dtype=np.int64),
            _ring_table(LAB_SLOPES["carrier"]),
            _ring_table(LAB_SLOPES["queue"]),
            _RANGE,
        ).tolist()
        out: dict[str, tuple[Pose2D, ...]] = {}
        start = 0
        for ws in order:
            st = self.stations[ws]
            count = len(points[ws])
            out[ws] = tuple(self._pose(st, (x, y)) for x, y in cells[start : start + count])
            start += count
        return out

    def _plan_cost(self, path: npt.ArrayLike) -> npt.NDArray[np.uint8]:
        """The lab's plan repulsion over the whole grid: rings around the plan's cells."""
        xy = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        ix, iy = self.frame.world_to_cell(xy[:, 0], xy[:, 1])
        height, width = self.viable.shape
        on = (ix >= 0) & (ix < width) & (iy >= 0) & (iy < height)
        key = np.stack([ix[on], iy[on]]).tobytes()
        cost = self._lanes.get(key)
        if cost is not None:
            self._lanes.move_to_end(key)
            return cost
        if not on.any():
            cost = np.zeros(self.viable.shape, dtype=np.uint8)
        else:
            cells = np.zeros(self.viable.shape, dtype=bool)
            cells[iy[on], ix[on]] = True
            rings = ndimage.distance_transform_cdt(~cells, metric="chessboard")
            cost = _rings(rings, LAB_SLOPES["plan"]).astype(np.uint8)  # ring costs are <= 255
        cost.flags.writeable = False
        self._lanes[key] = cost
        if len(self._lanes) > _LANES_KEPT:
            self._lanes.popitem(last=False)
        return cost

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        return self.frame.cell_of(x, y)

    def _pose(self, st: _Station, cell: tuple[int, int]) -> Pose2D:
        x, y = self.frame.centre_of(cell[0], cell[1])
        dx, dy = st.entry.x - x, st.entry.y - y
        theta = math.atan2(dy, dx) if (dx or dy) else st.entry.theta
        return Pose2D(x, y, theta)


def _features(stations: Iterable[WorkstationGeometry]) -> list[Pose2D]:
    """Every workstation's centre, entry and exit: the lab's workstation repulsors."""
    out = []
    for g in stations:
        centre = np.asarray(g.footprint).mean(axis=0)
        out += [Pose2D(float(centre[0]), float(centre[1]), 0.0), g.entry, g.exit]
    return out

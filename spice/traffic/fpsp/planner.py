"""FPSP: the Fixed Priority Spatial Planner (report 3.4 and 4.4.4).

A space-only prioritised planner. Carriers plan in priority order; for each
one, the current remaining paths of the higher-priority carriers are lethal
with 0.35 m around them and every other carrier is a lethal disk of 0.25 m
(`prioritised_mask`); the cheapest 8-connected path on the static costmap
with those cells closed is the plan. The report used Nav2's A*; the path
here is the same cheapest one, found faster (`cheapest_path`: cached static
distance fields, a connectivity check, scipy's Dijkstra around closures).

The wait condition (report 4.4.4, "Implementing a Wait Condition"): when no
prioritised path exists but a path ignoring the other carriers does, the
carrier WAITs in place and plans again later; when not even that exists,
planning FAILs. The priority schemes of the report: `fixed` (carrier id
ascending, PolyBot01 highest; the one the report kept), `shortest-remaining`
(the carrier nearest its goal first) and `promote-on-fail` (a carrier whose
plan failed goes to the top). The report found the dynamic two oscillate;
they are here to compare.

Other robots are kept off by their 0.25 m disk *plus the planning carrier's
own radius* (`FpspPlanner.robot_keep_out`, 0.47 m centre to centre). Nav2's
inflation layer gives every lethal cell an inscribed band of the robot's
radius that its planners do not enter, as `spice.floor.costmap` does for
walls and gantries; planning the bare 0.25 m disk instead let paths pass
0.26 m from a carrier's centre, through its body, so the follower stopped
on them and the carriers deadlocked (bench/RESULTS.md, "FPSP error
profile"). The replanning check of `spice.traffic.fpsp.component` already
used 0.47 m. A carrier that already stands inside another's keep-out (the
follower stops them 0.46 m apart) has its own cell left open, so it can
plan a way out: closing it made both carriers wait for each other until the
operator lifted one, most deadlocks of the 3-carrier runs. Only its cell:
opening the whole neighbourhood (planning no closer than it is) let carriers
squeeze past each other and doubled the collisions with 5 carriers.
Higher plans keep the report's 0.35 m: the follower stops
carriers that meet on near paths, and the plan is replanned around them.

Start and goal cells are exempt from the *static* lethal cost, not from the
dynamic one: a workstation's entry pose lies on its lethal footprint's edge
(report 4.5.1) and a carrier leaving the exit may be localised a hair inside
it. A carrier whose cell and all its neighbours are lethal cannot plan: the
report's "stuck in workstation" (5.2.2).

Everything is pure and deterministic; the planner caches only the goal
fields of its immutable costmap.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from spice.floor.costmap import Costmap
from spice.floor.grid import CARRIER_RADIUS
from spice.kernel.choices import SCHEMES, SchemeName
from spice.traffic.errors import TrafficError
from spice.traffic.fpsp.graph import CostGraph
from spice.traffic.fpsp.mask import (
    PLAN_RADIUS,
    ROBOT_DISK_RADIUS,
    Path,
    Point,
    prioritised_mask,
)
from spice.traffic.fpsp.search import StaticRoute, cheapest_path, static_route

__all__ = [
    "SCHEMES",
    "FpspPlanner",
    "FpspResult",
    "Outcome",
    "Scheme",
    "graph_of",
    "plan_path",
    "priority_order",
    "promote",
]

Outcome = Literal["path", "wait", "fail"]
Scheme = SchemeName


@dataclass(frozen=True, slots=True)
class FpspResult:
    """The answer to one planning request: a path, WAIT or FAIL."""

    outcome: Outcome
    path: Path = ()
    """Start point, cell centres, goal point; empty unless the outcome is `path`."""


_WAIT = FpspResult("wait")
_FAIL = FpspResult("fail")


@dataclass(frozen=True, eq=False)
class FpspPlanner:
    """The prioritised planner on one static costmap (radii of report 4.4.4)."""

    costmap: Costmap
    plan_radius: float = PLAN_RADIUS
    robot_radius: float = ROBOT_DISK_RADIUS
    inscribed_radius: float = CARRIER_RADIUS
    """How far beyond another robot's lethal disk the planning carrier's centre stays off."""
    graph: CostGraph = field(init=False, repr=False)

    @property
    def robot_keep_out(self) -> float:
        """Centre to centre, how close a plan may pass another robot (disk + inscribed)."""
        return self.robot_radius + self.inscribed_radius

    def __post_init__(self) -> None:
        for name in ("plan_radius", "robot_radius", "inscribed_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise TrafficError(f"{name} must be a non-negative number of metres, not {value}")
        object.__setattr__(self, "graph", graph_of(self.costmap))

    def forget(self) -> None:
        """Drop the goal fields the graph has cached."""
        self.graph.forget()

    def plan(
        self,
        agent: str,
        start: Point,
        goal: Point,
        *,
        plans_of_higher: Mapping[str, Sequence[Point]],
        robots: Mapping[str, Point],
    ) -> FpspResult:
        """Plan `agent` from `start` to `goal` around the higher plans and the other robots.

        `plans_of_higher` maps each higher-priority carrier to its current
        remaining path; `robots` maps carriers to their positions (the
        agent's own entries in either are ignored).
        """
        ends = self._cells(start, goal)
        if ends is None:
            return _FAIL
        s, g = self.graph.node(*ends[0]), self.graph.node(*ends[1])
        static: StaticRoute | None = None
        if s is not None and g is not None:
            static = static_route(self.graph, s, g)
            if static[0] is None:
                return _FAIL
        elif not _adjacent(ends):
            return _FAIL
        plans = [path for who, path in sorted(plans_of_higher.items()) if who != agent and path]
        others = [xy for who, xy in sorted(robots.items()) if who != agent]
        closed = prioritised_mask(self.costmap, plans, [], self.plan_radius)
        near = prioritised_mask(self.costmap, [], others, 0.0, self.robot_keep_out)
        (ix, iy) = ends[0]
        if not closed[iy, ix]:
            near[iy, ix] = False  # already within another's keep-out: it may leave it (docstring)
        closed |= near
        if any(closed[cy, cx] for cx, cy in ends):
            return _WAIT
        if static is None or s is None or g is None:
            return FpspResult("path", _ends_only(start, goal))
        nodes = _search(self.graph, s, g, closed, static)
        return _WAIT if nodes is None else FpspResult("path", _to_world(self, nodes, start, goal))

    def path(self, start: Point, goal: Point, closed: npt.ArrayLike | None = None) -> Path | None:
        """The cheapest path from `start` to `goal` avoiding lethal and `closed` cells, or None."""
        mask = None if closed is None else np.asarray(closed, dtype=np.bool_)
        if mask is not None and mask.shape != self.costmap.shape:
            raise TrafficError(
                f"the closed mask has shape {mask.shape}; give one of the costmap's "
                f"{self.costmap.shape}"
            )
        return self._route(start, goal, mask)

    def _cells(self, start: Point, goal: Point) -> Cells | None:
        """The cells of the two ends, or None if one is off the costmap."""
        ends = (self.costmap.cell_of(*start), self.costmap.cell_of(*goal))
        height, width = self.costmap.shape
        if not all(0 <= ix < width and 0 <= iy < height for ix, iy in ends):
            return None
        return ends

    def _route(
        self, start: Point, goal: Point, closed: npt.NDArray[np.bool_] | None
    ) -> Path | None:
        ends = self._cells(start, goal)
        if ends is None:
            return None
        if closed is not None and any(closed[iy, ix] for ix, iy in ends):
            return None
        s, g = self.graph.node(*ends[0]), self.graph.node(*ends[1])
        if s is None or g is None:
            return _ends_only(start, goal) if _adjacent(ends) else None
        nodes = _search(self.graph, s, g, closed)
        return None if nodes is None else _to_world(self, nodes, start, goal)


Cells = tuple[tuple[int, int], tuple[int, int]]


def _adjacent(ends: Cells) -> bool:
    # A cell with no open neighbour can only be left for, or entered from, the other
    # (exempt) end: the one possible path is the direct step.
    return max(abs(ends[0][0] - ends[1][0]), abs(ends[0][1] - ends[1][1])) <= 1


def _ends_only(start: Point, goal: Point) -> Path:
    return ((float(start[0]), float(start[1])), (float(goal[0]), float(goal[1])))


def _search(
    graph: CostGraph,
    start: int,
    goal: int,
    closed: npt.NDArray[np.bool_] | None,
    static: StaticRoute | None = None,
) -> list[int] | None:
    open_ = graph.passable.copy()
    open_[[start, goal]] = True  # exempt from the static lethal cost (module docstring)
    if closed is not None:
        open_ &= ~closed.ravel()[graph.cell_of]
    return cheapest_path(graph, start, goal, open_, static)


def _to_world(planner: FpspPlanner, nodes: list[int], start: Point, goal: Point) -> Path:
    """Cell centres of the nodes, with the exact start and goal at the ends."""
    ix, iy = planner.graph.cells(nodes)
    x, y = planner.costmap.cell_to_world(ix, iy)
    inner = tuple(zip(x[1:-1].tolist(), y[1:-1].tolist(), strict=True))
    first, last = _ends_only(start, goal)
    return (first, *inner, last)


_GRAPHS: weakref.WeakKeyDictionary[Costmap, CostGraph] = weakref.WeakKeyDictionary()


def graph_of(costmap: Costmap) -> CostGraph:
    """The search graph of `costmap`, built once per costmap (it is immutable)."""
    graph = _GRAPHS.get(costmap)
    if graph is None:
        graph = CostGraph(costmap.cost, costmap.resolution)
        _GRAPHS[costmap] = graph
    return graph


def plan_path(
    costmap: Costmap, start_xy: Point, goal_xy: Point, closed: npt.ArrayLike | None = None
) -> Path | None:
    """The cheapest 8-connected path on `costmap` from `start_xy` to `goal_xy`, or None.

    Lethal cells and `closed` cells (bool `[iy, ix]`, e.g. a
    `prioritised_mask`) are impassable, except that the start and goal
    cells may be statically lethal. A step costs its length times
    ``1 + mean cell cost / COST_SCALE``.
    """
    return FpspPlanner(costmap).path(start_xy, goal_xy, closed)


def priority_order(
    scheme: Scheme,
    agents: Sequence[str],
    remaining_distance: Mapping[str, float] | None = None,
    promoted: Sequence[str] = (),
) -> tuple[str, ...]:
    """The agents, highest priority first, under `scheme` (ties by id).

    `fixed`: by id. `shortest-remaining`: by remaining distance to the goal
    (agents without one last). `promote-on-fail`: the `promoted` agents
    first, most recently promoted first (see `promote`), then by id.
    """
    ids = sorted(set(agents))
    if scheme == "fixed":
        return tuple(ids)
    if scheme == "shortest-remaining":
        left = remaining_distance or {}
        return tuple(sorted(ids, key=lambda a: (left.get(a, math.inf), a)))
    if scheme == "promote-on-fail":
        rank = {a: k for k, a in reversed(list(enumerate(promoted)))}
        return tuple(sorted(ids, key=lambda a: (rank.get(a, len(promoted)), a)))
    known = ", ".join(SCHEMES)
    raise TrafficError(f"{scheme!r} is not a priority scheme; use one of {known}.")


def promote(promoted: Sequence[str], agent: str) -> tuple[str, ...]:
    """`promoted` after `agent`'s plan failed: it moves to the front (promote-on-fail)."""
    return (agent, *(a for a in promoted if a != agent))

"""The floor as STAP sees it: 0.5 m cells, workstation lanes, queue and parking cells.

Report 4.4.5 and 5.3: the space-time planner works on cells that fit one
carrier, so the poses of the layout are moved onto cells ("the position of
the workstations had to be changed for all, entry, exit, and queue
positions, to be valid"). The rules used here:

- A point becomes the cell that contains it; a point on a cell boundary goes
  to the cell of lower index (it is nudged by -1e-9 cell), so a workstation
  centred on a grid vertex has a well-defined lane.
- A workstation's footprint cells (centres inside its 1 m square) are walls,
  except its *lane*: the row (or column) of cells from just outside its
  entry (entry - 0.25 m along the heading) to just outside its exit, which
  carriers drive through. The lane's sides are walls too (closed moves), so
  a carrier can only come in through the entry and leave through the exit.
- Ordinary plans treat every lane as blocked; a carrier called in plans on a
  grid where the lane is open from the entry up to the processing cell, and
  after processing on one where it is open from there to the exit. The
  headings must be axis-aligned for this (0, 90, 180 or 270 degrees).
- The shared start cell is closed to every plan but the one leaving it, so a
  new carrier can always be switched on there once the last has left. On a
  floor with a start pose per carrier (`Scenario.starts`) every start cell is
  closed so, and a plan leaving one opens only that one.
- Parking cells, where a carrier with nothing to do waits, are the free
  cells that are no entry, exit, queue or start cell, not next to an entry
  or exit, and more than 1 m from every start (the operator needs that clear
  to switch on the next carrier).
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from dataclasses import dataclass

import numpy as np

from spice.errors import ConfigError
from spice.floor import planner_grid, point_in_polygon
from spice.scenario import Scenario
from spice.traffic.model import Cell
from spice.traffic.stap.grid import Grid

__all__ = ["StapLayout", "StationCells", "stap_layout"]

_NUDGE = 1e-9


@dataclass(frozen=True, slots=True)
class StationCells:
    """One workstation on the STAP grid."""

    entry: Cell
    processing: Cell
    exit: Cell
    lane: tuple[Cell, ...]
    """Footprint cells from the entry side to the exit side."""
    queue: tuple[Cell, ...]


@dataclass(frozen=True)
class StapLayout:
    """The grids and special cells of one scenario for the space-time planner."""

    resolution: float
    origin: tuple[float, float]
    token_grid: Grid
    """Open wherever a carrier may ever stand (lanes and the start included)."""
    base: Grid
    from_start: Grid
    enter: dict[str, Grid]
    leave: dict[str, Grid]
    stations: dict[str, StationCells]
    start: Cell
    parking: tuple[Cell, ...]
    starts: tuple[Cell, ...] = ()
    """Every start cell (the shared one alone, or one per carrier)."""
    _from: dict[Cell, Grid] = dataclasses.field(default_factory=dict, compare=False)

    def leaving(self, cell: Cell) -> Grid | None:
        """The grid of a plan from start cell `cell` (that cell open), None for no start."""
        if cell == self.start:
            return self.from_start
        if cell not in self.starts:
            return None
        grid = self._from.get(cell)
        if grid is None:
            grid = self._from[cell] = Grid(_opened(self.base.blocked, (cell,)))
        return grid

    def forget(self) -> None:
        """Drop what every grid built on first use (`Grid.forget`)."""
        for grid in (self.token_grid, self.base, self.from_start, *self.enter.values(),
                     *self.leave.values(), *self._from.values()):  # fmt: skip
            grid.forget()

    def cell_of(self, x: float, y: float) -> Cell:
        """The cell containing a world point (boundary points go to the lower cell)."""
        col = math.floor((x - self.origin[0]) / self.resolution - _NUDGE)
        row = math.floor((y - self.origin[1]) / self.resolution - _NUDGE)
        return (row, col)

    def centre(self, cell: Cell) -> tuple[float, float]:
        """The world coordinates of a cell's centre."""
        row, col = cell
        return (
            self.origin[0] + (col + 0.5) * self.resolution,
            self.origin[1] + (row + 0.5) * self.resolution,
        )


_last: list[tuple[weakref.ref[Scenario], StapLayout]] = []
"""The last scenario discretised (held weakly) and its layout."""


def stap_layout(scenario: Scenario) -> StapLayout:
    """Discretise a scenario for STAP; raises ConfigError where a pose has no valid cell.

    The layout is immutable (its grids only memoise distances), so asked
    again for the very same scenario object, as building a run's components
    does twice, it is returned again instead of being worked out anew.
    """
    if _last and _last[0][0]() is scenario:
        return _last[0][1]
    layout = _discretise(scenario)
    _last[:] = [(weakref.ref(scenario), layout)]
    return layout


def _discretise(scenario: Scenario) -> StapLayout:
    grid = planner_grid(scenario.floor_map())
    res, origin = grid.resolution, (grid.origin[0], grid.origin[1])
    blocked = ~np.asarray(grid.free, dtype=bool)
    probe = StapLayout(
        res, origin, Grid(blocked), Grid(blocked), Grid(blocked), {}, {}, {}, (0, 0), ()
    )
    name = scenario.source.name if scenario.source else scenario.name
    footprint_walls = np.zeros_like(blocked)
    lanes: dict[str, StationCells] = {}
    centres = _cell_centres(blocked.shape, res, origin)
    for ws in scenario.workstations:
        where = f"{name}: workstations[{ws.id}]"
        geometry = ws.geometry()
        inside = point_in_polygon(centres[0].ravel(), centres[1].ravel(), geometry.footprint)
        inside = np.asarray(inside).reshape(blocked.shape)
        cells = _station_cells(probe, ws.heading, geometry, where)
        for cell in cells.lane:
            if not inside[cell]:
                raise ConfigError(f"{where}: lane cell {cell} is outside the footprint")
        queue = tuple(probe.cell_of(p.x, p.y) for p in geometry.queue_points)
        lanes[ws.id] = StationCells(cells.entry, cells.processing, cells.exit, cells.lane, queue)
        footprint_walls |= inside
    start = probe.cell_of(scenario.start.x, scenario.start.y)
    starts = tuple(probe.cell_of(p.x, p.y) for p in scenario.starts)
    token_blocked = blocked | footprint_walls
    for station in lanes.values():
        for cell in station.lane:
            token_blocked[cell] = False
    base_blocked = token_blocked.copy()
    for station in lanes.values():
        for cell in station.lane:
            base_blocked[cell] = True
    _check_cells(name, base_blocked, lanes, start, starts)
    from_start = base_blocked.copy()
    base_blocked[start] = True
    for cell in starts:
        base_blocked[cell] = True
    enter, leave = {}, {}
    for ws_id, station in lanes.items():
        k = station.lane.index(station.processing)
        walls = _lane_walls(station, base_blocked.shape)
        enter[ws_id] = Grid(_opened(base_blocked, station.lane[: k + 1]), walls)
        leave[ws_id] = Grid(_opened(base_blocked, station.lane[k:]), walls)
    return StapLayout(
        resolution=res,
        origin=origin,
        token_grid=Grid(token_blocked),
        base=Grid(base_blocked),
        from_start=Grid(from_start),
        enter=enter,
        leave=leave,
        stations=lanes,
        start=start,
        parking=_parking(base_blocked, lanes, start, starts),
        starts=starts or (start,),
    )


def _cell_centres(shape: tuple[int, ...], res: float, origin: tuple[float, float]) -> np.ndarray:
    rows, cols = np.indices(shape)
    return np.stack([origin[0] + (cols + 0.5) * res, origin[1] + (rows + 0.5) * res])


def _station_cells(
    layout: StapLayout, heading: float, geometry: object, where: str
) -> StationCells:
    along = (round(math.cos(heading)), round(math.sin(heading)))
    if abs(math.cos(heading) - along[0]) > 1e-6 or abs(math.sin(heading) - along[1]) > 1e-6:
        raise ConfigError(f"{where}: heading {heading} is not axis-aligned, which STAP needs")
    entry_pose, exit_pose = geometry.entry, geometry.exit  # type: ignore[attr-defined]
    centre = geometry.processing  # type: ignore[attr-defined]
    step = layout.resolution / 2
    entry = layout.cell_of(entry_pose.x - step * along[0], entry_pose.y - step * along[1])
    exit_ = layout.cell_of(exit_pose.x + step * along[0], exit_pose.y + step * along[1])
    processing = layout.cell_of(centre.x, centre.y)
    d_row, d_col = along[1], along[0]
    lane: list[Cell] = []
    cell = (entry[0] + d_row, entry[1] + d_col)
    while cell != exit_ and len(lane) < 16:
        lane.append(cell)
        cell = (cell[0] + d_row, cell[1] + d_col)
    if cell != exit_ or processing not in lane:
        raise ConfigError(f"{where}: entry, processing and exit do not lie on one row of cells")
    return StationCells(entry, processing, exit_, tuple(lane), ())


def _check_cells(
    name: str,
    blocked: np.ndarray,
    lanes: dict[str, StationCells],
    start: Cell,
    starts: tuple[Cell, ...] = (),
) -> None:
    seen: dict[Cell, str] = {}
    for ws_id, station in sorted(lanes.items()):
        named = [("entry", station.entry), ("exit", station.exit)]
        named += [(f"queue point {i}", c) for i, c in enumerate(station.queue)]
        for what, cell in named:
            where = f"{name}: workstations[{ws_id}].{what}"
            if not (0 <= cell[0] < blocked.shape[0] and 0 <= cell[1] < blocked.shape[1]):
                raise ConfigError(f"{where}: cell {cell} is off the planner grid")
            if blocked[cell]:
                raise ConfigError(f"{where}: cell {cell} of the 0.5 m grid is blocked")
            if cell in seen:
                raise ConfigError(
                    f"{where}: cell {cell} is also {seen[cell]}; STAP goals need a cell each"
                )
            seen[cell] = f"{ws_id} {what}"
    for where, cell in (("start", start), *((f"starts[{k}]", c) for k, c in enumerate(starts))):
        if blocked[cell] or cell in seen:
            raise ConfigError(f"{name}: {where}: cell {cell} is blocked or taken on the 0.5 m grid")


def _opened(blocked: np.ndarray, cells: tuple[Cell, ...]) -> np.ndarray:
    out = blocked.copy()
    for cell in cells:
        out[cell] = False
    return out


def _lane_walls(station: StationCells, shape: tuple[int, ...]) -> list[tuple[Cell, Cell]]:
    """Moves between a lane cell and a cell beside the lane (not along it)."""
    along = {station.entry, station.exit, *station.lane}
    walls = []
    for row, col in station.lane:
        for cell in ((row - 1, col), (row, col + 1), (row + 1, col), (row, col - 1)):
            inside = 0 <= cell[0] < shape[0] and 0 <= cell[1] < shape[1]
            if inside and cell not in along:
                walls.append(((row, col), cell))
    return walls


def _parking(
    blocked: np.ndarray,
    lanes: dict[str, StationCells],
    start: Cell,
    starts: tuple[Cell, ...] = (),
) -> tuple[Cell, ...]:
    # The operator switches a carrier on only with 1 m round its start clear: nobody parks
    # there (round every start pose, where a floor has one per carrier).
    special = {
        (row + dr, col + dc)
        for row, col in (start, *starts)
        for dr in range(-2, 3)
        for dc in range(-2, 3)
    }
    for station in lanes.values():
        special |= {station.entry, station.exit, *station.queue}
        for row, col in (station.entry, station.exit):
            special |= {(row - 1, col), (row + 1, col), (row, col - 1), (row, col + 1)}
    free = zip(*np.nonzero(~blocked), strict=True)
    return tuple(sorted((int(r), int(c)) for r, c in free if (int(r), int(c)) not in special))

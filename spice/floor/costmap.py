"""The FPSP costmap: walls, workstations and their aprons as costs on the 0.05 m map.

Report 3.4 and 4.4.4: the Fixed Priority Spatial Planner runs A* on a Nav2
costmap, where some cells are *lethal* (never planned through) and the rest
cost more the closer they are to an obstacle. Report 4.5.1: a workstation is
a lethal 1 m square, with a high-cost apron 0.25 m long before its entry and
0.5 m after its exit "to avoid robots driving close to entry and exit points
of the workstation, unless necessary". Values follow Nav2's
`nav2_costmap_2d`: 0 free, 254 LETHAL; 253 (Nav2's "inscribed") is unused
because here a carrier centred in the inscribed band touches the obstacle,
so the band is lethal.

Layers, each a numpy expression over all cells, combined by maximum:

1. Walls. `clearance` is the distance from a cell's centre to the nearest
   face of a non-free cell (scipy's exact Euclidean distance transform
   between centres, less half a cell); UNKNOWN and the space off the map
   are walls, as in `inflate`. Lethal where clearance <= `robot_radius`
   (a carrier centred there would touch the wall); beyond it, up to
   `inflation_radius`, Nav2's inflation layer formula
   ``cost = 252 * exp(-cost_scaling * (clearance - robot_radius))``.
2. Workstations. The footprint square is lethal (report 4.5.1) and is
   inflated like a wall, from its exact distance: the simulated gantry is
   solid to every carrier it has not called in, so touching its sides is a
   collision. The report itself names bigger inflation around the
   workstations as the remedy for its "stuck in workstation" errors (5.3).
3. Aprons. In the 1 m wide rectangles before the entry and after the exit
   (the drive-through lane) the gantry's lethal band gives way: the cost is
   the gantry's inflation capped at 252 (the lane's band is passable) and
   at least `apron_cost`. So a carrier can reach its entry pose (on the square's
   edge) and leave from its exit pose, but the lane costs at least as much
   as the floor beside the gantry at the same distance, and others only
   cross it when they must. A wall's cost still wins inside an apron.

Parameters and why:

- `robot_radius` 0.22 m: the PolyBot's radius (report 4.3, `CARRIER_RADIUS`).
- `inflation_radius` 0.55 m and `cost_scaling` 3.0: Nav2's defaults for the
  global costmap (`nav2_params.yaml`); the report used Nav2's stock setup
  and names no other values. At 0.55 m the cost has decayed to 93.
- `apron_cost` 200: "high" (report 4.5.1), the cost Nav2's formula gives
  0.08 m beyond a carrier's radius; it holds over the whole apron, where the
  gantry's own inflation would have decayed to 100 by the end of the exit's
  0.5 m.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from spice.floor._frame import BoolArray, FloatArray, RasterFrame
from spice.floor.grid import CARRIER_RADIUS
from spice.floor.occupancy import FREE, OccupancyMap
from spice.floor.workstation_geometry import GANTRY_LENGTH, WorkstationGeometry

__all__ = [
    "APRON_AFTER_EXIT",
    "APRON_BEFORE_ENTRY",
    "APRON_COST",
    "COST_SCALING",
    "INFLATION_RADIUS",
    "LETHAL",
    "MAX_NON_LETHAL",
    "Costmap",
    "build_costmap",
]

#: Nav2's LETHAL_OBSTACLE: never planned through.
LETHAL = 254
#: Nav2's INSCRIBED_INFLATED_OBSTACLE - 1: the highest cost of a passable cell.
MAX_NON_LETHAL = 252
#: Nav2 global costmap defaults (see the module docstring).
INFLATION_RADIUS = 0.55
COST_SCALING = 3.0
#: Cost of the lane before a workstation's entry and after its exit (report 4.5.1).
APRON_COST = 200
APRON_BEFORE_ENTRY = 0.25
APRON_AFTER_EXIT = 0.5


@dataclass(frozen=True, eq=False)
class Costmap(RasterFrame):
    """Costs `cost[iy, ix]` in 0..254 (LETHAL = 254) on the raster of a floor map.

    The array is a read-only uint8 copy, so the costmap is immutable;
    equality is identity. World <-> cell transforms come from `RasterFrame`.
    """

    cost: npt.NDArray[np.uint8]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        raw = np.asarray(self.cost)
        if raw.ndim != 2 or 0 in raw.shape:
            raise ValueError(f"costs must be a non-empty 2-D array, not shape {raw.shape}")
        if raw.size and (raw.min() < 0 or raw.max() > LETHAL):
            raise ValueError(f"costs must lie in 0..{LETHAL}, not {raw.min()}..{raw.max()}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be a positive number, not {self.resolution}")
        cost = np.array(raw, dtype=np.uint8)
        cost.flags.writeable = False
        object.__setattr__(self, "cost", cost)
        object.__setattr__(self, "origin", tuple(float(v) for v in self.origin))

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) in cells."""
        return (int(self.cost.shape[0]), int(self.cost.shape[1]))

    @property
    def lethal(self) -> BoolArray:
        """Where the cost is LETHAL (a new array)."""
        return np.asarray(self.cost >= LETHAL)

    def cost_at(self, x: npt.ArrayLike, y: npt.ArrayLike) -> npt.NDArray[np.uint8]:
        """The cost of the cells of world points (x, y); LETHAL off the map."""
        ix, iy = self.world_to_cell(x, y)
        inside = (ix >= 0) & (ix < self.width) & (iy >= 0) & (iy < self.height)
        picked = self.cost[np.clip(iy, 0, self.height - 1), np.clip(ix, 0, self.width - 1)]
        return np.asarray(np.where(inside, picked, LETHAL).astype(np.uint8))


def build_costmap(
    omap: OccupancyMap,
    workstations_geometry: Iterable[WorkstationGeometry] = (),
    robot_radius: float = CARRIER_RADIUS,
    inflation_radius: float = INFLATION_RADIUS,
    cost_scaling: float = COST_SCALING,
    apron_cost: int = APRON_COST,
) -> Costmap:
    """The costmap of `omap` with its workstations (layers and parameters: module docstring)."""
    if not (math.isfinite(robot_radius) and robot_radius >= 0):
        raise ValueError(f"robot_radius must be a non-negative number, not {robot_radius}")
    if not (math.isfinite(inflation_radius) and inflation_radius >= robot_radius):
        raise ValueError(
            f"inflation_radius {inflation_radius} must be a number >= robot_radius {robot_radius}"
        )
    if not (math.isfinite(cost_scaling) and cost_scaling > 0):
        raise ValueError(f"cost_scaling must be a positive number, not {cost_scaling}")
    if not 0 <= apron_cost <= MAX_NON_LETHAL:
        raise ValueError(f"apron_cost must lie in 0..{MAX_NON_LETHAL}, not {apron_cost}")
    walls = _inflation(_wall_clearance(omap), robot_radius, inflation_radius, cost_scaling)
    cost = walls
    stations = tuple(workstations_geometry)
    if stations:
        x, y = omap.cell_to_world(*np.meshgrid(np.arange(omap.width), np.arange(omap.height)))
        clearance = np.full(omap.shape, np.inf)
        apron = np.zeros(omap.shape, dtype=np.bool_)
        for geometry in stations:
            along, across = _station_frame(geometry, x, y)
            clearance = np.minimum(clearance, _square_clearance(along, across))
            apron |= _apron(along, across)
        gantries = _inflation(clearance, robot_radius, inflation_radius, cost_scaling)
        # In the lane the gantry's lethal band gives way (never the square itself).
        lane = apron & (clearance > 0)
        gantries[lane] = np.clip(gantries[lane], apron_cost, MAX_NON_LETHAL)
        cost = np.maximum(walls, gantries)
    return Costmap(cost, omap.resolution, omap.origin)


def _wall_clearance(omap: OccupancyMap) -> FloatArray:
    """Distance from each cell centre to the nearest face of a non-free cell (<0 inside one)."""
    # One ring of wall around the map stands for the unknown space beyond its edge.
    free = np.pad(omap.data == FREE, 1, constant_values=False)
    centres: FloatArray = ndimage.distance_transform_edt(free)[1:-1, 1:-1] * omap.resolution
    return centres - omap.resolution / 2


def _inflation(
    clearance: FloatArray, robot_radius: float, inflation_radius: float, scaling: float
) -> npt.NDArray[np.uint8]:
    """Nav2's inflation layer on clearances: lethal within the radius, decaying to the edge."""
    decay = MAX_NON_LETHAL * np.exp(-scaling * np.maximum(clearance - robot_radius, 0.0))
    cost = np.where(clearance <= inflation_radius, np.floor(decay), 0.0).astype(np.uint8)
    cost[clearance <= robot_radius] = LETHAL
    return cost


def _station_frame(
    geometry: WorkstationGeometry, x: FloatArray, y: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Coordinates of world points along and across the workstation's heading, from its centre."""
    centre = geometry.processing
    c, s = math.cos(centre.theta), math.sin(centre.theta)
    dx, dy = x - centre.x, y - centre.y
    return c * dx + s * dy, -s * dx + c * dy


def _square_clearance(along: FloatArray, across: FloatArray) -> FloatArray:
    """Distance to the footprint square; 0 inside it (as `footprint_clearance`)."""
    half = GANTRY_LENGTH / 2
    return np.hypot(np.maximum(np.abs(along) - half, 0.0), np.maximum(np.abs(across) - half, 0.0))


def _apron(along: FloatArray, across: FloatArray) -> BoolArray:
    """The lane rectangles before the entry and after the exit (report 4.5.1)."""
    half = GANTRY_LENGTH / 2
    before = (along >= -half - APRON_BEFORE_ENTRY) & (along < -half)
    after = (along > half) & (along <= half + APRON_AFTER_EXIT)
    return np.asarray((np.abs(across) <= half) & (before | after))

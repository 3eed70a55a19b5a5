"""Inflated obstacles and the space-time planner's grid, derived from the fine map.

Inflation marks every cell whose centre lies within a radius of the centre of
a non-free cell. UNKNOWN counts as an obstacle (a robot must not plan through
space nobody has seen), and so does everything off the map.

The planner grid (report 4.3, STAP: 0.5 m cells, one robot per cell) is
derived, not drawn: a coarse cell is free exactly when its centre is not
blocked in the fine map inflated by the carrier radius, i.e. when a carrier
standing at the centre would touch nothing. Its size is the fine map's extent
divided by the cell size, rounded to the nearest whole cell (9.55 m x 6.45 m
gives 19 x 13 cells, as in `a4_lab_grid.pgm`); the part of a coarse cell that
lies off the fine map counts as unknown.

Against the hand-made `a4_lab_grid.pgm` this rule differs in 15 of 247 cells,
all of them cells the reference calls free and the rule blocks:
- 7 cells of the room's top row (y = 5.75, x = 5.75 to 8.75): the ragged upper
  wall comes within 0.10 to 0.20 m of their centres, closer than the carrier
  radius of 0.22 m, so a carrier parked there would touch the wall;
- 5 cells with a single-pixel SLAM speck (an occupied pixel in the open room)
  within 0.22 m of the centre;
- 3 cells of the bottom row (y = 0.75) next to the furniture and the post
  standing between y = 0.45 and 0.85 m.
The reference looks drawn from the room's nominal outline; the derived grid is
the conservative one. With radius 0.10 m the count drops to 7 (5 blocked by
specks, furniture and wall; 2 at the inner corner of the L that the reference
blocks and the rule frees); `tests/floor/test_grid.py` pins both counts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from spice.floor._frame import BoolArray, FloatArray, IntArray, RasterFrame
from spice.floor.occupancy import FREE, OccupancyMap

__all__ = [
    "CARRIER_RADIUS",
    "PLANNER_CELL",
    "PlannerGrid",
    "grid_from_map",
    "inflate",
    "planner_grid",
]

#: PolyBot radius, wheel axle to the back of the robot (report 4.3).
CARRIER_RADIUS = 0.22
#: Cell size of the space-time planner's grid (report 4.3).
PLANNER_CELL = 0.5


def inflate(omap: OccupancyMap, radius: float = CARRIER_RADIUS) -> BoolArray:
    """Boolean "blocked" array of `omap`'s shape: within `radius` metres of a non-free cell.

    Distances run between cell centres (scipy's exact Euclidean distance
    transform), so radius 0 blocks just the non-free cells and the result
    only grows with the radius. UNKNOWN cells, and the space off the map,
    are treated as occupied.
    """
    if not (math.isfinite(radius) and radius >= 0):
        raise ValueError(f"inflation radius must be a non-negative number, not {radius}")
    # One ring of obstacle around the map stands for the unknown space beyond its edge.
    free = np.pad(omap.data == FREE, 1, constant_values=False)
    distance = ndimage.distance_transform_edt(free) * omap.resolution
    blocked: BoolArray = distance[1:-1, 1:-1] <= radius
    return blocked


@dataclass(frozen=True, eq=False)
class PlannerGrid(RasterFrame):
    """The planner's grid: `free[iy, ix]` for cell (ix, iy), row 0 at y = origin y.

    Shares the fine map's origin (and yaw); `resolution` is the cell size.
    The array is a read-only copy; equality is identity.
    """

    free: BoolArray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        free = np.array(self.free, dtype=np.bool_)
        if free.ndim != 2 or 0 in free.shape:
            raise ValueError(f"grid must be a non-empty 2-D array, not {free.shape}")
        free.flags.writeable = False
        object.__setattr__(self, "free", free)
        object.__setattr__(self, "origin", tuple(float(v) for v in self.origin))

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) in cells."""
        return (int(self.free.shape[0]), int(self.free.shape[1]))

    def world_to_grid(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[IntArray, IntArray]:
        """The (ix, iy) of the grid cell containing world point (x, y)."""
        return self.world_to_cell(x, y)

    def grid_to_world(self, ix: npt.ArrayLike, iy: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The world point at the centre of grid cell (ix, iy)."""
        return self.cell_to_world(ix, iy)

    def is_free(self, x: npt.ArrayLike, y: npt.ArrayLike) -> BoolArray:
        """Whether world point (x, y) is in a free grid cell; False off the grid."""
        return self.sample(self.free, x, y)


def planner_grid(
    omap: OccupancyMap, cell: float = PLANNER_CELL, radius: float = CARRIER_RADIUS
) -> PlannerGrid:
    """The planner grid derived from the fine map `omap` (rule in the module docstring)."""
    if not (math.isfinite(cell) and cell >= omap.resolution):
        raise ValueError(f"planner cell {cell} m must be at least the map's {omap.resolution} m")
    blocked = inflate(omap, radius)
    width = max(1, round(omap.width * omap.resolution / cell))
    height = max(1, round(omap.height * omap.resolution / cell))
    coarse = PlannerGrid(np.zeros((height, width), dtype=np.bool_), cell, omap.origin)
    x, y = coarse.cell_to_world(*np.meshgrid(np.arange(width), np.arange(height)))
    # Off the fine map a centre samples as "not blocked" = False, so negate the free side.
    free = omap.sample(~blocked, x, y)
    return PlannerGrid(free, cell, omap.origin)


def grid_from_map(omap: OccupancyMap) -> PlannerGrid:
    """A planner grid taken as is from a map drawn at the planner's cell size (FREE = free)."""
    return PlannerGrid(omap.data == FREE, omap.resolution, omap.origin)

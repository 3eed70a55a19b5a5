"""World <-> cell transforms shared by every raster of the floor (maps and grids)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["BoolArray", "FloatArray", "IntArray", "Pose2D", "RasterFrame"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class Pose2D:
    """A pose on the floor: world frame, metres, heading in radians (0 along +x)."""

    x: float
    y: float
    theta: float = 0.0


class RasterFrame:
    """Placement of a raster of square cells in the world, as in nav_msgs/MapMetaData.

    Cell (ix, iy) is column ix and row iy of the array (`array[iy, ix]`); row 0
    is the row at the origin, so +iy is +y when the yaw is 0. The origin is the
    pose of the lower-left corner of cell (0, 0); a yaw turns the raster
    counter-clockwise about it. Every method takes scalars or arrays.
    """

    resolution: float
    origin: tuple[float, float, float]

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) in cells."""
        raise NotImplementedError

    @property
    def width(self) -> int:
        """Number of columns (cells along the raster's x axis)."""
        return self.shape[1]

    @property
    def height(self) -> int:
        """Number of rows (cells along the raster's y axis)."""
        return self.shape[0]

    def world_to_cell(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[IntArray, IntArray]:
        """The (ix, iy) of the cell containing world point (x, y); may be out of bounds."""
        u, v = self.world_to_raster(x, y)
        return np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """`world_to_cell` of one point, in plain floats (the same operations, no arrays)."""
        ox, oy, yaw = self.origin
        dx, dy = float(x) - ox, float(y) - oy
        c, s = math.cos(yaw), math.sin(yaw)
        return (
            math.floor((c * dx + s * dy) / self.resolution),
            math.floor((-s * dx + c * dy) / self.resolution),
        )

    def centre_of(self, ix: int, iy: int) -> tuple[float, float]:
        """`cell_to_world` of one cell, in plain floats (the same operations, no arrays)."""
        ox, oy, yaw = self.origin
        a, b = (float(ix) + 0.5) * self.resolution, (float(iy) + 0.5) * self.resolution
        c, s = math.cos(yaw), math.sin(yaw)
        return ox + c * a - s * b, oy + s * a + c * b

    def cell_to_world(self, ix: npt.ArrayLike, iy: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The world point at the centre of cell (ix, iy)."""
        u = np.asarray(ix, dtype=np.float64) + 0.5
        v = np.asarray(iy, dtype=np.float64) + 0.5
        return self.raster_to_world(u, v)

    def in_bounds(self, x: npt.ArrayLike, y: npt.ArrayLike) -> BoolArray:
        """Whether world point (x, y) lies on the raster."""
        u, v = self.world_to_raster(x, y)
        return np.asarray((u >= 0) & (u < self.width) & (v >= 0) & (v < self.height))

    def world_to_raster(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Continuous raster coordinates (cell units, cell (0, 0) spans [0, 1)^2)."""
        ox, oy, yaw = self.origin
        dx = np.asarray(x, dtype=np.float64) - ox
        dy = np.asarray(y, dtype=np.float64) - oy
        c, s = math.cos(yaw), math.sin(yaw)
        return (c * dx + s * dy) / self.resolution, (-s * dx + c * dy) / self.resolution

    def raster_to_world(self, u: npt.ArrayLike, v: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The world point at continuous raster coordinates (u, v)."""
        ox, oy, yaw = self.origin
        a = np.asarray(u, dtype=np.float64) * self.resolution
        b = np.asarray(v, dtype=np.float64) * self.resolution
        c, s = math.cos(yaw), math.sin(yaw)
        return np.asarray(ox + c * a - s * b), np.asarray(oy + s * a + c * b)

    def sample(
        self, values: npt.NDArray[np.bool_], x: npt.ArrayLike, y: npt.ArrayLike
    ) -> BoolArray:
        """`values[iy, ix]` at the cells of world points (x, y), False off the raster."""
        ix, iy = self.world_to_cell(x, y)
        inside = (ix >= 0) & (ix < self.width) & (iy >= 0) & (iy < self.height)
        picked = values[np.clip(iy, 0, self.height - 1), np.clip(ix, 0, self.width - 1)]
        return np.asarray(inside & picked)

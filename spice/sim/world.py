"""The static world a carrier must not overlap, precompiled for one check per carrier and tick.

`disc_hits_grid` and `disc_hits_polygon` answer the question from scratch
each time, a few microseconds with numpy. `StaticWorld` answers the same
question (walls of the occupancy grid, workstation footprints, and by
default the outside of the map) for one carrier radius, and does the work
that does not depend on the carrier's position once:

- a table of "safe" cells: a disc centred anywhere in such a cell touches
  nothing, so open floor costs one lookup. Conservative by construction: a
  cell is safe when the distance between its centre and the centre of every
  blocked cell, less both cells' half-diagonals, and its distance to every
  footprint and to the map's edge, less its own half-diagonal, are at least
  the radius;
- row prefix sums of the blocked cells: near a wall, each row under the disc
  is one interval of cells (the chord of the disc in that row), counted in
  O(1); this is as exact as `disc_hits_grid` (same closed cells, open disc).

Carriers are the discs of report sections 4.4.5 and 5.3; footprints are the
workstations' squares (section 4.5.1), any polygon given by its corners.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from spice.floor import CARRIER_RADIUS, point_in_polygon
from spice.floor.discs import disc_hits_points
from spice.sim.errors import SimError

__all__ = ["StaticWorld"]

_HALF_DIAGONAL = math.sqrt(0.5)  # of a cell, in cells


class StaticWorld:
    """Walls (`blocked[iy, ix]`, True = blocked), footprints and map edge, for discs of `radius`.

    `origin` is (x, y) or (x, y, yaw) of the lower-left corner of cell (0, 0),
    as in `spice.floor.RasterFrame`. `hits(x, y)` equals
    `disc_hits_grid(x, y, radius, blocked, resolution, origin, outside_blocked)`
    or any `disc_hits_polygon(x, y, radius, corners)`, up to rounding for a
    disc exactly tangent to an obstacle. Nothing changes it after
    construction, and it keeps its own tables, not a view of `blocked`.
    """

    __slots__ = (
        "_c",
        "_footprints",
        "_ox",
        "_oy",
        "_prefix",
        "_r",
        "_res",
        "_s",
        "_safe",
        "height",
        "outside_blocked",
        "radius",
        "width",
    )

    def __init__(
        self,
        blocked: npt.NDArray[np.bool_],
        resolution: float,
        origin: Sequence[float] = (0.0, 0.0),
        radius: float = CARRIER_RADIUS,
        footprints: Iterable[npt.ArrayLike] = (),
        outside_blocked: bool = True,
    ) -> None:
        grid = np.array(blocked, dtype=bool)
        if grid.ndim != 2 or 0 in grid.shape:
            raise SimError(f"blocked must be a non-empty 2-D boolean array, not {grid.shape}.")
        if not (resolution > 0 and radius > 0 and math.isfinite(resolution + radius)):
            raise SimError(
                f"resolution and radius must be positive, not {resolution!r} and {radius!r}."
            )
        yaw = float(origin[2]) if len(origin) > 2 else 0.0
        self._ox, self._oy = float(origin[0]), float(origin[1])
        self._c, self._s, self._res = math.cos(yaw), math.sin(yaw), float(resolution)
        self.radius, self.outside_blocked = float(radius), outside_blocked
        self._r = radius / resolution
        self.height, self.width = (int(n) for n in grid.shape)
        self._prefix: list[list[int]] = np.pad(np.cumsum(grid, axis=1), ((0, 0), (1, 0))).tolist()
        self._footprints = [self._footprint(corners) for corners in footprints]
        self._safe: list[list[bool]] = self._safe_cells(grid).tolist()

    def _footprint(
        self, corners: npt.ArrayLike
    ) -> tuple[float, float, float, float, list[list[float]]]:
        points = np.asarray(corners, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
            raise SimError(
                f"A footprint needs N >= 3 corners as an N x 2 array, not {points.shape}."
            )
        (x0, y0), (x1, y1) = points.min(axis=0) - self.radius, points.max(axis=0) + self.radius
        return float(x0), float(x1), float(y0), float(y1), points.tolist()

    def _safe_cells(self, grid: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
        r = self._r
        if grid.any():
            centre_gap = ndimage.distance_transform_edt(~grid)
            safe: npt.NDArray[np.bool_] = centre_gap - 2 * _HALF_DIAGONAL >= r
        else:
            safe = np.ones(grid.shape, dtype=bool)
        iy, ix = np.indices(grid.shape)
        if self.outside_blocked:
            # Every point of cell (ix, iy) is at least this far from the map's edge, in cells.
            edge = np.minimum.reduce([ix, iy, self.width - 1 - ix, self.height - 1 - iy])
            safe &= edge >= r
        if self._footprints:
            c, s, res = self._c, self._s, self._res
            u, v = (ix + 0.5) * res, (iy + 0.5) * res
            x = np.asarray(self._ox + c * u - s * v, dtype=np.float64)
            y = np.asarray(self._oy + s * u + c * v, dtype=np.float64)
            for *_, points in self._footprints:
                gap = _distance_to_polygon(x, y, np.asarray(points)) / res
                safe &= gap - _HALF_DIAGONAL >= r
        return safe

    def hits(self, x: float, y: float) -> bool:
        """Whether a disc of `radius` at (x, y) overlaps a wall, a footprint or the outside."""
        dx, dy = x - self._ox, y - self._oy
        u = (self._c * dx + self._s * dy) / self._res
        v = (self._c * dy - self._s * dx) / self._res
        iu, iv = math.floor(u), math.floor(v)
        if 0 <= iu < self.width and 0 <= iv < self.height and self._safe[iv][iu]:
            return False  # open floor: the common case
        return self._hits_grid(u, v) or self._hits_footprint(x, y)

    def _hits_grid(self, u: float, v: float) -> bool:
        r, width, height = self._r, self.width, self.height
        if self.outside_blocked and (u - r < 0.0 or v - r < 0.0 or u + r > width or v + r > height):
            return True
        r2 = r * r
        for j in range(max(math.floor(v - r), 0), min(math.floor(v + r), height - 1) + 1):
            gap = j - v if v < j else v - j - 1.0 if v > j + 1 else 0.0
            if gap * gap >= r2:
                continue
            half = math.sqrt(r2 - gap * gap)  # half chord: cell i is hit iff its gap to u < half
            first, last = max(math.floor(u - half), 0), min(math.ceil(u + half) - 1, width - 1)
            if first <= last and self._prefix[j][last + 1] > self._prefix[j][first]:
                return True
        return False

    def _hits_footprint(self, x: float, y: float) -> bool:
        r2 = self.radius * self.radius
        for x0, x1, y0, y1, points in self._footprints:
            if x0 < x < x1 and y0 < y < y1 and disc_hits_points(x, y, r2, points):
                return True
        return False


def _distance_to_polygon(
    x: npt.NDArray[np.float64], y: npt.NDArray[np.float64], corners: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Distance from each point to the polygon: 0 inside, else to its nearest edge."""
    best = np.full(x.shape, np.inf)
    for (ax, ay), (bx, by) in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        t = np.clip(((x - ax) * ex + (y - ay) * ey) / length2, 0, 1) if length2 else 0.0
        best = np.minimum(best, np.hypot(x - ax - t * ex, y - ay - t * ey))
    return np.where(point_in_polygon(x, y, corners), 0.0, best)

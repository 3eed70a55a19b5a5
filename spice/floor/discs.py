"""Whether a carrier's disc overlaps the static world: occupancy grid cells and polygons.

The floor's geometry as a carrier of radius r meets it: an occupancy grid
(True = blocked, `blocked[iy, ix]` as in `spice.floor`) and polygons such as
a workstation's gantry footprint. The simulator's contact checks, the error
taxonomy and the strategies' tests all ask these questions; the simulator
asks them through a precompiled `spice.sim.world.StaticWorld`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

__all__ = ["disc_hits_grid", "disc_hits_points", "disc_hits_polygon"]


def disc_hits_grid(
    x: float,
    y: float,
    radius: float,
    blocked: npt.NDArray[np.bool_],
    resolution: float,
    origin: Sequence[float],
    outside_blocked: bool = True,
) -> bool:
    """Whether the disc overlaps a blocked cell of the grid (or, by default, leaves the grid).

    `origin` is (x, y) or (x, y, yaw) of the lower-left corner of cell
    (0, 0), as in `spice.floor.RasterFrame`; cells are closed squares, the
    disc is open (grazing a cell's edge is no contact). Only the cells under
    the disc's bounding box are read, so the cost does not grow with the map.
    """
    dx, dy = x - origin[0], y - origin[1]
    yaw = origin[2] if len(origin) > 2 else 0.0
    if yaw:
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = c * dx + s * dy, c * dy - s * dx
    u, v, r = dx / resolution, dy / resolution, radius / resolution  # in cells
    height, width = blocked.shape
    if outside_blocked and (u - r < 0.0 or v - r < 0.0 or u + r > width or v + r > height):
        return True
    i0, i1 = max(math.floor(u - r), 0), min(math.floor(u + r), width - 1)
    j0, j1 = max(math.floor(v - r), 0), min(math.floor(v + r), height - 1)
    if i0 > i1 or j0 > j1:
        return False  # wholly off the grid, and off-grid counts as free
    window = blocked[j0 : j1 + 1, i0 : i1 + 1]
    if not window.any():
        return False  # the common case: open floor, nothing more to do
    # Row by row, the cells under the disc are one interval: those whose gap to u is less than
    # the half chord at that row's nearest v. Python lists beat numpy on ~10 x 10 cells.
    r2 = r * r
    for j, row in enumerate(window.tolist(), start=j0):
        gap = j - v if v < j else v - j - 1.0 if v > j + 1 else 0.0
        if gap * gap < r2:
            half = math.sqrt(r2 - gap * gap)
            first, last = max(math.floor(u - half), i0), min(math.ceil(u + half) - 1, i1)
            if first <= last and True in row[first - i0 : last - i0 + 1]:
                return True
    return False


def disc_hits_polygon(x: float, y: float, radius: float, corners: npt.ArrayLike) -> bool:
    """Whether the disc overlaps the polygon `corners` (N x 2, e.g. a workstation's 4 corners).

    It does when its centre is inside (even-odd rule) or an edge passes closer
    than `radius`. Plain floats: for a handful of corners this is several times
    faster than numpy. A list of (x, y) pairs is used as it is, anything else
    goes through numpy first.
    """
    points = corners if isinstance(corners, list) else np.asarray(corners, np.float64).tolist()
    return disc_hits_points(x, y, radius * radius, points)


def disc_hits_points(x: float, y: float, r2: float, points: list[list[float]]) -> bool:
    """`disc_hits_polygon` for corners given as a list of [x, y] and the squared radius."""
    inside = False
    px, py = points[-1]
    for qx, qy in points:
        ex, ey, wx, wy = qx - px, qy - py, x - px, y - py
        # Nearest point of the edge: the projection's parameter t clamped into [0, 1].
        dot = wx * ex + wy * ey
        if dot <= 0.0:
            nx, ny = wx, wy
        else:
            length2 = ex * ex + ey * ey
            if dot >= length2:
                nx, ny = x - qx, y - qy
            else:
                t = dot / length2
                nx, ny = wx - t * ex, wy - t * ey
        if nx * nx + ny * ny < r2:
            return True
        if (py > y) != (qy > y) and x < px + (y - py) * ex / ey:
            inside = not inside
        px, py = qx, qy
    return inside

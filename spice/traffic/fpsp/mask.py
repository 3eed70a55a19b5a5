"""The prioritised part of the FPSP costmap, and the straight-line planner (report 4.4.4).

"The obstacle points of a higher priority robot are calculated using the
poses of the current plan of this robot and expanding cost around all these
by 0.35 m. Furthermore, a circle of obstacle points is added around all
robots no matter the priority of these ... a filled-in circle with a radius
of 0.25 m." `prioritised_mask` rasterises exactly that, with numpy:

- each path is sampled at half-cell spacing (so a path given by sparse
  waypoints, e.g. a straight line, is covered between them), the samples
  are moved to the centres of their cells and deduplicated;
- every such cell, and every other robot's cell, stamps a precomputed disk
  stencil: the cells whose centres lie within the radius of its centre.

Marking around cell centres is what a Nav2 costmap layer does with obstacle
points. FPSP paths run through cell centres, so for them it is exact; for any
other point the disk is off by at most half a cell diagonal (0.035 m).

The straight-line planner drives through a workstation, entry to
processing pose to exit, where the costmap is lethal: it interpolates
linearly and ignores the costmap (report 3.4 and 4.4.4).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from functools import cache

import numpy as np
import numpy.typing as npt

from spice.floor import RasterFrame

__all__ = [
    "PLAN_RADIUS",
    "ROBOT_DISK_RADIUS",
    "Path",
    "Point",
    "disk_stencil",
    "prioritised_mask",
    "sample_path",
    "straight_line",
]

Point = tuple[float, float]
"""A world point (x, y) in metres."""
Path = tuple[Point, ...]
"""A path as world points, start first."""

#: Lethal margin around every pose of a higher-priority plan (report 4.4.4).
PLAN_RADIUS = 0.35
#: Lethal disk around every other carrier, whatever its priority (report 4.4.4).
ROBOT_DISK_RADIUS = 0.25


def prioritised_mask(
    costmap: RasterFrame,
    higher_plans: Iterable[npt.ArrayLike],
    other_robots_xy: npt.ArrayLike,
    plan_radius: float = PLAN_RADIUS,
    robot_radius: float = ROBOT_DISK_RADIUS,
) -> npt.NDArray[np.bool_]:
    """Cells (`[iy, ix]`, the costmap's shape) that the higher plans and other robots make lethal.

    `higher_plans` are the current remaining paths of the higher-priority
    carriers (each N x 2, or a sequence of points); `other_robots_xy` the
    positions of every other carrier (K x 2). Only the dynamic cells: the
    static lethal cells are the costmap's.
    """
    mask = np.zeros(costmap.shape, dtype=np.bool_)
    lines = [np.asarray(path, dtype=np.float64).reshape(-1, 2) for path in higher_plans]
    if lines:
        from spice.traffic.fpsp.stamp_kernel import stamp_paths  # numba loads only when FPSP plans

        ox, oy, yaw = costmap.origin
        frame = np.array([ox, oy, math.cos(yaw), math.sin(yaw), costmap.resolution])
        bounds = np.cumsum([0, *(len(line) for line in lines)])
        dx, dy = disk_stencil(round(plan_radius / costmap.resolution, 9))
        # The kernel samples each path as `sample_path` does, every half cell.
        stamp_paths(mask, np.concatenate(lines), bounds, costmap.resolution / 2, frame, dx, dy)
    robots = np.asarray(other_robots_xy, dtype=np.float64).reshape(-1, 2)
    _stamp(mask, costmap, robots, robot_radius)
    return mask


def sample_path(path: npt.ArrayLike, spacing: float) -> npt.NDArray[np.float64]:
    """The path's points and points between them at most `spacing` apart (M x 2)."""
    points = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(points) < 2:
        return points
    steps = np.diff(points, axis=0)
    pieces = np.maximum(1, np.ceil(np.hypot(steps[:, 0], steps[:, 1]) / spacing)).astype(np.int64)
    segment = np.repeat(np.arange(len(steps)), pieces)
    first = np.repeat(np.cumsum(pieces) - pieces, pieces)
    fraction = (np.arange(int(pieces.sum())) - first) / pieces[segment]
    between = points[segment] + fraction[:, None] * steps[segment]
    return np.concatenate([between, points[-1:]])


@cache
def disk_stencil(radius_cells: float) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """(dx, dy) offsets of the cells whose centres lie within `radius_cells` of a cell's centre."""
    reach = math.floor(radius_cells)
    dy, dx = np.mgrid[-reach : reach + 1, -reach : reach + 1]
    inside = dx * dx + dy * dy <= radius_cells * radius_cells + 1e-9
    return dx[inside].astype(np.int64), dy[inside].astype(np.int64)


def _stamp(
    mask: npt.NDArray[np.bool_],
    frame: RasterFrame,
    points: npt.NDArray[np.float64],
    radius: float,
) -> None:
    """Mark in `mask` the disk of `radius` metres around the cell of every point."""
    if len(points) == 0:
        return
    from spice.traffic.fpsp.stamp_kernel import stamp_disks  # numba loads only when FPSP plans

    ix, iy = frame.world_to_cell(points[:, 0], points[:, 1])
    dx, dy = disk_stencil(round(radius / frame.resolution, 9))
    stamp_disks(mask, ix, iy, dx, dy)


def straight_line(a_xy: Point, b_xy: Point, spacing: float = 0.05) -> Path:
    """Points from `a_xy` to `b_xy` in equal steps of at most `spacing`, both ends exact.

    The report's straight-line planner: linear interpolation, no costmap.
    The same two points give a path of those two points.
    """
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be a positive number of metres, not {spacing}")
    (ax, ay), (bx, by) = a_xy, b_xy
    pieces = max(1, math.ceil(math.hypot(bx - ax, by - ay) / spacing - 1e-9))
    inner = tuple(
        (ax + (bx - ax) * k / pieces, ay + (by - ay) * k / pieces) for k in range(1, pieces)
    )
    return ((float(ax), float(ay)), *inner, (float(bx), float(by)))

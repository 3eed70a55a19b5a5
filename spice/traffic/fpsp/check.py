"""An independent oracle for FPSP paths: does a path stay off lethal cells?

Written apart from the planner, its graph and its masks, as plainly as
possible (STYLE: independent oracles), so that tests can trust it to judge
any path. A path is clear when every point of it, and every point of the
straight segments between consecutive points (sampled at a quarter cell),
lies on the map in a cell that is not lethal. The segments are cut into an
odd number of steps, so a diagonal step between two cells is never sampled
exactly at its midpoint, the corner it passes through: it touches the two
cells beside it only in that point.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import numpy.typing as npt

from spice.floor import RasterFrame

__all__ = ["path_is_clear"]


def path_is_clear(
    path: npt.ArrayLike,
    lethal_mask: npt.ArrayLike,
    frame: RasterFrame,
    *,
    exempt_ends: bool = False,
) -> bool:
    """Whether `path` (N x 2 world points) never enters a `lethal_mask[iy, ix]` cell of `frame`.

    With `exempt_ends` the cells of the first and last point may be lethal
    (FPSP exempts its start and goal cells from the static costmap).
    """
    lethal = np.asarray(lethal_mask, dtype=bool)
    points = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(points) == 0:
        return True
    height, width = lethal.shape
    ends = {_cell(frame, points[0]), _cell(frame, points[-1])} if exempt_ends else set()
    samples = [points[0]]
    for a, b in itertools.pairwise(points):
        steps = 2 * math.ceil(math.dist(a, b) / (frame.resolution / 4) / 2) + 1
        samples.extend(a + (b - a) * k / steps for k in range(1, steps + 1))
    for point in samples:
        ix, iy = _cell(frame, point)
        if not (0 <= ix < width and 0 <= iy < height):
            return False
        if lethal[iy, ix] and (ix, iy) not in ends:
            return False
    return True


def _cell(frame: RasterFrame, point: npt.NDArray[np.float64]) -> tuple[int, int]:
    ix, iy = frame.world_to_cell(point[0], point[1])
    return int(ix), int(iy)

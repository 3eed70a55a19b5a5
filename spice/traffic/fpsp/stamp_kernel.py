"""The prioritised mask's stamps (`mask.prioritised_mask`) as compiled loops (numba).

A disk stencil is set around the cell of every other robot and of every sample
of every higher plan; the samples are `mask.sample_path`'s (each step cut into
equal pieces of at most half a cell, then the last vertex) and the cells
`RasterFrame.world_to_cell`'s, the same operations on the same doubles, so the
mask is the one numpy made (`tests/traffic/test_fpsp_kernel.py` compares).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["stamp_disks", "stamp_paths"]


@njit(cache=True)
def stamp_disks(
    mask: np.ndarray, ix: np.ndarray, iy: np.ndarray, dx: np.ndarray, dy: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Set `mask[iy + dy, ix + dx]` for every cell (ix, iy) and stencil offset on the grid."""
    height, width = mask.shape
    for p in range(ix.shape[0]):
        for k in range(dx.shape[0]):
            x, y = ix[p] + dx[k], iy[p] + dy[k]
            if 0 <= x < width and 0 <= y < height:
                mask[y, x] = True


@njit(cache=True)
def stamp_paths(
    mask: np.ndarray,
    vertices: np.ndarray,
    bounds: np.ndarray,
    spacing: float,
    frame: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Stamp the stencil at the cell of every sample of every path: `mask.sample_path`'s
    points (each step cut into equal pieces of at most `spacing`, then the last vertex).

    Path p is `vertices[bounds[p]:bounds[p + 1]]`; `frame` is (origin x, origin y,
    cos yaw, sin yaw, resolution), the cells as `RasterFrame.world_to_cell` finds them.
    """
    ox, oy, c, s, res = frame[0], frame[1], frame[2], frame[3], frame[4]
    height, width = mask.shape
    for p in range(bounds.shape[0] - 1):
        first, last = bounds[p], bounds[p + 1]
        for v in range(first, last):
            x0, y0 = vertices[v, 0], vertices[v, 1]
            if v + 1 < last:
                sx, sy = vertices[v + 1, 0] - x0, vertices[v + 1, 1] - y0
                pieces = max(1, math.ceil(math.hypot(sx, sy) / spacing))
            else:
                sx, sy, pieces = 0.0, 0.0, 1
            for t in range(pieces):
                if v + 1 < last:
                    fraction = t / pieces
                    x, y = x0 + fraction * sx, y0 + fraction * sy
                else:
                    x, y = x0, y0
                ex, ey = x - ox, y - oy
                ix = math.floor((c * ex + s * ey) / res)
                iy = math.floor((-s * ex + c * ey) / res)
                for k in range(dx.shape[0]):
                    cx, cy = ix + dx[k], iy + dy[k]
                    if 0 <= cx < width and 0 <= cy < height:
                        mask[cy, cx] = True

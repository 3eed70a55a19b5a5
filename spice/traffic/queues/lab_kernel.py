"""The lab's queue point search (`lab_field.LabQueueFloor.step`) as compiled loops.

The lab's code scanned a window of 24 x 24 cells per point and took, cell by
cell, the largest of its layers' costs. In numpy that is some fifty array calls
per point and update; here it is one call of integer loops for every point of
the floor. Integer costs make it exact: the same cells as the numpy version
(`tests/traffic/test_lab_queues.py` compares them).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["lab_cheapest_cells"]


@njit(cache=True)
def lab_cheapest_cells(
    statics: np.ndarray,
    viable: np.ndarray,
    at: np.ndarray,
    station: np.ndarray,
    own: np.ndarray,
    robots: np.ndarray,
    robot_id: np.ndarray,
    lanes: np.ndarray,
    lane_id: np.ndarray,
    carrier_rings: np.ndarray,
    queue_rings: np.ndarray,
    reach: int,
) -> np.ndarray:  # pragma: no cover - compiled
    """The cell each point moves to, (N, 2) of (ix, iy).

    Point n stands at cell `at[n]` and belongs to the field `statics[station[n]]`;
    the points of a station are contiguous and in queue order, and each repels
    the later ones of its station from the cell it moved to. `own[n]` is the
    carrier holding point n (-1: none): neither it (`robots`, cells with ids
    `robot_id`) nor its plan (`lanes`, the repulsion grids with ids `lane_id`)
    repel that point. The ring tables give the cost at each chessboard distance
    (the last entry for every distance beyond).
    """
    n_points = at.shape[0]
    height, width = viable.shape
    far = carrier_rings.shape[0] - 1
    out = at.copy()
    first = 0
    for n in range(n_points):
        if n > 0 and station[n] != station[n - 1]:
            first = n
        x0, y0 = at[n, 0], at[n, 1]
        # The lab's window: x and y from -range to range - 1, inside the map but for its
        # first row and column (the lab's bounds test was `> 0`).
        xa, xb = max(x0 - reach, 1), min(x0 + reach, width)
        ya, yb = max(y0 - reach, 1), min(y0 + reach, height)
        if xa >= xb or ya >= yb:
            continue
        best_x, best_y, best_cost = -1, -1, 1 << 30
        for x in range(xa, xb):
            for y in range(ya, yb):
                if not viable[y, x]:
                    cost = 256
                else:
                    cost = statics[station[n], y, x]
                    for r in range(robots.shape[0]):
                        if robot_id[r] != own[n]:
                            k = min(max(abs(x - robots[r, 0]), abs(y - robots[r, 1])), far)
                            cost = max(cost, carrier_rings[k])
                    for lane in range(lanes.shape[0]):
                        if lane_id[lane] != own[n]:
                            cost = max(cost, lanes[lane, y, x])
                    for q in range(first, n):
                        k = min(max(abs(x - out[q, 0]), abs(y - out[q, 1])), far)
                        cost = max(cost, queue_rings[k])
                    cost = min(cost, 255)
                # The lab scanned x outer, y inner and kept the last of equal costs.
                if cost <= best_cost:
                    best_x, best_y, best_cost = x, y, cost
        if best_cost < 256:
            out[n, 0], out[n, 1] = best_x, best_y
    return out

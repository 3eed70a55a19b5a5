"""The lab's queue point search in numpy, as it was before it was compiled (issue 21).

The oracle of `spice.traffic.queues.lab_kernel`: `step` is `LabQueueFloor.step` as
it was written, window by window in numpy (`test_lab_queues.py` compares them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from spice.floor import Pose2D
from spice.traffic.queues.lab_field import _RANGE, LAB_SLOPES, LabQueueFloor, _Station, ring_cost


def step(
    self: LabQueueFloor,
    points: Mapping[str, Sequence[Pose2D]],
    carriers: Mapping[str, tuple[float, float]],
    paths: Mapping[str, npt.ArrayLike],
    queued: Mapping[tuple[str, int], str],
) -> dict[str, tuple[Pose2D, ...]]:
    """`LabQueueFloor.step` in numpy."""
    robots = {c: self._cell(x, y) for c, (x, y) in sorted(carriers.items())}
    lanes = {c: _plan_cost(self, p) for c, p in sorted(paths.items())}
    out: dict[str, tuple[Pose2D, ...]] = {}
    for ws in sorted(points):
        st = self.stations[ws]
        placed: list[tuple[int, int]] = []
        moved = []
        for slot, p in enumerate(points[ws]):
            own = queued.get((ws, slot))
            cell = _cheapest(self, st, self._cell(p.x, p.y), robots, lanes, own, placed)
            placed.append(cell)
            moved.append(self._pose(st, cell))
        out[ws] = tuple(moved)
    return out


def _plan_cost(self: LabQueueFloor, path: npt.ArrayLike) -> npt.NDArray[np.int64]:
    xy = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    ix, iy = self.frame.world_to_cell(xy[:, 0], xy[:, 1])
    height, width = self.viable.shape
    on = (ix >= 0) & (ix < width) & (iy >= 0) & (iy < height)
    if not on.any():
        return np.zeros(self.viable.shape, dtype=np.int64)
    cells = np.zeros(self.viable.shape, dtype=bool)
    cells[iy[on], ix[on]] = True
    rings = ndimage.distance_transform_cdt(~cells, metric="chessboard")
    return ring_cost(rings, LAB_SLOPES["plan"])


def _cheapest(
    self: LabQueueFloor,
    st: _Station,
    at: tuple[int, int],
    robots: Mapping[str, tuple[int, int]],
    lanes: Mapping[str, npt.NDArray[np.int64]],
    own: str | None,
    placed: Sequence[tuple[int, int]],
) -> tuple[int, int]:
    height, width = st.static.shape
    x0, y0 = at
    # The lab's window: x and y from -range to range - 1, inside the map but for its
    # first row and column (the lab's bounds test was `> 0`).
    xa, xb = max(x0 - _RANGE, 1), min(x0 + _RANGE, width)
    ya, yb = max(y0 - _RANGE, 1), min(y0 + _RANGE, height)
    if xa >= xb or ya >= yb:
        return at
    gy, gx = np.mgrid[ya:yb, xa:xb]
    cost = st.static[ya:yb, xa:xb].copy()
    for c, (rx, ry) in robots.items():
        if c != own:
            k = np.maximum(np.abs(gx - rx), np.abs(gy - ry))
            np.maximum(cost, ring_cost(k, LAB_SLOPES["carrier"]), out=cost)
    for c, lane in lanes.items():
        if c != own:
            np.maximum(cost, lane[ya:yb, xa:xb], out=cost)
    for qx, qy in placed:
        k = np.maximum(np.abs(gx - qx), np.abs(gy - qy))
        np.maximum(cost, ring_cost(k, LAB_SLOPES["queue"]), out=cost)
    np.minimum(cost, 255, out=cost)
    ok = self.viable[ya:yb, xa:xb]
    if not ok.any():
        return at
    # The lab scanned x outer, y inner and kept the last of equal costs (`>=`).
    order_cost = np.where(ok, cost, 256).T  # (x, y): row-major is the lab's scan
    flat = order_cost.ravel()
    best = int(np.flatnonzero(flat == flat.min())[-1])
    bx, by = divmod(best, yb - ya)
    return xa + bx, ya + by

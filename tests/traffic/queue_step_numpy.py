"""The numpy formulation of the queue points' update: the oracle of the compiled kernel.

This is `spice.traffic.queues.step.advance` as it was written in numpy before the
search was compiled (issue 21), and `Traffic.of` as it cut every path in one
batch. The kernel must give the same doubles, bit for bit, so the two are
compared on random floors and traffic (`test_queue_kernel.py`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache

import numpy as np
import numpy.typing as npt

from spice.floor import RasterFrame
from spice.traffic.queues.params import QueueFieldParams
from spice.traffic.queues.potentials import inverse_length2, point_distances, repulsive
from spice.traffic.queues.traffic import Points, Traffic, _straight_through, as_points

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


def advance(
    statics: FloatArray,
    frame: RasterFrame,
    params: QueueFieldParams,
    xy: FloatArray,
    group: IntArray,
    fixed: FloatArray,
    traffic: Traffic,
    reach: float,
) -> FloatArray:
    """The new positions (N, 2) of the points `xy` (N, 2), moving in that order.

    `statics` is (G, H, W): the static potential of each group's field, all on
    `frame`; `group[n]` is point n's field, the points of a group contiguous;
    `fixed` are queue points that stay put (K, 2) but still repel; `traffic`
    tags each carrier and path with the group it is headed to (-1: none). A
    point that reaches no allowed cell stays.
    """
    cells, costs, bounds, here, point = _candidates(statics, frame, xy, group, reach)
    # Carriers and paths stay put during the update: one evaluation for all candidates.
    costs = costs + traffic.repulsion(cells, point, params, xy, group, reach)
    moved = xy.copy()
    starts = np.flatnonzero(np.diff(group, prepend=-1))
    for a, b in zip(starts.tolist(), [*starts[1:].tolist(), len(xy)], strict=True):
        # The other groups' points where they are now: already moved, or still to move.
        others = np.concatenate([fixed, moved[:a], moved[b:]])
        rows = slice(int(bounds[a]), int(bounds[b]))
        moved[a:b] = _settle(
            cells[rows],
            costs[rows],
            bounds[a : b + 1] - bounds[a],
            here[a:b],
            xy[a:b],
            others,
            params,
        )
    return moved


def _settle(
    cells: FloatArray,
    costs: FloatArray,
    bounds: IntArray,
    here: list[int],
    xy: FloatArray,
    others: FloatArray,
    params: QueueFieldParams,
) -> FloatArray:
    """One group's points moved one by one, each seeing the others where they are now.

    Column j of `push` and `near` says how point j bears on every candidate:
    first from where it was, then, once it has moved, from where it went (for
    the candidates of the points after it, the only ones still to choose).
    """
    distance = point_distances(cells, np.concatenate([others, xy]))
    body = 2 * params.carrier_radius  # a queue point holds a carrier, or will
    push = repulsive(distance - body, params.queue_repulsion, params.queue_influence)
    near: BoolArray = np.asarray(distance < params.min_gap)
    f, n = len(others), len(xy)
    costs = costs + push[:, :f].sum(axis=1)
    crowded: BoolArray = np.asarray(near[:, :f].any(axis=1))
    push, near = push[:, f:], near[:, f:]
    moved = xy.copy()
    for i in range(n):
        mine = slice(int(bounds[i]), int(bounds[i + 1]))
        seen = [j for j in range(n) if j != i]
        cost = costs[mine] + push[mine][:, seen].sum(axis=1)
        blocked = crowded[mine] | near[mine][:, seen].any(axis=1)
        if here[i] >= 0:
            blocked[here[i]] = False  # staying put cannot bring two points closer
        cost[blocked] = np.inf
        best = int(np.argmin(cost)) if len(cost) else -1  # the first minimum in row-major order
        if best >= 0 and math.isfinite(cost[best]) and best != here[i]:
            moved[i] = cells[mine][best]
            later = slice(int(bounds[i + 1]), None)
            gap = point_distances(cells[later], moved[i : i + 1])[:, 0]
            push[later, i] = repulsive(gap - body, params.queue_repulsion, params.queue_influence)
            near[later, i] = gap < params.min_gap
    return moved


def _candidates(
    statics: FloatArray, frame: RasterFrame, xy: FloatArray, group: IntArray, reach: float
) -> tuple[FloatArray, FloatArray, IntArray, list[int], IntArray]:
    """The valid cell centres within `reach` of each point (row of `xy`).

    Returns all candidates' centres (M, 2) point by point, each point's in
    row, column order; their static potentials; the bounds of each point's
    run (N + 1); the index within its run of each point's own cell (-1 if
    that is none, e.g. when the point is not at a cell centre); and the point
    each candidate belongs to.
    """
    height, width = statics.shape[1:]
    # A cell centre within R cells of a point lies less than R + 1/2 columns (rows) from
    # the point's own cell, wherever in that cell the point is; and no farther than the
    # grid is wide, so a long dt does not build a huge stencil.
    k = math.ceil(reach / frame.resolution + 0.5) - 1
    dy, dx, centre = _stencil(min(max(k, 0), max(height, width)))
    u, v = frame.world_to_raster(xy[:, 0], xy[:, 1])
    ix, iy = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
    cols, rows = ix[:, None] + dx, iy[:, None] + dy  # (N, C)
    du, dv = cols + 0.5 - u[:, None], rows + 0.5 - v[:, None]
    ok = du * du + dv * dv <= (reach / frame.resolution) ** 2 + 1e-9
    ok &= (cols >= 0) & (cols < width) & (rows >= 0) & (rows < height)
    point, slot = np.nonzero(ok)
    col, row = cols[ok], rows[ok]
    static = statics[group[point], row, col]
    valid = np.isfinite(static)
    point, slot, static, col, row = point[valid], slot[valid], static[valid], col[valid], row[valid]
    cx, cy = frame.cell_to_world(col, row)
    bounds = np.searchsorted(point, np.arange(len(xy) + 1))
    here = [-1] * len(xy)
    for at in np.flatnonzero(slot == centre).tolist():
        here[int(point[at])] = at - int(bounds[point[at]])
    return np.column_stack([cx, cy]), static, bounds, here, point


@cache
def _stencil(k: int) -> tuple[IntArray, IntArray, int]:
    """Row and column offsets of the (2k + 1)^2 square, row-major, and its centre's index."""
    dy, dx = (offset.ravel() for offset in np.mgrid[-k : k + 1, -k : k + 1])
    dy.flags.writeable = dx.flags.writeable = False
    return dy, dx, len(dx) // 2


def traffic_of(
    carriers: Points,
    paths: Sequence[Points],
    carrier_group: Sequence[int] = (),
    path_group: Sequence[int] = (),
) -> Traffic:
    """`Traffic.of` as it was: every path cut in one batch, not path by path."""
    cls = Traffic
    xy = as_points(carriers)
    groups = np.asarray(carrier_group, dtype=np.int64) if len(carrier_group) else None
    tags = np.full(len(xy), -1, dtype=np.int64) if groups is None else groups
    lines = [as_points(path) for path in paths]
    labels = list(path_group) if len(path_group) else [-1] * len(lines)
    kept = [(line, label) for line, label in zip(lines, labels, strict=True) if len(line)]
    if not kept:
        none = np.empty(0, dtype=np.int64)
        return cls(xy, tags, np.empty((5, 0)), none, none, np.empty((4, 0)))
    # A lone pose is a path too: a zero-length segment from itself to itself.
    lines = [line if len(line) > 1 else np.concatenate([line, line]) for line, _ in kept]
    vertices = np.concatenate(lines)
    path = np.repeat(np.arange(len(lines)), [len(line) for line in lines])
    keep = ~_straight_through(vertices, path)
    vertices, path = vertices[keep], path[keep]
    link = path[1:] == path[:-1]  # segment v, from vertex v to v + 1 of the same path
    starts, ends, owner = vertices[:-1][link], vertices[1:][link], path[:-1][link]
    box = np.concatenate([np.minimum(starts, ends).T, np.maximum(starts, ends).T])
    ux, uy = (ends - starts).T
    segments = np.stack([starts[:, 0], starts[:, 1], ux, uy, inverse_length2(ux, uy)])
    segment_group = np.array([label for _, label in kept], dtype=np.int64)[owner]
    return cls(xy, tags, segments, owner, segment_group, box)

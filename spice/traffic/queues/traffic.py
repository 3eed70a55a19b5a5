"""The moving repulsors of the dynamic queue points: carriers, their paths, queue points.

Report 4.5.2 refreshes these at 3 Hz. One `Traffic` holds one update's
carriers and paths as arrays: paths cut into segments (the poses inside
straight runs dropped) with their bounding boxes. The repulsion at the few
cells the queue points can reach then costs a handful of numpy calls: each
cell is measured only against the segments whose box comes near its point,
all such (cell, segment) pairs in one flat batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spice.traffic.queues.params import QueueFieldParams
from spice.traffic.queues.potentials import (
    inverse_length2,
    point_distances,
    repulsive,
    segment_distances,
)

__all__ = ["PathPieces", "Points", "Traffic", "as_points", "path_pieces", "peer_repulsion"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
Points = npt.ArrayLike
"""Positions: an (n, 2) array of metres or a sequence of (x, y) pairs; may be empty."""


def as_points(points: Points) -> FloatArray:
    """`points` as an (n, 2) float array."""
    return np.asarray(points, dtype=np.float64).reshape(-1, 2)


@dataclass(frozen=True, eq=False)
class Traffic:
    """Carriers (K, 2) and the segments of their paths, segment s of path `owner[s]`.

    `carrier_group[k]` and `segment_group[s]` name the group (workstation) the
    carrier, or the path's carrier, is headed to, -1 for none: a carrier does
    not repel the queue points of its own group. `box` is (4, S): each
    segment's bounding box as rows min x, min y, max x, max y.
    """

    carriers: FloatArray
    carrier_group: IntArray
    segments: FloatArray
    """(5, S): start x, start y, direction x, direction y, 1 / length^2 (0 if none)."""
    owner: IntArray
    segment_group: IntArray
    box: FloatArray

    @classmethod
    def of(
        cls,
        carriers: Points,
        paths: Sequence[Points],
        carrier_group: Sequence[int] = (),
        path_group: Sequence[int] = (),
    ) -> Traffic:
        """Arrays from carrier positions and paths, each an (N, 2) polyline (N >= 1).

        Groups default to -1 (repel every queue point). Poses in the middle of
        a straight run are dropped (a grid planner's path has one every cell):
        the distance to the polyline stays the same, to rounding, and the
        repulsion costs a fraction.
        """
        lines = [as_points(path) for path in paths]
        labels = list(path_group) if len(path_group) else [-1] * len(lines)
        kept = [(line, label) for line, label in zip(lines, labels, strict=True) if len(line)]
        pieces = [path_pieces(line) for line, _ in kept]
        return cls.of_pieces(carriers, pieces, carrier_group, [label for _, label in kept])

    @classmethod
    def of_pieces(
        cls,
        carriers: Points,
        pieces: Sequence[PathPieces],
        carrier_group: Sequence[int] = (),
        path_group: Sequence[int] = (),
    ) -> Traffic:
        """`of`, from paths already cut into segments (`path_pieces`, kept while a plan lasts)."""
        xy = as_points(carriers)
        groups = np.asarray(carrier_group, dtype=np.int64) if len(carrier_group) else None
        tags = np.full(len(xy), -1, dtype=np.int64) if groups is None else groups
        if not pieces:
            none = np.empty(0, dtype=np.int64)
            return cls(xy, tags, np.empty((5, 0)), none, none, np.empty((4, 0)))
        labels = list(path_group) if len(path_group) else [-1] * len(pieces)
        segments = np.concatenate([piece.segments for piece in pieces], axis=1)
        box = np.concatenate([piece.box for piece in pieces], axis=1)
        owner = np.repeat(np.arange(len(pieces)), [piece.segments.shape[1] for piece in pieces])
        segment_group = np.array(labels, dtype=np.int64)[owner]
        return cls(xy, tags, segments, owner, segment_group, box)

    def with_carriers(self, carriers: Points, carrier_group: Sequence[int]) -> Traffic:
        """The same paths with these carriers (their positions change every update; the
        paths only with a new plan)."""
        return Traffic(
            as_points(carriers),
            np.asarray(carrier_group, dtype=np.int64).reshape(-1),
            self.segments,
            self.owner,
            self.segment_group,
            self.box,
        )

    def repulsion(
        self,
        cells: FloatArray,
        cell_point: IntArray,
        params: QueueFieldParams,
        around: FloatArray,
        around_group: IntArray,
        radius: float,
    ) -> FloatArray:
        """U_rep of carriers and paths at `cells` (M, 2), summed over each (Choset).

        Cell m lies within `radius` of point `cell_point[m]` of `around` (N, 2),
        the cells of each point contiguous and in point order; it ignores the
        carriers and paths headed to that point's group. A segment whose box
        lies farther from a point's than that plus the paths' reach cannot act
        on its cells, so only the (cell, segment) pairs that can are measured.
        """
        body = 2 * params.carrier_radius  # each is a carrier's disc: two radii of clearance
        total = np.zeros(len(cells))
        cell_group = around_group[cell_point]
        if len(self.carriers) and params.carrier_repulsion and len(cells):
            gap = point_distances(cells, self.carriers) - body
            push = repulsive(gap, params.carrier_repulsion, params.carrier_influence)
            push[self.carrier_group == cell_group[:, None]] = 0.0
            total += push.sum(axis=1)
        if not (len(self.owner) and params.path_repulsion and len(cells)):
            return total
        cell, segment = self._pairs(cell_point, around, around_group, radius, params)
        if not len(cell):
            return total
        ax, ay, ux, uy, inverse = self.segments[:, segment]
        dist = segment_distances(cells[cell, 0], cells[cell, 1], ax, ay, ux, uy, inverse)
        owner = self.owner[segment]
        runs = np.flatnonzero(
            np.concatenate([[True], (cell[1:] != cell[:-1]) | (owner[1:] != owner[:-1])])
        )
        gap = np.minimum.reduceat(dist, runs) - body  # each cell's clearance to each path
        push = repulsive(gap, params.path_repulsion, params.path_influence)
        return np.asarray(total + np.bincount(cell[runs], weights=push, minlength=len(cells)))

    def _pairs(
        self,
        cell_point: IntArray,
        around: FloatArray,
        around_group: IntArray,
        radius: float,
        params: QueueFieldParams,
    ) -> tuple[IntArray, IntArray]:
        """The (cell, segment) pairs worth measuring: cell by cell, each cell's segments
        in order (so path by path), every cell with the segments near its point."""
        margin = radius + params.path_influence + 2 * params.carrier_radius
        (x0, y0), (x1, y1) = (around - margin).T, (around + margin).T
        box = self.box
        near = (box[0] <= x1[:, None]) & (box[2] >= x0[:, None])  # (N, S)
        near &= (box[1] <= y1[:, None]) & (box[3] >= y0[:, None])
        near &= self.segment_group != around_group[:, None]  # not paths headed to the group
        point, felt = np.nonzero(near)  # point by point, segments in order
        n = len(around)
        first_cell = np.searchsorted(cell_point, np.arange(n + 1))
        cells_of, felt_of = np.diff(first_cell), np.bincount(point, minlength=n)
        first_felt = np.cumsum(felt_of) - felt_of
        # Point p's block is its cells x its segments, cell-major: k -> (k // s, k % s).
        size = cells_of * felt_of
        block = np.repeat(np.arange(n), size)
        k = np.arange(int(size.sum())) - np.repeat(np.cumsum(size) - size, size)
        width = felt_of[block]
        cell = first_cell[block] + k // width
        return cell, felt[first_felt[block] + k % width]


@dataclass(frozen=True, eq=False)
class PathPieces:
    """One path cut into segments: `Traffic.segments` and `Traffic.box` of it alone."""

    segments: FloatArray
    box: FloatArray


def path_pieces(path: Points) -> PathPieces:
    """The segments of one polyline of at least one pose, straight runs merged.

    A lone pose is a path too: a zero-length segment from itself to itself.
    Cutting paths one by one gives what cutting them together does: a vertex
    only merges with its own path's neighbours.
    """
    line = as_points(path)
    if len(line) == 1:
        line = np.concatenate([line, line])
    vertices = line[~_straight_through(line, np.zeros(len(line), dtype=np.int64))]
    starts, ends = vertices[:-1], vertices[1:]
    box = np.concatenate([np.minimum(starts, ends).T, np.maximum(starts, ends).T])
    ux, uy = (ends - starts).T
    segments = np.stack([starts[:, 0], starts[:, 1], ux, uy, inverse_length2(ux, uy)])
    return PathPieces(segments, box)


def _straight_through(vertices: FloatArray, path: IntArray) -> npt.NDArray[np.bool_]:
    """Vertices strictly inside a straight run of their path: same direction in and out."""
    inner = np.zeros(len(vertices), dtype=np.bool_)
    step = vertices[1:] - vertices[:-1]
    d_in, d_out = step[:-1], step[1:]
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    dot = d_in[:, 0] * d_out[:, 0] + d_in[:, 1] * d_out[:, 1]
    # |cross| is |d_in| |d_out| sin(angle): 1e-12 m^2 is rounding for steps of a cell or more.
    inner[1:-1] = (path[:-2] == path[2:]) & (dot > 0) & (np.abs(cross) <= 1e-12)
    return inner


def peer_repulsion(cells: FloatArray, peers: FloatArray, params: QueueFieldParams) -> FloatArray:
    """U_rep of queue points `peers` (P, 2) at `cells` (M, 2), summed over them."""
    gap = point_distances(cells, peers) - 2 * params.carrier_radius
    return np.asarray(repulsive(gap, params.queue_repulsion, params.queue_influence).sum(axis=1))

"""The FPSP search graph: 8-connected 0.05 m cells weighted by the costmap (report 4.4.4).

A step between neighbouring cells u and v costs its length (one cell, or
sqrt 2 cells diagonally, in metres) times ``1 + (c_u + c_v) / (2 * COST_SCALE)``
with c the costmap values. COST_SCALE 62.5 is Nav2 NavFn's weighting: a step
there costs ``neutral 50 + factor 0.8 * c = 50 * (1 + c / 62.5)``. Averaging
the two cells makes the graph symmetric, so one Dijkstra from a goal gives
every cell's distance *to* it.

Nodes are the open cells and the lethal cells next to them, numbered in
raster order; the graph holds every 8-neighbour pair of nodes, lethal or
not, and a search skips closed nodes. That lets a planner exempt single
cells (a start or goal on a lethal footprint's edge) without a new graph.

`CostGraph.field(goal)` is the distance of every cell to `goal` over the
statically passable cells (plus the goal itself), with scipy's C Dijkstra,
cached per goal: the costmap does not change during a run, a shop floor has
few distinct goals (entries, queue points, parking cells), and the field
gives both the cheapest static path (often the answer, see `search`)
and the answer to "is there an unconstrained path" (the wait condition).
`CostGraph.near_field(goal, start)` is the same field grown only as far as a
start needs, by the compiled Dijkstra (`kernel.settle`): the same distances,
and the same hops wherever no two ways tie (`search.static_route` checks).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from spice.floor.costmap import LETHAL

__all__ = ["COST_SCALE", "CostGraph", "Field"]

COST_SCALE = 62.5
"""The cell cost at which a step costs twice its length (Nav2 NavFn's weighting)."""

_FIELDS_KEPT = 64  # goals whose fields stay cached; a few MB, more than a floor has goals

# (dy, dx) of the four forward neighbours; the other four are the same pairs reversed.
_HALF_NEIGHBOURHOOD = ((0, 1), (1, -1), (1, 0), (1, 1))


@dataclass(frozen=True, eq=False)
class Field:
    """Distances to one goal and, per cell, the next cell on a cheapest path there."""

    goal: int
    distance: npt.NDArray[np.float64]
    """Cost of a cheapest static path to the goal; inf where there is none."""
    next_hop: npt.NDArray[np.int32]
    """The neighbour to step to; negative at the goal and where there is no path."""
    limit: float = math.inf
    """Distances are worked out up to this cost; farther nodes have inf (`near_field`)."""
    by_scipy: bool = True
    """Made by scipy's Dijkstra over the whole graph, whose ties its paths follow."""

    def covers(self, start: int, graph: CostGraph) -> bool:
        """Whether the field reaches `start` (for a start outside it: a neighbour's way)."""
        if self.limit == math.inf:
            return True
        here = float(self.distance[start])
        if here < math.inf:
            return True
        lo, hi = graph.indptr[start], graph.indptr[start + 1]
        ways = [graph.weights[k] + self.distance[graph.neighbours[k]] for k in range(lo, hi)]
        return bool(ways) and min(ways) <= self.limit


class CostGraph:
    """The weighted 8-connected grid of a cost array, with cached goal fields.

    Nodes are the passable cells and their neighbours (a lethal cell next to
    open floor can still be an exempt start or goal); `node_of[cell]` maps a
    cell code to its node, -1 for cells no path can touch. Dropping the
    inner wall cells halves the graph scipy's Dijkstra walks. Immutable
    after construction: the arrays are read-only and the field cache
    memoises a pure function of them.
    """

    __slots__ = (
        "_fields",
        "_matrix",
        "_near",
        "_rows",
        "_static",
        "cell_of",
        "cheapest_step",
        "cost",
        "csr",
        "height",
        "indptr",
        "neighbours",
        "node_of",
        "passable",
        "resolution",
        "weights",
        "width",
    )

    def __init__(self, cost: npt.ArrayLike, resolution: float) -> None:
        """Build the graph of `cost[iy, ix]` (0..254, LETHAL impassable), cells `resolution` m."""
        grid = np.asarray(cost)
        if grid.ndim != 2 or grid.size == 0:
            raise ValueError(f"a cost grid must be a non-empty 2-D array, not shape {grid.shape}")
        if not (math.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be a positive number, not {resolution}")
        self.height, self.width = (int(n) for n in grid.shape)
        self.resolution = float(resolution)
        self.cost = _frozen(grid.astype(np.float64))
        open_cells = grid < LETHAL
        touching = ndimage.binary_dilation(open_cells, structure=np.ones((3, 3), dtype=bool))
        self.cell_of = _frozen(np.flatnonzero(touching).astype(np.int64))
        node_of = np.full(grid.size, -1, dtype=np.int64)
        node_of[self.cell_of] = np.arange(self.cell_of.size)
        self.node_of = _frozen(node_of)
        self.passable = _frozen(open_cells.ravel()[self.cell_of])
        self._matrix = _adjacency(grid.astype(np.float64), self.resolution, node_of)
        self._rows = np.repeat(np.arange(self.size, dtype=np.intp), np.diff(self._matrix.indptr))
        self.csr = (
            _frozen(self._matrix.indptr.astype(np.int64)),
            _frozen(self._matrix.indices.astype(np.int64)),
            _frozen(self._matrix.data.astype(np.float64)),
        )
        """The adjacency as CSR arrays (row pointers, neighbours, weights) for the kernels."""
        self.cheapest_step = float(self._matrix.data.min()) if self._matrix.nnz else 1.0
        """The least cost of a step (one cell's length at cost 0): `kernel.swept_path`'s."""
        # Python lists for the per-step loops (`path_cost`, static paths from a lethal start).
        self.indptr: list[int] = self._matrix.indptr.tolist()
        self.neighbours: list[int] = self._matrix.indices.tolist()
        self.weights: list[float] = self._matrix.data.tolist()
        self._fields: OrderedDict[int, Field] = OrderedDict()
        self._near: OrderedDict[int, Field] = OrderedDict()
        self._static: csr_matrix | None = None

    def forget(self) -> None:
        """Drop the cached goal fields."""
        self._fields = OrderedDict()
        self._near = OrderedDict()
        self._static = None

    def __getstate__(self) -> dict[str, Any]:
        # The caches are not state: a copy computes the same fields again.
        skip = ("_fields", "_near", "_static")
        return {name: getattr(self, name) for name in self.__slots__ if name not in skip}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for name, value in state.items():
            setattr(self, name, value)
        self._fields = OrderedDict()
        self._near = OrderedDict()
        self._static = None

    @property
    def size(self) -> int:
        """The number of nodes."""
        return int(self.cell_of.size)

    def node(self, ix: int, iy: int) -> int | None:
        """The node of cell (ix, iy), or None off the grid or deep inside a wall."""
        if 0 <= ix < self.width and 0 <= iy < self.height:
            found = int(self.node_of[iy * self.width + ix])
            return found if found >= 0 else None
        return None

    def cells(self, nodes: npt.ArrayLike) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        """The (ix, iy) arrays of an array of nodes."""
        iy, ix = np.divmod(self.cell_of[np.asarray(nodes, dtype=np.int64)], self.width)
        return ix, iy

    def field(self, goal: int) -> Field:
        """The static distance field of node `goal` over the passable nodes and the goal itself."""
        cached = self._fields.get(goal)
        if cached is not None:
            self._fields.move_to_end(goal)
            return cached
        if self.passable[goal]:  # the steps between passable nodes: one matrix for all
            if self._static is None:
                self._static = self.masked(self.passable)
            matrix = self._static
        else:
            open_ = self.passable.copy()
            open_[goal] = True
            matrix = self.masked(open_)
        # Symmetric weights: the directed search from the goal gives distances to it.
        distance, predecessors = dijkstra(matrix, indices=goal, return_predecessors=True)
        made = Field(goal, _frozen(distance), _frozen(predecessors.astype(np.int32)))
        self._fields[goal] = made
        if len(self._fields) > _FIELDS_KEPT:
            self._fields.popitem(last=False)
        return made

    def near_field(self, goal: int, start: int) -> Field:
        """A field of `goal` that reaches `start`: scipy's if made, else one grown from the
        goal only as far as three times the straight way plus a metre (all, if that falls
        short), by the compiled Dijkstra. Its distances are scipy's; its next hops may part
        from scipy's where two ways tie (`search.cheapest_path` checks the ones it uses)."""
        made = self._fields.get(goal)
        if made is not None:
            return made
        near = self._near.get(goal)
        if near is not None and near.covers(start, self):
            self._near.move_to_end(goal)
            return near
        if near is None:
            (sy, sx), (gy, gx) = (divmod(int(self.cell_of[n]), self.width) for n in (start, goal))
            limit = 3.0 * math.hypot(sx - gx, sy - gy) * self.resolution + 1.0
        else:
            limit = math.inf  # grown once more, to the whole floor
        from spice.traffic.fpsp.kernel import settle  # numba loads only when FPSP plans

        open_ = self.passable.copy()
        open_[goal] = True
        indptr, indices, weights = self.csr
        distance, hops = settle(indptr, indices, weights, open_, goal, limit)
        near = Field(goal, _frozen(distance), _frozen(hops.astype(np.int32)), limit, False)
        if not near.covers(start, self):
            distance, hops = settle(indptr, indices, weights, open_, goal, math.inf)
            near = Field(goal, _frozen(distance), _frozen(hops.astype(np.int32)), math.inf, False)
        self._near[goal] = near
        self._near.move_to_end(goal)
        if len(self._near) > _FIELDS_KEPT:
            self._near.popitem(last=False)
        return near

    def masked(self, open_: npt.NDArray[np.bool_]) -> csr_matrix:
        """The adjacency matrix keeping only the steps between `open_` nodes (bool per node)."""
        matrix = self._matrix
        flags = open_.view(np.uint8)  # take on bytes is twice as fast as bool fancy indexing
        keep = (np.take(flags, self._rows) & np.take(flags, matrix.indices)).view(np.bool_)
        data = np.where(keep, matrix.data, np.inf)
        return csr_matrix((data, matrix.indices, matrix.indptr), shape=matrix.shape)

    def path_cost(self, nodes: list[int]) -> float:
        """The cost of a path of neighbouring nodes (the sum of its steps)."""
        total = 0.0
        for u, v in pairwise(nodes):
            row = self.neighbours[self.indptr[u] : self.indptr[u + 1]]
            total += self.weights[self.indptr[u] + row.index(v)]
        return total


def _frozen(array: npt.NDArray[Any]) -> npt.NDArray[Any]:
    array.flags.writeable = False
    return array


def _adjacency(
    cost: npt.NDArray[np.float64], resolution: float, node_of: npt.NDArray[np.int64]
) -> csr_matrix:
    """The symmetric 8-connected weighted adjacency of the nodes (cells with node_of >= 0)."""
    height, width = cost.shape
    nodes = node_of.reshape(height, width)
    sources, targets, weights = [], [], []
    for dy, dx in _HALF_NEIGHBOURHOOD:
        here = (slice(0, height - dy), slice(max(0, -dx), width - max(0, dx)))
        there = (slice(dy, height), slice(max(0, dx), width - max(0, -dx)))
        a, b = nodes[here].ravel(), nodes[there].ravel()
        mean = (cost[here].ravel() + cost[there].ravel()) / 2
        both = (a >= 0) & (b >= 0)
        sources.append(a[both])
        targets.append(b[both])
        weights.append(math.hypot(dx, dy) * resolution * (1.0 + mean[both] / COST_SCALE))
    a, b, w = np.concatenate(sources), np.concatenate(targets), np.concatenate(weights)
    count = int(node_of.max()) + 1
    matrix = csr_matrix(
        (np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
        shape=(count, count),
    )
    matrix.sort_indices()
    return matrix

"""The static planning grid: free cells, 4-connected moves, exact distances.

Report, section 4.4.5: the floor map is discretised into cells, agents move
N/E/S/W or wait, one cell per unit timestep. Cells are integer-encoded as
``row * width + col`` inside the planners, because ints hash and compare
faster than tuples in the search loop.

The A* heuristic is the exact BFS distance to the goal on the static grid
(the report computes it with Dijkstra, which on unit weights is a BFS); it is
computed in C with `scipy.sparse.csgraph` and cached per goal.
"""

from __future__ import annotations

from array import array
from collections import OrderedDict
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order

from spice.traffic.errors import TrafficError
from spice.traffic.model import Cell

__all__ = ["UNREACHABLE", "Grid"]

UNREACHABLE = 1 << 30
"""The distance of a cell from which the goal cannot be reached."""

_CACHE_SIZE = 256  # distance tables kept; a shop floor has far fewer distinct goals


class Grid:
    """A 2-D occupancy grid ``blocked[row, col]`` with cached goal distances.

    The grid is immutable after construction (the array is copied and made
    read-only); the distance cache only memoises a pure function of it.
    """

    __slots__ = (
        "_cache",
        "_graph",
        "_neighbours",
        "_walls",
        "blocked",
        "free_count",
        "height",
        "width",
    )

    def __init__(self, blocked: npt.ArrayLike, closed: Iterable[tuple[Cell, Cell]] = ()) -> None:
        """Build the grid from a 2-D bool array, True where a cell is blocked.

        `closed` lists moves between neighbouring free cells that are walled
        off in both directions (the sides of a workstation's gantry lane).
        """
        cells = np.array(blocked, dtype=bool)
        if cells.ndim != 2 or cells.size == 0:
            raise TrafficError(f"a grid needs a non-empty 2-D bool array, not shape {cells.shape}")
        cells.setflags(write=False)
        self.blocked: npt.NDArray[np.bool_] = cells
        self.height, self.width = (int(n) for n in cells.shape)
        self.free_count = int(np.count_nonzero(~cells))
        width = self.width
        self._walls = {
            (a[0] * width + a[1], b[0] * width + b[1])
            for pair in closed
            for a, b in (pair, pair[::-1])
        }
        # Both built on first use: a STAP layout has a grid per way through
        # each workstation, and a run plans on only some of them.
        self._neighbours: list[tuple[int, ...]] | None = None
        self._graph: csr_matrix | None = None
        self._cache: OrderedDict[int, array[int]] = OrderedDict()

    def forget(self) -> None:
        """Drop what is built on first use: neighbour lists, adjacency, distance tables."""
        self._neighbours = None
        self._graph = None
        self._cache = OrderedDict()

    def __getstate__(self) -> tuple[npt.NDArray[np.bool_], set[tuple[int, int]]]:
        # What is built on first use is not state: a copy builds it again, the same.
        return (self.blocked, self._walls)

    def __setstate__(self, state: tuple[npt.NDArray[np.bool_], set[tuple[int, int]]]) -> None:
        self.blocked, self._walls = state
        self.blocked.setflags(write=False)
        self.height, self.width = (int(n) for n in self.blocked.shape)
        self.free_count = int(np.count_nonzero(~self.blocked))
        self.forget()

    @property
    def neighbours(self) -> list[tuple[int, ...]]:
        """Per cell index: itself (wait) then its free N, E, S, W neighbours not walled off."""
        if self._neighbours is None:
            self._neighbours = _neighbour_lists(self.blocked, self._walls)
        return self._neighbours

    @property
    def adjacency(self) -> csr_matrix:
        """The symmetric 4-connected adjacency matrix of the free cells, less the walls."""
        if self._graph is None:
            self._graph = _adjacency(self.blocked, self._walls)
        return self._graph

    @property
    def size(self) -> int:
        """The number of cells, free or not."""
        return self.height * self.width

    def contains(self, cell: Cell) -> bool:
        """Whether `cell` lies on the grid."""
        return 0 <= cell[0] < self.height and 0 <= cell[1] < self.width

    def is_free(self, cell: Cell) -> bool:
        """Whether `cell` lies on the grid and is not blocked."""
        return self.contains(cell) and not self.blocked[cell]

    def index(self, cell: Cell) -> int:
        """The integer code of a free `cell`; raises `TrafficError` otherwise."""
        if not self.is_free(cell):
            where = "blocked" if self.contains(cell) else "off the grid"
            raise TrafficError(
                f"cell {cell} is {where} on the {self.height} x {self.width} grid; "
                "give a free (row, col) cell"
            )
        return cell[0] * self.width + cell[1]

    def cell(self, index: int) -> Cell:
        """The ``(row, col)`` cell of an integer code."""
        row, col = divmod(index, self.width)
        return (row, col)

    def distances(self, goal: Cell) -> array[int]:
        """BFS distance of every cell index to `goal` (`UNREACHABLE` if none).

        The table is shared with the cache: read it, do not change it.
        """
        g = self.index(goal)
        table = self._cache.get(g)
        if table is None:
            table = _bfs(self.adjacency, g)
            self._cache[g] = table
            if len(self._cache) > _CACHE_SIZE:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(g)
        return table

    def distance(self, start: Cell, goal: Cell) -> int | None:
        """The number of moves from `start` to `goal` ignoring agents, or None."""
        d = self.distances(goal)[self.index(start)]
        return None if d >= UNREACHABLE else d


def _neighbour_lists(
    blocked: npt.NDArray[np.bool_], walls: set[tuple[int, int]]
) -> list[tuple[int, ...]]:
    """Per cell index: itself (wait) then its free N, E, S, W neighbours not walled off."""
    height, width = blocked.shape
    # Plain lists with a blocked border: indexing a numpy array cell by cell
    # costs more than the rest of this loop, run for every cell of ~30 grids
    # whenever a run's planner is built (a replay's start).
    free: list[list[bool]] = np.pad(~blocked, 1, constant_values=False).tolist()
    result: list[tuple[int, ...]] = []
    for row in range(height):
        above, here, below = free[row], free[row + 1], free[row + 2]
        for col in range(width):
            if not here[col + 1]:
                result.append(())
                continue
            i = row * width + col
            moves = [i]
            for j, open_ in (
                (i - width, above[col + 1]),
                (i + 1, here[col + 2]),
                (i + width, below[col + 1]),
                (i - 1, here[col]),
            ):
                if open_ and (i, j) not in walls:
                    moves.append(j)
            result.append(tuple(moves))
    return result


def _adjacency(blocked: npt.NDArray[np.bool_], walls: set[tuple[int, int]]) -> csr_matrix:
    """The symmetric 4-connected adjacency matrix of the free cells, less the walls."""
    height, width = blocked.shape
    free = ~blocked
    index = np.arange(height * width).reshape(height, width)
    right = free[:, :-1] & free[:, 1:]
    down = free[:-1, :] & free[1:, :]
    a = np.concatenate([index[:, :-1][right], index[:-1, :][down]])
    b = np.concatenate([index[:, 1:][right], index[1:, :][down]])
    if walls:
        # Each move as one integer, so the walls are taken out in one vectorised test.
        n = height * width
        closed = np.array([i * n + j for i, j in walls], dtype=np.int64)
        open_ = ~np.isin(a.astype(np.int64) * n + b, closed)
        a, b = a[open_], b[open_]
    rows = np.concatenate([a, b])
    cols = np.concatenate([b, a])
    data = np.ones(rows.size, dtype=np.int8)
    return csr_matrix((data, (rows, cols)), shape=(height * width,) * 2)


def _bfs(graph: csr_matrix, goal: int) -> array[int]:
    """Hop distances to `goal`, from the BFS tree by pointer jumping.

    `breadth_first_order` runs in C but returns predecessors, not depths;
    pointer jumping turns the tree into depths in log2(depth) numpy passes.
    The graph is symmetric, so the directed traversal (which skips building
    the transpose) gives the same tree, four times faster. All in about a
    tenth of a Python deque BFS on a 64 x 64 grid.
    """
    _, pred = breadth_first_order(graph, goal, directed=True, return_predecessors=True)
    n = pred.size
    own = np.arange(n)
    reached = pred >= 0
    reached[goal] = True
    up = np.where(pred >= 0, pred, own)
    depth = (up != own).astype(np.int64)
    while True:
        upper = up[up]
        if np.array_equal(upper, up):
            break
        depth += depth[up]
        up = upper
    depth[~reached] = UNREACHABLE
    # An int array indexes as fast as a list in the search loop, and is
    # filled by one memcpy instead of 4096 int objects from `tolist`.
    table = array("q")
    table.frombytes(depth.astype(np.int64).tobytes())
    return table

"""Cheapest paths on a `CostGraph` with cells closed by the dynamic mask (report 4.4.4).

The report's FPSP ran Nav2's A* on the prioritised costmap. SPICE's paths are
the ones scipy's Dijkstra finds (that was the first implementation, and runs
must stay as they were), found faster. `cheapest_path` does, in order:

1. Static shortcut (`static_route`). The goal's static distance field gives
   the cheapest path ignoring the other carriers by pointer chasing. The
   dynamic mask only closes cells, so if that path avoids every closed cell
   it is also the cheapest under the mask. Most plans end here. The field is
   grown from the goal only as far as the start (`CostGraph.near_field`,
   compiled); where two equal ways meet on the path, scipy's own field says
   which one it takes.
2. Reachability. If the start and goal lie in different 8-connected regions
   of the open cells (a compiled flood fill), there is no path: the common
   "blocked by a higher-priority plan" case, the one the wait condition
   retries.
3. A* from the start, the goal's field its heuristic, then one sweep over
   the nodes near a cheapest path (`dijkstra_path`, `kernel`): scipy's path
   in about a fifth of scipy's time on a run's searches
   (`bench/compiled_speed.py`); where two ways tie exactly, scipy's own
   search (`scipy_dijkstra_path`).

Every step is deterministic, and the answer depends only on the arguments
(the field caches memoise a pure function).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from spice.traffic.fpsp.graph import CostGraph, Field

__all__ = [
    "cheapest_path",
    "connected",
    "dijkstra_path",
    "labelled",
    "scipy_dijkstra_path",
    "static_path",
    "static_route",
]

_EIGHT = np.ones((3, 3), dtype=bool)
#: How far above the cheapest cost A* keeps settling, relative: far above the rounding of
#: a few hundred sums (about 1e-14), far below any two paths' real difference.
_SLACK = 1e-9


def cheapest_path(
    graph: CostGraph,
    start: int,
    goal: int,
    open_: npt.NDArray[np.bool_],
    static: StaticRoute | None = None,
) -> list[int] | None:
    """A cheapest path of nodes from `start` to `goal` through `open_` nodes, or None.

    `open_` is a bool per node and must include `start` and `goal`; the
    three steps are in the module docstring. `static` is `static_route` of the
    two, if the caller has it already.
    """
    shortcut, field = static_route(graph, start, goal) if static is None else static
    if shortcut is not None and bool(open_[shortcut].all()):
        return shortcut
    if not connected(graph, start, goal, open_):
        return None
    return dijkstra_path(graph, start, goal, open_, field)


StaticRoute = tuple[list[int] | None, Field]
"""The cheapest static path (or None) and the goal's field it was read from."""


def static_route(graph: CostGraph, start: int, goal: int) -> StaticRoute:
    """The cheapest path from `start` to `goal` ignoring the other carriers, and its field.

    Read from the goal's near field where no two equal ways meet on it; where
    they do, from scipy's field, whose heap settles such ties its own way.
    """
    field = graph.near_field(goal, start)
    shortcut = static_path(graph, field, start)
    if shortcut is not None and not field.by_scipy and not _untied(graph, field, shortcut):
        field = graph.field(goal)
        shortcut = static_path(graph, field, start)
    return shortcut, field


def _untied(graph: CostGraph, field: Field, path: list[int]) -> bool:
    from spice.traffic.fpsp.kernel import untied  # numba loads only when FPSP plans

    indptr, indices, weights = graph.csr
    return bool(untied(indptr, indices, weights, field.distance, np.asarray(path)))


def static_path(graph: CostGraph, field: Field, start: int) -> list[int] | None:
    """The cheapest static path from `start` to the field's goal, or None if there is none.

    An impassable (exempt) start is not in the field: the path leaves it by
    the neighbour with the cheapest way on.
    """
    goal = field.goal
    if start == goal:
        return [start]
    node = int(field.next_hop[start])
    if node < 0:
        lo, hi = graph.indptr[start], graph.indptr[start + 1]
        ways = [graph.weights[k] + field.distance[graph.neighbours[k]] for k in range(lo, hi)]
        if not ways or min(ways) == float("inf"):
            return None
        node = graph.neighbours[lo + ways.index(min(ways))]
    from spice.traffic.fpsp.kernel import hops  # numba loads only when FPSP plans

    return [start, *hops(field.next_hop, node, goal).tolist()]


def connected(graph: CostGraph, start: int, goal: int, open_: npt.NDArray[np.bool_]) -> bool:
    """Whether `start` and `goal` are in one 8-connected region of the `open_` nodes (a
    compiled flood fill from the start, `kernel.joined`)."""
    from spice.traffic.fpsp.kernel import joined  # numba loads only when FPSP plans

    indptr, indices, _ = graph.csr
    return bool(joined(indptr, indices, open_, start, goal))


def labelled(graph: CostGraph, start: int, goal: int, open_: npt.NDArray[np.bool_]) -> bool:
    """`connected` by labelling the raster's 8-connected regions (scipy; a reference)."""
    raster = np.zeros(graph.height * graph.width, dtype=bool)
    raster[graph.cell_of[open_]] = True
    labels, _ = ndimage.label(raster.reshape(graph.height, graph.width), structure=_EIGHT)
    flat = labels.ravel()
    a, b = flat[graph.cell_of[start]], flat[graph.cell_of[goal]]
    return bool(a != 0 and a == b)


def dijkstra_path(
    graph: CostGraph,
    start: int,
    goal: int,
    open_: npt.NDArray[np.bool_],
    field: Field | None = None,
) -> list[int] | None:
    """scipy's cheapest path from `start` over the `open_` nodes, found by A* (guided by the
    goal's `field`) and one sweep over the nodes near a cheapest path (`kernel`)."""
    from spice.traffic.fpsp.kernel import near_optimal, swept_path  # numba: only if planned

    indptr, indices, weights = graph.csr
    guide = graph.near_field(goal, start) if field is None else field
    region, reached = near_optimal(
        indptr, indices, weights, open_, guide.distance, guide.limit, start, goal, _SLACK
    )
    if not region[goal]:
        return None
    if start == goal:
        return [start]
    bucket = graph.cheapest_step / 2
    path = swept_path(indptr, indices, weights, region, reached, start, goal, bucket)
    if not len(path):  # two equal ways tie on it: scipy's heap decides
        return scipy_dijkstra_path(graph, start, goal, open_)
    return list(path.tolist())


def scipy_dijkstra_path(
    graph: CostGraph, start: int, goal: int, open_: npt.NDArray[np.bool_]
) -> list[int] | None:
    """`dijkstra_path` by scipy's Dijkstra, which settles every reachable node (a reference)."""
    _, predecessors = dijkstra(graph.masked(open_), indices=start, return_predecessors=True)
    if goal != start and predecessors[goal] < 0:
        return None
    path = [goal]
    while path[-1] != start:
        path.append(int(predecessors[path[-1]]))
    path.reverse()
    return path

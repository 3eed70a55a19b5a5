"""FPSP's searches as compiled loops (numba): scipy's paths at a fraction of the cost.

scipy's Dijkstra has no early stop: it settles every reachable node, 10,000 on
the lab, about 1.4 ms a plan (bench/RESULTS.md, issue 21). Its paths follow
from its distances, which do not depend on the order nodes are settled in
(each is the least of the sums into it), and from one rule: a node's
predecessor is the neighbour settled first among those whose way in equals
its distance, the one of least distance. Only two such neighbours of equal
distance are ordered by scipy's heap itself. So:

- `near_optimal`: A* from the start, guided by the goal's static distance
  field (consistent, and exact where nothing is closed), finds the cost D of
  the cheapest path and settles every node v with d(v) + h(v) <= D (plus a
  slack far above rounding). Only those can be on a cheapest path or offer a
  way into one of its nodes: for u next to v, d(u) + h(u) <= d(u) + w(u, v) + h(v).
- `swept_path`: relaxing just those nodes once each, in A*'s order, gives their
  distances to the last bit; the path is read back by the rule above, and is
  given up where two neighbours tie (then scipy itself answers).
- `settle`: Dijkstra from a goal, grown only so far (`CostGraph.near_field`);
  `untied` checks that the hops read from it are the ones scipy's field has.
- `joined` (a flood fill) and `hops` (following a field); the prioritised
  mask's stamps are `stamp_kernel`'s.

`tests/traffic/test_fpsp_kernel.py` compares each with scipy or numpy.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "hops",
    "joined",
    "near_optimal",
    "settle",
    "swept_path",
    "untied",
]


@njit(cache=True)
def _before(key_a: float, node_a: int, key_b: float, node_b: int) -> bool:
    return key_a < key_b or (key_a == key_b and node_a < node_b)


@njit(cache=True)
def _sift_down(
    keys: np.ndarray, nodes: np.ndarray, slot: np.ndarray, count: int
) -> None:  # pragma: no cover - compiled
    """After the root was taken: the heap's last entry (at `count`) put in its place and
    sifted down; `slot[node]` follows every entry it moves."""
    last_key, last_node = keys[count], nodes[count]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= count:
            break
        if child + 1 < count and _before(
            keys[child + 1], nodes[child + 1], keys[child], nodes[child]
        ):
            child += 1
        if not _before(keys[child], nodes[child], last_key, last_node):
            break
        keys[i], nodes[i] = keys[child], nodes[child]
        slot[nodes[i]] = i
        i = child
    keys[i], nodes[i] = last_key, last_node
    slot[last_node] = i


@njit(cache=True)
def _lower(
    keys: np.ndarray, nodes: np.ndarray, slot: np.ndarray, count: int, key: float, node: int
) -> int:  # pragma: no cover - compiled
    """`node`'s key lowered to `key` (or `node` added at the bottom) and sifted up: each
    node is in the heap once. Returns the heap's new size."""
    i = slot[node]
    if i < 0:
        i = count
        count += 1
    while i:
        parent = (i - 1) // 2
        if not _before(key, node, keys[parent], nodes[parent]):
            break
        keys[i], nodes[i] = keys[parent], nodes[parent]
        slot[nodes[i]] = i
        i = parent
    keys[i], nodes[i] = key, node
    slot[node] = i
    return count


@njit(cache=True)
def settle(
    indptr: np.ndarray,
    indices: np.ndarray,
    weights: np.ndarray,
    open_: np.ndarray,
    source: int,
    limit: float,
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """Dijkstra from `source` over the `open_` nodes of a CSR graph: (distance, predecessor).

    Stops once every node within `limit` is settled; the nodes not settled by
    then keep distance inf and predecessor -1. The
    heap holds each node once, as in `near_optimal`.
    """
    size = indptr.shape[0] - 1
    distance = np.full(size, np.inf)
    reached = np.full(size, np.inf)
    predecessor = np.full(size, -1, dtype=np.int64)
    settled = np.zeros(size, dtype=np.bool_)
    slot = np.full(size, -1, dtype=np.int64)
    keys = np.empty(size)
    nodes = np.empty(size, dtype=np.int64)
    keys[0], nodes[0], slot[source] = 0.0, source, 0
    count = 1
    reached[source] = 0.0
    while count:
        key, node = keys[0], nodes[0]
        if key > limit:
            break
        count -= 1
        settled[node] = True
        slot[node] = -1
        distance[node] = key
        if count:
            _sift_down(keys, nodes, slot, count)
        for k in range(indptr[node], indptr[node + 1]):
            other = indices[k]
            if settled[other] or not open_[other]:
                continue
            way = key + weights[k]
            if way < reached[other]:
                reached[other] = way
                predecessor[other] = node
                count = _lower(keys, nodes, slot, count, way, other)
    for node in range(size):
        if not settled[node]:
            predecessor[node] = -1
    return distance, predecessor


@njit(cache=True)
def near_optimal(
    indptr: np.ndarray,
    indices: np.ndarray,
    weights: np.ndarray,
    open_: np.ndarray,
    heuristic: np.ndarray,
    cap: float,
    start: int,
    goal: int,
    slack: float,
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The `open_` nodes v with d(v) + h(v) <= D (1 + slack), D the cheapest path's cost
    from `start` to `goal`, by A*, and the cost A* reached each with (d, to rounding);
    all False if the goal cannot be reached. `heuristic` is the goal's static distance
    (inf where none), known up to `cap` (beyond: at least that); an exempt start without
    one counts 0.

    The heap holds each node once (`slot` is where), its key lowered in place when a
    cheaper way to it turns up: half the heap work of pushing every way found.
    """
    size = indptr.shape[0] - 1
    reached = np.full(size, np.inf)
    settled = np.zeros(size, dtype=np.bool_)
    slot = np.full(size, -1, dtype=np.int64)
    keys = np.empty(size)
    nodes = np.empty(size, dtype=np.int64)
    start_h = min(heuristic[start], cap)
    keys[0], nodes[0], slot[start] = (start_h if np.isfinite(start_h) else 0.0), start, 0
    count = 1
    reached[start] = 0.0
    bound = np.inf
    while count:
        key, node = keys[0], nodes[0]
        if key > bound:
            break
        count -= 1
        settled[node] = True
        slot[node] = -1
        if count:
            _sift_down(keys, nodes, slot, count)
        here = reached[node]
        if node == goal:
            bound = here * (1.0 + slack) + slack
        for k in range(indptr[node], indptr[node + 1]):
            other = indices[k]
            if settled[other] or not open_[other]:
                continue
            estimate_h = min(heuristic[other], cap)
            if not np.isfinite(estimate_h):
                continue
            way = here + weights[k]
            if way < reached[other]:
                reached[other] = way
                estimate = way + estimate_h
                count = _lower(keys, nodes, slot, count, estimate, other)
    if not settled[goal]:
        settled[:] = False
    return settled, reached


@njit(cache=True)
def joined(
    indptr: np.ndarray, indices: np.ndarray, open_: np.ndarray, start: int, goal: int
) -> bool:  # pragma: no cover - compiled
    """Whether `goal` can be reached from `start` through `open_` nodes (a flood fill)."""
    if not (open_[start] and open_[goal]):
        return False
    if start == goal:
        return True
    seen = np.zeros(indptr.shape[0] - 1, dtype=np.bool_)
    queue = np.empty(indptr.shape[0] - 1, dtype=np.int64)
    queue[0], seen[start] = start, True
    head, tail = 0, 1
    while head < tail:
        node = queue[head]
        head += 1
        for k in range(indptr[node], indptr[node + 1]):
            other = indices[k]
            if seen[other] or not open_[other]:
                continue
            if other == goal:
                return True
            seen[other] = True
            queue[tail] = other
            tail += 1
    return False


@njit(cache=True)
def untied(
    indptr: np.ndarray,
    indices: np.ndarray,
    weights: np.ndarray,
    distance: np.ndarray,
    path: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """Whether every next hop along `path` (a chain of a goal's field, goal last) is the one
    any Dijkstra from the goal picks, whatever its heap does with ties.

    Node v's next hop is the first settled of the neighbours u whose way
    distance[u] + w equals distance[v]; settled first is the one of least
    distance, so it is fixed unless two of them have the same distance.
    """
    for p in range(path.shape[0] - 1):
        node = path[p]
        here = distance[node]
        if not np.isfinite(here):
            continue  # an exempt start outside the field: its hop is the cheapest way on
        least, count = np.inf, 0
        for k in range(indptr[node], indptr[node + 1]):
            other = indices[k]
            if distance[other] + weights[k] == here:
                if distance[other] < least:
                    least, count = distance[other], 1
                elif distance[other] == least:
                    count += 1
        if count != 1:
            return False
    return True


@njit(cache=True)
def hops(next_hop: np.ndarray, first: int, goal: int) -> np.ndarray:  # pragma: no cover
    """The nodes from `first` to `goal` by a field's next hops, both ends included."""
    length, node = 1, first
    while node != goal:
        node = next_hop[node]
        length += 1
    out = np.empty(length, dtype=np.int64)
    node = first
    for i in range(length):
        out[i] = node
        if node != goal:
            node = next_hop[node]
    return out


@njit(cache=True)
def swept_path(
    indptr: np.ndarray,
    indices: np.ndarray,
    weights: np.ndarray,
    region: np.ndarray,
    reached: np.ndarray,
    start: int,
    goal: int,
    bucket: float,
) -> np.ndarray:  # pragma: no cover - compiled
    """The cheapest path from `start` to `goal` through the `region` of `near_optimal`, as
    any Dijkstra over the whole graph finds it; empty if two equal ways tie on it.

    The region's nodes are relaxed once each in the order of A*'s costs, by
    buckets of `bucket` (half the cheapest step): every step costs more than a
    bucket, far more than the costs' rounding, so every node comes after all the
    nodes a cheapest way reaches it from, and gets Dijkstra's distance (the same
    sums, kept when strictly smaller). Walking back from the goal, a
    node's predecessor is the one of least distance among the neighbours whose
    way in equals its distance: what Dijkstra settles first. Two of equal least
    distance would be taken in whichever order a heap gives them, so then the
    answer is left to the caller (scipy's own search).
    """
    nodes = np.flatnonzero(region)
    levels = np.empty(nodes.shape[0], dtype=np.int64)
    top = 0
    for i in range(nodes.shape[0]):
        levels[i] = int(reached[nodes[i]] / bucket)
        top = max(top, levels[i])
    starts = np.zeros(top + 2, dtype=np.int64)
    for i in range(nodes.shape[0]):
        starts[levels[i] + 1] += 1
    for level in range(top + 1):
        starts[level + 1] += starts[level]
    order = np.empty(nodes.shape[0], dtype=np.int64)
    for i in range(nodes.shape[0]):
        order[starts[levels[i]]] = nodes[i]
        starts[levels[i]] += 1
    distance = np.full(indptr.shape[0] - 1, np.inf)
    distance[start] = 0.0
    for node in order:
        here = distance[node]
        for k in range(indptr[node], indptr[node + 1]):
            other = indices[k]
            if region[other]:
                way = here + weights[k]
                if way < distance[other]:
                    distance[other] = way
    length, at = 1, goal
    back = np.empty(nodes.shape[0], dtype=np.int64)
    back[0] = goal
    while at != start:
        here = distance[at]
        best, least, count = -1, np.inf, 0
        for k in range(indptr[at], indptr[at + 1]):
            other = indices[k]
            if region[other] and distance[other] + weights[k] == here:
                if distance[other] < least:
                    best, least, count = other, distance[other], 1
                elif distance[other] == least:
                    count += 1
        if count != 1:
            return np.empty(0, dtype=np.int64)
        at = best
        back[length] = at
        length += 1
    return back[:length][::-1].copy()

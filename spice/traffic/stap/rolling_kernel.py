"""The compiled loops of the rolling-horizon planner (`spice.traffic.stap.rolling`).

One epoch plans every agent once, in priority order, against a reservation
table `occ[tau, cell]` (the agent holding `cell` at `tau` steps after the
epoch's start, or -1) of `window + 2` layers:

- every agent first holds its current cell for the epoch's executed steps
  (`0 .. period`), so an agent that cannot be planned can always wait where
  it is, and nobody planned before it runs into it;
- an agent then drops that hold and searches space-time A* from its cell for
  `window` steps against the table: it stops at its goal once the goal stays
  free to the window's end, or anywhere at the window's end (cost so far plus
  the exact distance left);
- where no such path exists it falls back to one step: the neighbour nearest
  its goal that it can enter now and stay on for the executed steps, else it
  waits (always possible: see the first point).

The rules of a move are STAP's (`spice.traffic.stap.planner`): no two agents
in a cell, no swaps, and with `spacing` no entering a cell another agent held
the step before or holds the step after.

Plain loops over int32 arrays, compiled by numba (`spice.compiled`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["distances", "epoch"]


@njit(cache=True)
def distances(nbr: np.ndarray, goals: np.ndarray) -> np.ndarray:  # pragma: no cover
    """Breadth-first distances to each goal: int32[len(goals), cells], -1 where unreachable."""
    n = nbr.shape[0]
    out = np.full((goals.shape[0], n), -1, np.int32)
    queue = np.empty(n, np.int32)
    for k in range(goals.shape[0]):
        row = out[k]
        row[goals[k]] = 0
        queue[0] = goals[k]
        head, tail = 0, 1
        while head < tail:
            u = queue[head]
            head += 1
            du = row[u] + 1
            for j in range(4):
                v = nbr[u, j]
                if v >= 0 and row[v] < 0:
                    row[v] = du
                    queue[tail] = v
                    tail += 1
    return out


@njit(cache=True)
def _free(occ: np.ndarray, a: int, tau: int, cell: int) -> bool:  # pragma: no cover
    o = occ[tau, cell]
    return bool(o == -1 or o == a)


@njit(cache=True)
def _can_enter(
    occ: np.ndarray, a: int, u: int, v: int, tau: int, spacing: bool
) -> bool:  # pragma: no cover
    """Whether agent `a` at `u` at step `tau` may be at `v` (u itself: waiting) at `tau + 1`."""
    if not _free(occ, a, tau + 1, v):
        return False
    if spacing:
        if not _free(occ, a, tau, v):
            return False
        return tau + 2 >= occ.shape[0] or _free(occ, a, tau + 2, v)
    o = occ[tau, v]
    return bool(o == -1 or o == a or occ[tau + 1, u] != o)  # no swap


@njit(cache=True)
def _push(
    keys: np.ndarray, nodes: np.ndarray, size: int, key: int, node: int
) -> int:  # pragma: no cover
    i = size
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] <= key:
            break
        keys[i], nodes[i] = keys[parent], nodes[parent]
        i = parent
    keys[i], nodes[i] = key, node
    return size + 1


@njit(cache=True)
def _pop(keys: np.ndarray, nodes: np.ndarray, size: int) -> int:  # pragma: no cover
    """Remove the root; the caller read it first. Returns the new size."""
    size -= 1
    key, node = keys[size], nodes[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and keys[child + 1] < keys[child]:
            child += 1
        if keys[child] >= key:
            break
        keys[i], nodes[i] = keys[child], nodes[child]
        i = child
    if size > 0:
        keys[i], nodes[i] = key, node
    return size


@njit(cache=True)
def _search(
    a: int,
    start: int,
    goal: int,
    dist: np.ndarray,
    nbr: np.ndarray,
    occ: np.ndarray,
    window: int,
    spacing: bool,
    stamp: int,
    seen: np.ndarray,
    parent: np.ndarray,
    keys: np.ndarray,
    nodes: np.ndarray,
    path: np.ndarray,
) -> bool:  # pragma: no cover
    """Windowed space-time A* for agent `a`; its cells for steps 0 .. window into `path`."""
    n = nbr.shape[0]
    depth = occ.shape[0]
    if dist[start] < 0:
        return False
    # Keys order by f, then deeper first, then node: unique, so the search is deterministic.
    span = np.int64(n) * depth
    ties = window + 2
    size = _push(keys, nodes, 0, (np.int64(dist[start]) * ties + window + 1) * span + start, start)
    seen[start] = stamp
    parent[start] = -1
    while size > 0:
        node = nodes[0]
        size = _pop(keys, nodes, size)
        tau, c = node // n, node % n
        end = tau == window
        if c == goal and not end:
            end = True
            for t in range(tau, depth):
                if not _free(occ, a, t, goal):
                    end = False
                    break
        if end:
            for t in range(tau + 1, window + 1):
                path[t] = goal
            while node >= 0:
                path[node // n] = node % n
                node = parent[node]
            return True
        for j in range(5):
            v = c if j == 4 else nbr[c, j]
            if v < 0 or dist[v] < 0:
                continue
            nxt = (tau + 1) * n + v
            if seen[nxt] == stamp or not _can_enter(occ, a, c, v, tau, spacing):
                continue
            seen[nxt] = stamp
            parent[nxt] = node
            f = np.int64(tau + 1 + dist[v])
            size = _push(keys, nodes, size, (f * ties + window - tau) * span + nxt, nxt)
    return False


@njit(cache=True)
def epoch(
    order: np.ndarray,
    pos: np.ndarray,
    goals: np.ndarray,
    dist: np.ndarray,
    nbr: np.ndarray,
    window: int,
    period: int,
    spacing: bool,
    paths: np.ndarray,
    stamp: int,
    seen: np.ndarray,
    parent: np.ndarray,
    keys: np.ndarray,
    nodes: np.ndarray,
) -> tuple[int, int]:  # pragma: no cover
    """Plan every agent for one epoch (module docstring); `paths[a]` its cells for
    steps 0 .. window. Returns the last search stamp used and how many fell back."""
    occ = np.full((window + 2, nbr.shape[0]), -1, np.int32)
    for a in range(pos.shape[0]):
        for t in range(period + 1):
            occ[t, pos[a]] = a
    fallbacks = 0
    for k in range(order.shape[0]):
        a = order[k]
        here = pos[a]
        for t in range(1, period + 1):
            occ[t, here] = -1
        stamp += 1
        row = dist[a]
        if _search(
            a,
            here,
            goals[a],
            row,
            nbr,
            occ,
            window,
            spacing,
            stamp,
            seen,
            parent,
            keys,
            nodes,
            paths[a],
        ):
            for t in range(window + 1):
                occ[t, paths[a, t]] = a
            continue
        fallbacks += 1
        best, nearest = here, row[here]
        for j in range(4):
            v = nbr[here, j]
            if v < 0 or row[v] < 0 or row[v] >= nearest:
                continue
            if not _can_enter(occ, a, here, v, 0, spacing):
                continue
            stays = True
            for t in range(1, period):
                if not _can_enter(occ, a, v, v, t, spacing):
                    stays = False
                    break
            if stays:
                best, nearest = v, row[v]
        paths[a, 0] = here
        for t in range(1, window + 1):
            paths[a, t] = best
        for t in range(period + 1):
            occ[t, paths[a, t]] = a
    return stamp, fallbacks

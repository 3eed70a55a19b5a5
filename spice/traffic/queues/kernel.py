"""The update of queue points (`step.advance`) as compiled loops, equal to the last bit.

The numpy formulation of report 4.5.2's search costs some forty array calls
per workstation and step on a dozen candidates each: at 3 Hz that was most of
a 10-minute `fpsp-dq` run (bench/RESULTS.md, issue 21). Here the same search
is one call of loops compiled by numba. Every value is computed with the same
IEEE operations in the same order as the numpy code did, so runs stay byte for
byte what they were: products and quotients as written there, the sums of
repulsions in numpy's own order (`pairwise_sum`), minima and first-minimum
ties as numpy's reductions give them. `tests/traffic/test_queue_kernel.py`
holds the numpy formulation and checks the two agree bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["advance_points", "pairwise_sum"]


@njit(cache=True)
def _block(values: np.ndarray, start: int, n: int) -> float:  # pragma: no cover - compiled
    """numpy's sum of `values[start:start + n]` for n <= 128: one after another below 8
    terms, else eight running sums combined as a tree, then the rest."""
    if n < 8:
        total = -0.0
        for i in range(start, start + n):
            total += values[i]
        return float(total)
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    i = 8
    while i < n - n % 8:
        at = start + i
        r0 += values[at]
        r1 += values[at + 1]
        r2 += values[at + 2]
        r3 += values[at + 3]
        r4 += values[at + 4]
        r5 += values[at + 5]
        r6 += values[at + 6]
        r7 += values[at + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += values[start + i]
        i += 1
    return float(total)


@njit(cache=True)
def pairwise_sum(values: np.ndarray, n: int) -> float:  # pragma: no cover - compiled
    """The sum of `values[:n]` in the order numpy's `add.reduce` takes for float64.

    Up to 128 terms `_block`; beyond, the two halves (split at a multiple of 8)
    summed so and added, numpy's recursion walked with a stack of its own
    (numba compiles a recursive function slowly).
    """
    if n <= 128:
        return _block(values, 0, n)
    starts = np.empty(64, dtype=np.int64)
    sizes = np.empty(64, dtype=np.int64)
    stage = np.empty(64, dtype=np.int64)
    left = np.empty(64)
    starts[0], sizes[0], stage[0], depth = 0, n, 0, 1
    result = 0.0
    while depth:
        top = depth - 1
        size = sizes[top]
        half = size // 2
        half -= half % 8
        if size <= 128 or stage[top] == 2:
            result = _block(values, starts[top], size) if size <= 128 else left[top] + result
            depth -= 1
            if depth:  # handed to the parent: its left half, or its right
                parent = depth - 1
                if stage[parent] == 1:
                    left[parent] = result
            continue
        if stage[top] == 0:
            stage[top] = 1
            starts[depth], sizes[depth], stage[depth] = starts[top], half, 0
        else:
            stage[top] = 2
            starts[depth], sizes[depth], stage[depth] = starts[top] + half, size - half, 0
        depth += 1
    return float(result)


@njit(cache=True)
def _repulsive(
    gap: float, half_eta: float, inverse_q: float, slope: float, contact: float
) -> float:
    """`potentials.repulsive` of one clearance."""
    inverse = max(1.0 / max(gap, contact) - inverse_q, 0.0)
    value = half_eta * inverse * inverse
    if gap < contact:
        value = value + slope * (contact - gap)
    return value


@njit(cache=True)
def advance_points(
    statics: np.ndarray,
    frame: np.ndarray,
    xy: np.ndarray,
    group: np.ndarray,
    fixed: np.ndarray,
    carriers: np.ndarray,
    carrier_group: np.ndarray,
    segments: np.ndarray,
    owner: np.ndarray,
    segment_group: np.ndarray,
    box: np.ndarray,
    potential: np.ndarray,
    k: int,
) -> np.ndarray:  # pragma: no cover - compiled
    """The new positions of `xy` (N, 2): `step.advance`, argument for argument.

    `frame` is (origin x, origin y, cos yaw, sin yaw, resolution); `potential`
    holds, in order: the squared reach in cells plus 1e-9, the carrier body
    (two radii), the paths' box margin, the minimum gap, the contact clearance,
    then for carriers and paths each: eta / 2, 1 / Q*, the slope below contact
    and whether that repulsion is on (eta != 0), and for queue points the first
    three. All are worked out in Python, as the numpy code did, so they are the
    same doubles. `k` is the stencil's half width.
    """
    ox, oy, c, s, res = frame[0], frame[1], frame[2], frame[3], frame[4]
    reach2, body, margin, min_gap = potential[0], potential[1], potential[2], potential[3]
    contact = potential[4]
    n_points = xy.shape[0]
    height, width = statics.shape[1], statics.shape[2]
    side = 2 * k + 1
    stencil = side * side
    centre = stencil // 2
    # The candidates of every point, point by point, each in row-major stencil order.
    cells = np.empty((n_points * stencil, 2))
    costs = np.empty(n_points * stencil)
    bounds = np.zeros(n_points + 1, dtype=np.int64)
    here = np.full(n_points, -1, dtype=np.int64)
    n_carriers, n_segments = carriers.shape[0], segments.shape[1]
    carrier_push = np.empty(max(n_carriers, 1))
    near_segment = np.empty(max(n_segments, 1), dtype=np.int64)
    m = 0
    for p in range(n_points):
        g = group[p]
        dx, dy = xy[p, 0] - ox, xy[p, 1] - oy
        u = (c * dx + s * dy) / res
        v = (-s * dx + c * dy) / res
        ix, iy = math.floor(u), math.floor(v)
        px, py = xy[p, 0], xy[p, 1]
        x0, x1, y0, y1 = px - margin, px + margin, py - margin, py + margin
        n_near = 0
        if n_segments and potential[12]:
            for seg in range(n_segments):
                if (
                    box[0, seg] <= x1
                    and box[2, seg] >= x0
                    and box[1, seg] <= y1
                    and box[3, seg] >= y0
                    and segment_group[seg] != g
                ):
                    near_segment[n_near] = seg
                    n_near += 1
        for slot in range(stencil):
            row, col = iy + slot // side - k, ix + slot % side - k
            du, dv = (col + 0.5) - u, (row + 0.5) - v
            if not (du * du + dv * dv <= reach2):
                continue
            if not (0 <= col < width and 0 <= row < height):
                continue
            static = statics[g, row, col]
            if not math.isfinite(static):
                continue
            if slot == centre:
                here[p] = m - bounds[p]
            a, b = (col + 0.5) * res, (row + 0.5) * res
            cx, cy = ox + c * a - s * b, oy + s * a + c * b
            cells[m, 0], cells[m, 1] = cx, cy
            total = 0.0
            if n_carriers and potential[8]:
                for j in range(n_carriers):
                    ex, ey = cx - carriers[j, 0], cy - carriers[j, 1]
                    gap = math.sqrt(ex * ex + ey * ey) - body
                    push = _repulsive(gap, potential[5], potential[6], potential[7], contact)
                    carrier_push[j] = 0.0 if carrier_group[j] == g else push
                total = pairwise_sum(carrier_push, n_carriers)
            if n_near:
                paths = 0.0
                run_owner, nearest = -1, 0.0
                for t in range(n_near):
                    seg = near_segment[t]
                    ex, ey = cx - segments[0, seg], cy - segments[1, seg]
                    ux, uy = segments[2, seg], segments[3, seg]
                    along = (ex * ux + ey * uy) * segments[4, seg]
                    along = min(max(along, 0.0), 1.0)
                    ex -= along * ux
                    ey -= along * uy
                    dist = math.sqrt(ex * ex + ey * ey)
                    if owner[seg] != run_owner:
                        if run_owner >= 0:
                            paths += _repulsive(
                                nearest - body, potential[9], potential[10], potential[11], contact
                            )
                        run_owner, nearest = owner[seg], dist
                    elif dist < nearest:
                        nearest = dist
                paths += _repulsive(
                    nearest - body, potential[9], potential[10], potential[11], contact
                )
                total = total + paths
            costs[m] = static + total
            m += 1
        bounds[p + 1] = m
    moved = xy.copy()
    a = 0
    while a < n_points:
        b = a + 1
        while b < n_points and group[b] == group[a]:
            b += 1
        _settle(cells, costs, bounds, here, xy, moved, fixed, a, b, potential, body, min_gap)
        a = b
    return moved


@njit(cache=True)
def _settle(
    cells: np.ndarray,
    costs: np.ndarray,
    bounds: np.ndarray,
    here: np.ndarray,
    xy: np.ndarray,
    moved: np.ndarray,
    fixed: np.ndarray,
    a: int,
    b: int,
    potential: np.ndarray,
    body: float,
    min_gap: float,
) -> None:  # pragma: no cover - compiled
    """Points a..b-1 (one group) moved one by one into `moved`: `step._settle`."""
    n_points = xy.shape[0]
    n = b - a
    f = fixed.shape[0] + n_points - n
    others = np.empty((f, 2))
    # Element by element: numba compiles 2-D slice assignments very slowly (seconds).
    k0 = fixed.shape[0]
    for j in range(k0):
        others[j, 0], others[j, 1] = fixed[j, 0], fixed[j, 1]
    for j in range(a):
        others[k0 + j, 0], others[k0 + j, 1] = moved[j, 0], moved[j, 1]
    for j in range(b, n_points):
        others[k0 + a + j - b, 0], others[k0 + a + j - b, 1] = moved[j, 0], moved[j, 1]
    lo, hi = bounds[a], bounds[b]
    rows = hi - lo
    half_eta, inverse_q, slope = potential[13], potential[14], potential[15]
    contact = potential[4]
    base = np.empty(rows)
    crowded = np.zeros(rows, dtype=np.bool_)
    push = np.empty((rows, n))
    near = np.empty((rows, n), dtype=np.bool_)
    scratch = np.empty(max(f, n, 1))
    for r in range(rows):
        cx, cy = cells[lo + r, 0], cells[lo + r, 1]
        for j in range(f):
            ex, ey = cx - others[j, 0], cy - others[j, 1]
            dist = math.sqrt(ex * ex + ey * ey)
            scratch[j] = _repulsive(dist - body, half_eta, inverse_q, slope, contact)
            if dist < min_gap:
                crowded[r] = True
        base[r] = costs[lo + r] + pairwise_sum(scratch, f)
        for j in range(n):
            ex, ey = cx - xy[a + j, 0], cy - xy[a + j, 1]
            dist = math.sqrt(ex * ex + ey * ey)
            push[r, j] = _repulsive(dist - body, half_eta, inverse_q, slope, contact)
            near[r, j] = dist < min_gap
    for i in range(n):
        first, last = bounds[a + i] - lo, bounds[a + i + 1] - lo
        best, best_cost = -1, math.inf
        for r in range(first, last):
            seen = 0
            blocked = crowded[r]
            for j in range(n):
                if j != i:
                    scratch[seen] = push[r, j]
                    seen += 1
                    blocked = blocked or near[r, j]
            cost = base[r] + pairwise_sum(scratch, seen)
            if r - first == here[a + i]:
                blocked = False  # staying put cannot bring two points closer
            if blocked:
                cost = math.inf
            # numpy's argmin: the first minimum (all inf: the first candidate).
            if best < 0 or cost < best_cost:
                best, best_cost = r, cost
        if best < 0 or not math.isfinite(best_cost) or best - first == here[a + i]:
            continue
        mx, my = cells[lo + best, 0], cells[lo + best, 1]
        moved[a + i, 0], moved[a + i, 1] = mx, my
        for r in range(last, rows):
            ex, ey = cells[lo + r, 0] - mx, cells[lo + r, 1] - my
            dist = math.sqrt(ex * ex + ey * ey)
            push[r, i] = _repulsive(dist - body, half_eta, inverse_q, slope, contact)
            near[r, i] = dist < min_gap

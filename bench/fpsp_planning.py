"""Benchmark: FPSP planning time per plan on the lab costmap, one search method per row.

Issue 4: a 10-minute, 5-carrier FPSP run must take under 5 s of wall time,
so a plan, done on events several times a second, should cost a few ms.
Each round puts 5 carriers on random cells of the lab costmap (seeded, at
least 0.6 m apart) with random goals, and plans them in fixed priority
order, each against the plans before it (report 4.4.4). The requests (start,
goal, prioritised mask) are made once and then answered by every method:

- `python-astar`: A* in pure Python with the octile distance as heuristic;
- `numpy-wavefront`: Bellman-Ford relaxation over the whole grid, one numpy
  pass per sweep over the 8 shifted neighbours, until nothing changes;
- `scipy-dijkstra`: scipy's C Dijkstra from the start over the masked graph
  (no early stop exists, so it settles every reachable cell);
- `field+dijkstra`: the goal's cached static field gives the cheapest
  static path; if the mask leaves it open it is the answer, otherwise
  scipy's Dijkstra as above;
- `label+dijkstra`: a connectivity check (`ndimage.label`), then scipy's
  Dijkstra as above (a blocked carrier costs only the check);
- `field+astar`: the shortcut, the connectivity check, then A* in Python
  with the field as heuristic; `/N` hands over to scipy's Dijkstra after N
  expansions;
- `cheapest_path` (SPICE's choice): the shortcut, the connectivity check,
  then scipy's Dijkstra.

Goals are either random cells (every goal new: its field is computed inside
the timed plan) or the lab's entries, exits and queue points (a few goals,
as in a run: fields are cached). Every method starts with an empty cache.
All methods must agree on the cost of every plan (they are all exact), and
every path is checked with the independent `path_is_clear`. Also timed: the
mask alone and the whole `FpspPlanner.plan` call.

    .venv/bin/python bench/fpsp_planning.py [--seed N] [--rounds R]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from heapq import heappop, heappush

import numpy as np
import numpy.typing as npt

from spice.floor import Costmap, build_costmap
from spice.scenario import load_scenario
from spice.traffic.fpsp import FpspPlanner, path_is_clear, prioritised_mask
from spice.traffic.fpsp.graph import COST_SCALE, CostGraph
from spice.traffic.fpsp.search import cheapest_path, connected, dijkstra_path, static_path

CARRIERS = 5
SPACING = 0.6  # metres between any two starts or goals of a round

Method = Callable[[CostGraph, int, int, npt.NDArray[np.bool_]], list[int] | None]


@dataclass(frozen=True)
class Request:
    """One planning request: nodes and the open nodes (static, exemptions, mask applied)."""

    start: int
    goal: int
    open_: npt.NDArray[np.bool_]


def python_astar(
    graph: CostGraph, s: int, g: int, open_: npt.NDArray[np.bool_]
) -> list[int] | None:
    """Plain A*, octile heuristic (admissible: every step costs at least its length)."""
    gx, gy = graph.cells([g])
    gx0, gy0 = int(gx[0]), int(gy[0])
    iy_of, ix_of = np.divmod(graph.cell_of, graph.width)
    xs, ys = ix_of.tolist(), iy_of.tolist()
    res, diag = graph.resolution, math.sqrt(2) - 1
    blocked = (~open_).tolist()
    best, parent = {s: 0.0}, {s: -1}
    heap = [(0.0, s)]
    while heap:
        _, u = heappop(heap)
        if u == g:
            path = [g]
            while parent[path[-1]] >= 0:
                path.append(parent[path[-1]])
            return path[::-1]
        for k in range(graph.indptr[u], graph.indptr[u + 1]):
            v = graph.neighbours[k]
            if blocked[v]:
                continue
            cost = best[u] + graph.weights[k]
            if cost < best.get(v, math.inf):
                best[v], parent[v] = cost, u
                dx, dy = abs(xs[v] - gx0), abs(ys[v] - gy0)
                heappush(heap, (cost + res * (max(dx, dy) + diag * min(dx, dy)), v))
    return None


def numpy_wavefront(
    graph: CostGraph, s: int, g: int, open_: npt.NDArray[np.bool_]
) -> list[int] | None:
    """Relax all cells at once from the goal until stable, then descend from the start."""
    h, w = graph.height, graph.width
    is_open = np.zeros(h * w, dtype=bool)
    is_open[graph.cell_of[open_]] = True
    is_open = is_open.reshape(h, w)
    cost = np.pad(graph.cost, 1, constant_values=254.0)
    dist = np.full((h + 2, w + 2), np.inf)
    gy, gx = divmod(int(graph.cell_of[g]), w)
    dist[gy + 1, gx + 1] = 0.0
    steps = []
    for dy, dx in ((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx):
        there = (slice(1 + dy, h + 1 + dy), slice(1 + dx, w + 1 + dx))
        mean = (graph.cost + cost[there]) / 2
        steps.append((there, math.hypot(dx, dy) * graph.resolution * (1 + mean / COST_SCALE)))
    while True:
        inner = dist[1:-1, 1:-1]
        best = inner.copy()
        for there, step in steps:
            np.minimum(best, dist[there] + step, out=best)
        best[~is_open] = np.inf
        best[gy, gx] = 0.0
        if np.array_equal(best, inner):
            break
        dist[1:-1, 1:-1] = best
    return _descend(graph, dist[1:-1, 1:-1].ravel()[graph.cell_of], s, g)


def _descend(graph: CostGraph, dist: npt.NDArray[np.float64], s: int, g: int) -> list[int] | None:
    """Greedy descent of a distance field: each step to the neighbour with the cheapest way on."""
    if not math.isfinite(dist[s]):
        return None
    path = [s]
    while path[-1] != g:
        u = path[-1]
        ks = range(graph.indptr[u], graph.indptr[u + 1])
        k = min(ks, key=lambda k: graph.weights[k] + dist[graph.neighbours[k]])
        path.append(graph.neighbours[k])
    return path


def field_dijkstra(
    graph: CostGraph, s: int, g: int, open_: npt.NDArray[np.bool_]
) -> list[int] | None:
    """The cached static path when the mask leaves it open, else scipy's Dijkstra."""
    shortcut = static_path(graph, graph.field(g), s)
    if shortcut is not None and bool(open_[shortcut].all()):
        return shortcut
    return dijkstra_path(graph, s, g, open_)


_HEURISTICS: dict[tuple[int, int], list[float]] = {}  # per graph and goal, like the field


def astar(
    graph: CostGraph,
    start: int,
    goal: int,
    blocked: bytearray,
    heuristic: list[float],
    budget: int | None = None,
) -> tuple[list[int] | None, bool]:
    """A* from `start` to `goal` avoiding `blocked` nodes; `heuristic` must be admissible.

    Returns (path or None, finished): `finished` is False when the search
    stopped after `budget` expansions without an answer.
    """
    indptr, neighbours, weights = graph.indptr, graph.neighbours, graph.weights
    inf = float("inf")
    best = {start: 0.0}
    parent = {start: -1}
    heap: list[tuple[float, float, int]] = [(0.0, -0.0, start)]
    left = -1 if budget is None else budget
    while heap:
        _, minus_g, u = heappop(heap)
        g = -minus_g
        if u == goal:
            return _unwind(parent, goal), True
        if g > best[u]:
            continue  # a stale entry: u was reached more cheaply since
        if left == 0:
            return None, False
        left -= 1
        for k in range(indptr[u], indptr[u + 1]):
            v = neighbours[k]
            if blocked[v]:
                continue
            h = heuristic[v]
            if h == inf:
                continue  # the goal cannot be reached from v even statically
            cost = g + weights[k]
            if cost < best.get(v, inf):
                best[v] = cost
                parent[v] = u
                heappush(heap, (cost + h, -cost, v))
    return None, True


def _unwind(parent: dict[int, int], goal: int) -> list[int]:
    path = [goal]
    while (node := parent[path[-1]]) >= 0:
        path.append(node)
    path.reverse()
    return path


def field_astar(budget: int | None) -> Method:
    """The cached static path when open, else label check, else A* (field heuristic)."""

    def method(graph: CostGraph, s: int, g: int, open_: npt.NDArray[np.bool_]) -> list[int] | None:
        field = graph.field(g)
        shortcut = static_path(graph, field, s)
        if shortcut is not None and bool(open_[shortcut].all()):
            return shortcut
        if not connected(graph, s, g, open_):
            return None
        blocked = bytearray((~open_).tobytes())
        heuristic = _HEURISTICS.setdefault((id(graph), g), field.distance.tolist())
        path, finished = astar(graph, s, g, blocked, heuristic, budget)
        return path if finished else dijkstra_path(graph, s, g, open_)

    return method


def label_dijkstra(
    graph: CostGraph, s: int, g: int, open_: npt.NDArray[np.bool_]
) -> list[int] | None:
    """No field: the connectivity check, then scipy's Dijkstra from the start."""
    return dijkstra_path(graph, s, g, open_) if connected(graph, s, g, open_) else None


METHODS: dict[str, Method] = {
    "python-astar": python_astar,
    "numpy-wavefront": numpy_wavefront,
    "scipy-dijkstra": dijkstra_path,
    "label+dijkstra": label_dijkstra,
    "field+dijkstra": field_dijkstra,
    "field+astar": field_astar(None),
    **{f"field+astar/{n}": field_astar(n) for n in (100, 500)},
    "cheapest_path": cheapest_path,
}
SLOW = {"python-astar", "numpy-wavefront"}  # timed on the first 50 requests only


def lab_costmap() -> tuple[Costmap, list[tuple[float, float]]]:
    """The lab costmap and its workstations' entries, exits and queue points."""
    scenario = load_scenario("lab")
    geometries = [w.geometry() for w in scenario.workstations]
    poses = [p for geo in geometries for p in (geo.entry, geo.exit, *geo.queue_points)]
    return build_costmap(scenario.floor_map(), geometries), [(p.x, p.y) for p in poses]


def spread_points(
    rng: np.random.Generator, pool: npt.NDArray[np.float64], count: int, taken: list[npt.NDArray]
) -> list[npt.NDArray[np.float64]]:
    """`count` points of `pool` at least SPACING from each other and from `taken`."""
    chosen: list[npt.NDArray[np.float64]] = []
    for k in rng.permutation(len(pool)):
        point = pool[k]
        if all(np.hypot(*(point - q)) >= SPACING for q in taken + chosen):
            chosen.append(point)
            if len(chosen) == count:
                break
    return chosen


def requests(costmap: Costmap, goal_pool: npt.NDArray, rounds: int, seed: int) -> list[Request]:
    """The planning requests of `rounds` rounds of 5 carriers planned in priority order."""
    rng = np.random.default_rng(seed)
    planner = FpspPlanner(costmap)
    graph = planner.graph
    iy, ix = np.nonzero(costmap.cost < 200)  # starts on ordinary floor, not in an apron
    floor = np.column_stack(costmap.cell_to_world(ix, iy))
    out = []
    for _ in range(rounds):
        starts = spread_points(rng, floor, CARRIERS, [])
        goals = spread_points(rng, goal_pool, CARRIERS, starts)
        plans: list[tuple[tuple[float, float], ...]] = []
        for k, (start, goal) in enumerate(zip(starts, goals, strict=False)):
            others = [xy for j, xy in enumerate(starts) if j != k]
            mask = prioritised_mask(costmap, plans, others)
            (sx, gx), (sy, gy) = costmap.world_to_cell([start[0], goal[0]], [start[1], goal[1]])
            s, g = graph.node(int(sx), int(sy)), graph.node(int(gx), int(gy))
            assert s is not None and g is not None
            open_ = graph.passable.copy()
            open_[[s, g]] = True
            open_ &= ~mask.ravel()[graph.cell_of]
            if open_[s] and open_[g]:
                out.append(Request(s, g, open_))
            path = planner.path(tuple(start), tuple(goal), mask)
            if path is not None:
                plans.append(path)
    return out


def time_method(costmap: Costmap, name: str, reqs: list[Request]) -> tuple[list[float], list]:
    """Milliseconds per request and the paths, on a fresh graph (empty field cache)."""
    graph = CostGraph(costmap.cost, costmap.resolution)
    method = METHODS[name]
    times, paths = [], []
    for r in reqs[:50] if name in SLOW else reqs:
        t = time.perf_counter()
        paths.append(method(graph, r.start, r.goal, r.open_))
        times.append(1e3 * (time.perf_counter() - t))
    return times, paths


def summary(ms: list[float]) -> str:
    ordered = sorted(ms)
    p95 = ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]
    return (
        f"n={len(ms):4d} mean={statistics.fmean(ms):7.3f} p50={ordered[len(ordered) // 2]:7.3f} "
        f"p95={p95:7.3f} max={ordered[-1]:7.3f}"
    )


def closed_raster(graph: CostGraph, open_: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
    """The closed cells of a request as a raster, for the independent check."""
    closed = np.ones(graph.height * graph.width, dtype=bool)
    closed[graph.cell_of[open_]] = False
    return closed.reshape(graph.height, graph.width)


def compare(costmap: Costmap, label: str, reqs: list[Request]) -> None:
    """Time every method on `reqs`; check costs against `scipy-dijkstra`, paths with the oracle."""
    graph = CostGraph(costmap.cost, costmap.resolution)
    _, reference = time_method(costmap, "scipy-dijkstra", reqs)
    for name in METHODS:
        times, paths = time_method(costmap, name, reqs)
        bad = 0
        for r, path, ref in zip(reqs, paths, reference, strict=False):
            if (path is None) != (ref is None):
                bad += 1
            elif path is not None and ref is not None:
                ix, iy = graph.cells(path)
                world = np.column_stack(costmap.cell_to_world(ix, iy))
                same = math.isclose(graph.path_cost(path), graph.path_cost(ref), rel_tol=1e-9)
                bad += not (same and path_is_clear(world, closed_raster(graph, r.open_), costmap))
        found = sum(p is not None for p in paths)
        print(f"{label:18s} {name:16s} {summary(times)} found={found} disagree={bad}")


def whole_plans(costmap: Costmap, goal_pool: npt.NDArray, rounds: int, seed: int) -> None:
    """Time `prioritised_mask` and the whole `FpspPlanner.plan` call, rounds as in `requests`."""
    rng = np.random.default_rng(seed)
    planner = FpspPlanner(costmap)
    iy, ix = np.nonzero(costmap.cost < 200)
    floor = np.column_stack(costmap.cell_to_world(ix, iy))
    mask_ms, plan_ms, outcomes = [], [], {"path": 0, "wait": 0, "fail": 0}
    for _ in range(rounds):
        starts = spread_points(rng, floor, CARRIERS, [])
        goals = spread_points(rng, goal_pool, CARRIERS, starts)
        names = [f"polybot{k + 1:02d}" for k in range(len(starts))]
        robots = {n: (float(p[0]), float(p[1])) for n, p in zip(names, starts, strict=False)}
        plans: dict[str, tuple[tuple[float, float], ...]] = {}
        for name, goal in zip(names, goals, strict=False):
            others = [xy for who, xy in robots.items() if who != name]
            t = time.perf_counter()
            prioritised_mask(costmap, list(plans.values()), others)
            mask_ms.append(1e3 * (time.perf_counter() - t))
            t = time.perf_counter()
            result = planner.plan(
                name,
                robots[name],
                (float(goal[0]), float(goal[1])),
                plans_of_higher=plans,
                robots=robots,
            )
            plan_ms.append(1e3 * (time.perf_counter() - t))
            outcomes[result.outcome] += 1
            if result.outcome == "path":
                plans[name] = result.path
    print(f"{'':18s} {'mask only':16s} {summary(mask_ms)}")
    counts = " ".join(f"{k}={v}" for k, v in outcomes.items())
    print(f"{'':18s} {'FpspPlanner.plan':16s} {summary(plan_ms)} {counts}")


def main() -> None:
    """Print one line per goal regime and method."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2023)
    parser.add_argument("--rounds", type=int, default=200)
    args = parser.parse_args()
    costmap, poses = lab_costmap()
    iy, ix = np.nonzero(costmap.cost < 254)
    random_pool = np.column_stack(costmap.cell_to_world(ix, iy))
    print("ms per plan, lab costmap 191 x 129 cells, 5 carriers per round, fixed priority")
    for label, pool in (("random goals", random_pool), ("workstation goals", np.array(poses))):
        reqs = requests(costmap, pool, args.rounds, args.seed)
        compare(costmap, label, reqs)
        whole_plans(costmap, pool, args.rounds, args.seed)


if __name__ == "__main__":
    main()

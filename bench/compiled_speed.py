"""The compiled kernels against the code they replaced, call for call (issue 21).

    .venv/bin/python bench/compiled_speed.py [--problems 300] [--steps 300]

Three pairs, each on the same inputs, after a first call of each (which loads
or compiles the kernels; `spice.compiled.warm` times that alone):

- FPSP's search around closed cells: `search.dijkstra_path` (A*, then the
  sweep) against `search.scipy_dijkstra_path` (scipy over the masked graph),
  on the searches of a 5-carrier 10-minute fpsp-sq run (seed 1; their goals'
  fields made by the run); both must return the same paths;
- one update of the report's queue points (12 on the lab, 5 carriers, 3
  paths): `step.advance` against the numpy formulation the tests keep;
- one move of the lab code's queue points: `LabQueueFloor.step` against its
  numpy formulation, three plans kept from move to move as in a run.

Prints microseconds per call and the ratio.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from spice.compiled import warm
from spice.floor import Pose2D
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate
from spice.scenario import load_scenario
from spice.traffic.fpsp import search
from spice.traffic.fpsp.graph import CostGraph
from spice.traffic.fpsp.search import dijkstra_path, scipy_dijkstra_path
from spice.traffic.queues.dynamic import scenario_queue_floor
from spice.traffic.queues.lab_field import PERIOD_NS, LabQueueFloor
from spice.traffic.queues.step import advance
from spice.traffic.queues.traffic import Traffic
from tests.traffic import lab_queue_numpy, queue_step_numpy


def run_searches() -> tuple[CostGraph, list[tuple[int, int, np.ndarray]]]:
    """The searches around closed cells of a 5-carrier 10-minute fpsp-sq run (seed 1):
    the graph, and each search's start, goal and open nodes, the goals' fields made."""
    found: list[tuple[int, int, np.ndarray]] = []
    graphs: list[CostGraph] = []
    original = search.dijkstra_path

    def record(graph: CostGraph, start: int, goal: int, open_: np.ndarray, field=None):  # type: ignore[no-untyped-def]
        found.append((start, goal, open_.copy()))
        graphs[:] = [graph]
        return original(graph, start, goal, open_, field)

    search.dijkstra_path = record  # type: ignore[assignment]
    try:
        with tempfile.TemporaryDirectory() as tmp:
            config = RunConfig(strategy="fpsp-sq", carriers=5, duration_s=600.0, seed=1)
            simulate(config, Path(tmp) / "run.mcap")
    finally:
        search.dijkstra_path = original  # type: ignore[assignment]
    return graphs[0], found


def per_call(calls: list[Callable[[], object]]) -> float:
    """Microseconds per call, best of three passes over the calls."""
    best = float("inf")
    for _ in range(3):
        started = time.perf_counter()
        for call in calls:
            call()
        best = min(best, (time.perf_counter() - started) / len(calls) * 1e6)
    return best


def main() -> None:
    """Time the three pairs and print them."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--problems", type=int, default=300)
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"kernels compiled or loaded in {warm():.2f} s")
    rows = []
    graph, searches = run_searches()
    for start, goal, open_ in searches:
        assert dijkstra_path(graph, start, goal, open_) == scipy_dijkstra_path(
            graph, start, goal, open_
        )
    rows.append(
        (
            f"FPSP search, {len(searches)} of a run",
            per_call([lambda p=p: dijkstra_path(graph, *p) for p in searches]),
            per_call([lambda p=p: scipy_dijkstra_path(graph, *p) for p in searches]),
        )
    )
    floor = scenario_queue_floor(load_scenario("lab"))
    first = next(iter(floor.fields.values()))
    homes = floor.initial_points()
    xy = np.array([(p.x, p.y) for n in floor.fields for p in homes[n]])
    group = np.repeat(np.arange(len(floor.fields)), [len(homes[n]) for n in floor.fields])
    rng = np.random.default_rng(1)
    updates = []
    for _ in range(args.steps):
        where = xy[rng.integers(0, len(xy), 5)] + rng.normal(0.0, 0.5, (5, 2))
        lines = [xy[rng.integers(0, len(xy), 4)] + rng.normal(0.0, 0.3, (4, 2)) for _ in range(3)]
        traffic = Traffic.of(where, lines, [-1, 0, 1, 2, -1], [0, -1, 3])
        updates.append((xy + rng.normal(0.0, 0.1, xy.shape), traffic))
    reach = first.params.max_speed * 0.3

    def step(fn: Callable[..., object], points: np.ndarray, traffic: Traffic) -> object:
        none = np.empty((0, 2))
        return fn(floor.statics, first, first.params, points, group, none, traffic, reach)

    rows.append(
        (
            "report's queue points, one update",
            per_call([lambda u=u: step(advance, *u) for u in updates]),
            per_call([lambda u=u: step(queue_step_numpy.advance, *u) for u in updates]),
        )
    )
    scenario = load_scenario("lab")
    lab_floor = LabQueueFloor(
        scenario.floor_map(), {w.id: w.geometry() for w in scenario.workstations}
    )
    moves = []
    plans: dict[str, np.ndarray] = {}
    for _ in range(max(args.steps // 10, 1)):
        points = {
            ws: tuple(Pose2D(p.x + rng.normal(0, 0.3), p.y + rng.normal(0, 0.3)) for p in pts)
            for ws, pts in lab_floor.initial_points().items()
        }
        spots = [p for pts in points.values() for p in pts]
        carriers = {f"c{k}": (spots[k].x + 0.4, spots[k].y) for k in range(5)}
        # The plans stay (a run's change a few times a minute; their repulsion is kept).
        plans = plans or {
            f"c{k}": np.array([(p.x, p.y) for p in spots[k : k + 4]]) for k in range(3)
        }
        moves.append((points, carriers, plans))
    rows.append(
        (
            "lab code's queue points, one move",
            per_call(
                [
                    lambda m=m: lab_floor.step(m[0], PERIOD_NS / 1e9, m[1], m[2], queued={})
                    for m in moves
                ]
            ),
            per_call([lambda m=m: lab_queue_numpy.step(lab_floor, *m, {}) for m in moves]),
        )
    )
    print(f"{'':<38} {'compiled us':>12} {'before us':>10} {'speed-up':>9}")
    for name, now, before in rows:
        print(f"{name:<38} {now:>12.1f} {before:>10.1f} {before / now:>8.1f}x")


if __name__ == "__main__":
    main()

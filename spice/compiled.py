"""SPICE's compiled kernels (numba), compiled once per machine and cached.

FPSP's searches (`spice.traffic.fpsp.kernel`), the dynamic queue points
(`spice.traffic.queues.kernel`, `lab_kernel`; issue 21) and STAP's rolling-horizon
planner for large fleets (`spice.traffic.stap.rolling_kernel`; issue 18) run as
loops compiled by numba. numba compiles each the first time it runs, about 12 s for all of
them on a 2-core machine, and keeps the machine code in `__pycache__` beside
the source (or numba's user cache where that is read-only); every later
process loads it in a fraction of a second. `warm` does that first run on
small inputs, so setting up (`python3 dev.py ...`) pays it once instead of
the first FPSP run, or every test worker at the same time.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["warm"]


def warm() -> float:
    """Compile (or load) every kernel by running each once on the lab; the seconds."""
    from spice.floor import build_costmap
    from spice.scenario import load_scenario
    from spice.traffic.fpsp import FpspPlanner
    from spice.traffic.fpsp.search import dijkstra_path, static_route
    from spice.traffic.queues.dynamic import scenario_queue_floor
    from spice.traffic.queues.kernel import pairwise_sum
    from spice.traffic.queues.lab_field import LabQueueFloor
    from spice.traffic.stap.rolling import solve_rolling

    started = time.perf_counter()
    pairwise_sum(np.ones(200), 200)
    scenario = load_scenario("lab")
    stations = {w.id: w.geometry() for w in scenario.workstations}
    planner = FpspPlanner(build_costmap(scenario.floor_map(), stations.values()))
    # Blocked by a higher plan and a robot: the field, A*, the sweep, the stamps, the fill.
    planner.plan(
        "a",
        (1.0, 1.0),
        (2.0, 3.0),
        plans_of_higher={"b": [(1.5, 0.5), (1.5, 5.0)]},
        robots={"c": (2.0, 2.0)},
    )
    graph = planner.graph
    start, goal = (planner.costmap.cell_of(x, y) for x, y in ((1.0, 1.0), (4.0, 3.0)))
    s, g = graph.node(*start), graph.node(*goal)
    if s is not None and g is not None:
        route, field = static_route(graph, s, g)
        if route is not None and len(route) > 2:  # its middle closed: the way round
            open_ = graph.passable.copy()
            open_[route[len(route) // 2]] = False
            dijkstra_path(graph, s, g, open_, field)
    lane = {"c": np.array([[1.0, 1.0], [2.0, 2.0]])}
    floor = scenario_queue_floor(scenario)
    floor.step(floor.initial_points(), 0.3, {"c": (1.0, 1.0)}, lane)
    lab = LabQueueFloor(scenario.floor_map(), stations)
    lab.step(lab.initial_points(), 1.2, {"c": (1.0, 1.0)}, lane)
    # Two agents swapping corners of an open 3 x 3 floor: the distances, searches, waits.
    solve_rolling(np.zeros((3, 3), dtype=bool), [(0, 0), (2, 2)], [(2, 2), (0, 0)])
    return time.perf_counter() - started

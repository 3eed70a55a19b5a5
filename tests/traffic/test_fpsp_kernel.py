"""FPSP's compiled search and stamps give scipy's paths and numpy's masks."""

from __future__ import annotations

from functools import cache

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.floor import Costmap, build_costmap
from spice.scenario import load_scenario
from spice.traffic.fpsp import prioritised_mask
from spice.traffic.fpsp.graph import CostGraph
from spice.traffic.fpsp.mask import sample_path
from spice.traffic.fpsp.search import (
    _untied,
    connected,
    dijkstra_path,
    labelled,
    scipy_dijkstra_path,
    static_path,
)


@cache
def lab() -> tuple[Costmap, CostGraph]:
    scenario = load_scenario("lab")
    costmap = build_costmap(scenario.floor_map(), [w.geometry() for w in scenario.workstations])
    return costmap, CostGraph(costmap.cost, costmap.resolution)


def _problem(seed: int) -> tuple[int, int, np.ndarray]:
    """A start, a goal and the open nodes around 1-4 robots and 0-2 higher plans."""
    costmap, graph = lab()
    rng = np.random.default_rng(seed)
    cells = np.flatnonzero(graph.passable)
    start, goal = (int(n) for n in rng.choice(cells, 2, replace=False))

    def world(node: int) -> tuple[float, float]:
        iy, ix = divmod(int(graph.cell_of[node]), graph.width)
        x, y = costmap.cell_to_world(ix, iy)
        return float(x), float(y)

    robots = [world(int(n)) for n in rng.choice(cells, int(rng.integers(1, 5)))]
    plans = []
    for _ in range(int(rng.integers(0, 3))):
        a, b = (int(n) for n in rng.choice(cells, 2))
        line = static_path(graph, graph.field(b), a)
        if line:
            plans.append([world(n) for n in line])
    closed = prioritised_mask(costmap, plans, robots, 0.35, 0.47)
    open_ = graph.passable & ~closed.ravel()[graph.cell_of]
    open_[[start, goal]] = True
    return start, goal, open_


@settings(max_examples=300)
@given(st.integers(0, 2**32 - 1))
def test_the_compiled_search_finds_scipys_path_node_for_node(seed: int) -> None:
    _, graph = lab()
    start, goal, open_ = _problem(seed)
    path = dijkstra_path(graph, start, goal, open_)
    assert path == scipy_dijkstra_path(graph, start, goal, open_)
    if path is not None:
        assert path[0] == start and path[-1] == goal and bool(open_[path].all())


def test_most_lab_problems_have_a_way_round_the_others() -> None:
    _, graph = lab()
    found = sum(dijkstra_path(graph, *_problem(seed)) is not None for seed in range(100))
    assert found > 50  # the property above is tested on paths, not only on refusals


@settings(max_examples=100)
@given(
    st.lists(st.tuples(st.floats(-0.5, 3.0), st.floats(-0.5, 2.0)), max_size=12),
    st.sampled_from([0.0, 0.07, 0.25, 0.35, 0.47]),
)
def test_stamps_close_the_cells_within_the_radius_of_each_points_cell(
    points: list[tuple[float, float]], radius: float
) -> None:
    costmap = Costmap(np.zeros((30, 50), dtype=np.uint8), 0.05)
    mask = prioritised_mask(costmap, [], points, 0.0, radius)
    expected = np.zeros(costmap.shape, dtype=bool)
    iy, ix = np.mgrid[0 : costmap.shape[0], 0 : costmap.shape[1]]
    r = round(radius / 0.05, 9)
    for x, y in points:
        (cx,), (cy,) = costmap.world_to_cell([x], [y])
        expected |= (ix - cx) ** 2 + (iy - cy) ** 2 <= r * r + 1e-9
    assert (mask == expected).all()


@settings(max_examples=150)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.3, 0.6, 0.8]))
def test_the_flood_fill_joins_what_labelling_the_regions_joins(seed: int, closed: float) -> None:
    _, graph = lab()
    rng = np.random.default_rng(seed)
    open_ = graph.passable & (rng.random(graph.size) >= closed)
    cells = np.flatnonzero(graph.passable)
    start, goal = (int(n) for n in rng.choice(cells, 2))
    open_[[start, goal]] = rng.random(2) >= 0.1  # now and then a closed end
    assert connected(graph, start, goal, open_) == labelled(graph, start, goal, open_)


def test_a_near_field_has_scipys_distances_and_its_untied_hops() -> None:
    _, graph = lab()
    rng = np.random.default_rng(7)
    cells = np.flatnonzero(graph.passable)
    checked = 0
    for start, goal in rng.choice(cells, (40, 2)):
        start, goal = int(start), int(goal)
        graph.forget()
        near = graph.near_field(goal, start)
        full = graph.field(goal)
        assert not near.by_scipy and near.covers(start, graph)
        known = np.isfinite(near.distance)
        assert (near.distance[known] == full.distance[known]).all()  # to the last bit
        beyond = full.distance[~known]
        assert ((beyond > near.limit) | np.isinf(beyond)).all()
        path = static_path(graph, near, start)
        assert path == static_path(graph, full, start) or not _untied(graph, near, path)
        checked += path is not None
    assert checked > 30


@settings(max_examples=100)
@given(
    st.lists(
        st.lists(st.tuples(st.floats(-0.5, 3.0), st.floats(-0.5, 2.0)), max_size=8), max_size=4
    ),
    st.sampled_from([0.0, 0.35, 0.47]),
)
def test_paths_are_stamped_at_every_sample_of_sample_path(
    paths: list[list[tuple[float, float]]], radius: float
) -> None:
    costmap = Costmap(np.zeros((30, 50), dtype=np.uint8), 0.05)
    mask = prioritised_mask(costmap, paths, [], radius)
    samples = [sample_path(path, 0.025) for path in paths]
    points = np.concatenate(samples) if samples else np.empty((0, 2))
    expected = prioritised_mask(costmap, [], points, 0.0, radius)  # each sample a robot
    assert (mask == expected).all()

"""FPSP: cheapest paths, prioritised masks, the wait condition, priority schemes (report 4.4.4)."""

from __future__ import annotations

import math
from heapq import heappop, heappush
from itertools import pairwise

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.floor import LETHAL, Costmap, OccupancyMap, build_costmap
from spice.scenario import load_scenario
from spice.traffic import TrafficError
from spice.traffic.fpsp import (
    SCHEMES,
    FpspPlanner,
    FpspResult,
    Path,
    path_is_clear,
    plan_path,
    prioritised_mask,
    priority_order,
    promote,
    straight_line,
)

RES = 0.05
SCALE = 62.5  # Nav2 NavFn's weighting, restated here so the oracle does not import it


def brute_force_cost(
    cost: npt.NDArray[np.uint8],
    start: tuple[int, int],
    goal: tuple[int, int],
    closed: npt.NDArray[np.bool_],
) -> float:
    """Dijkstra over (ix, iy) cells written plainly: the cheapest cost, inf if none."""
    height, width = cost.shape

    def open_(ix: int, iy: int) -> bool:
        if not (0 <= ix < width and 0 <= iy < height) or closed[iy, ix]:
            return False
        return cost[iy, ix] < LETHAL or (ix, iy) in (start, goal)

    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (ix, iy) = heappop(heap)
        if (ix, iy) == goal:
            return d
        if d > best[(ix, iy)]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = ix + dx, iy + dy
                if (dx or dy) and open_(nx, ny):
                    nd = d + step_cost(cost, (ix, iy), (nx, ny))
                    if nd < best.get((nx, ny), math.inf):
                        best[(nx, ny)] = nd
                        heappush(heap, (nd, (nx, ny)))
    return math.inf


def step_cost(cost: npt.NDArray[np.uint8], a: tuple[int, int], b: tuple[int, int]) -> float:
    mean = (float(cost[a[1], a[0]]) + float(cost[b[1], b[0]])) / 2
    return math.hypot(a[0] - b[0], a[1] - b[1]) * RES * (1 + mean / SCALE)


def cells_of(costmap: Costmap, path: Path) -> list[tuple[int, int]]:
    ix, iy = costmap.world_to_cell([p[0] for p in path], [p[1] for p in path])
    cells = list(zip(ix.tolist(), iy.tolist(), strict=True))
    return [c for k, c in enumerate(cells) if k == 0 or c != cells[k - 1]]


def centre(costmap: Costmap, ix: int, iy: int) -> tuple[float, float]:
    x, y = costmap.cell_to_world(ix, iy)
    return (float(x), float(y))


@st.composite
def small_problems(draw: st.DrawFn) -> tuple[Costmap, tuple[int, int], tuple[int, int], np.ndarray]:
    """A random cost grid up to 12 x 12 (a third lethal), a start, a goal and a closed mask."""
    width, height = draw(st.integers(2, 12)), draw(st.integers(2, 12))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    cost = rng.integers(0, 253, size=(height, width)).astype(np.uint8)
    cost[rng.random((height, width)) < draw(st.sampled_from([0.0, 0.2, 0.35]))] = LETHAL
    closed = rng.random((height, width)) < draw(st.sampled_from([0.0, 0.1]))
    start = (draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1)))
    goal = (draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1)))
    closed[start[1], start[0]] = closed[goal[1], goal[0]] = False
    return Costmap(cost, RES), start, goal, closed


@settings(max_examples=300, deadline=None)
@given(small_problems())
def test_plans_are_cheapest_by_brute_force_and_never_cross_lethal_cells(
    problem: tuple[Costmap, tuple[int, int], tuple[int, int], np.ndarray],
) -> None:
    costmap, start, goal, closed = problem
    path = plan_path(costmap, centre(costmap, *start), centre(costmap, *goal), closed)
    expected = brute_force_cost(costmap.cost, start, goal, closed)
    if path is None:
        assert expected == math.inf
        return
    cells = cells_of(costmap, path)
    assert cells[0] == start and cells[-1] == goal
    assert all(max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1 for a, b in pairwise(cells))
    got = sum(step_cost(costmap.cost, a, b) for a, b in pairwise(cells))
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert path_is_clear(path, costmap.lethal, costmap, exempt_ends=True)
    assert path_is_clear(path, closed, costmap)


def test_path_runs_from_the_exact_start_to_the_exact_goal_through_cell_centres() -> None:
    costmap = Costmap(np.zeros((10, 10), dtype=np.uint8), RES)
    path = plan_path(costmap, (0.012, 0.013), (0.31, 0.02))
    assert path is not None
    assert path[0] == (0.012, 0.013) and path[-1] == (0.31, 0.02)
    assert all(math.isclose((x / RES) % 1, 0.5) for x, _ in path[1:-1])


# -- the lab ------------------------------------------------------------------


@pytest.fixture(scope="module")
def lab() -> tuple[Costmap, FpspPlanner]:
    scenario = load_scenario("lab")
    geometries = [w.geometry() for w in scenario.workstations]
    costmap = build_costmap(scenario.floor_map(), geometries)
    return costmap, FpspPlanner(costmap)


def test_the_entry_pose_on_the_footprint_edge_can_be_planned_to(
    lab: tuple[Costmap, FpspPlanner],
) -> None:
    costmap, planner = lab
    station = load_scenario("lab").workstation("lid_cell").geometry()
    start = (4.25, 1.25)
    to_entry = planner.path(start, (station.entry.x, station.entry.y))
    assert to_entry is not None and to_entry[-1] == (station.entry.x, station.entry.y)
    assert path_is_clear(to_entry, costmap.lethal, costmap, exempt_ends=True)
    from_exit = planner.path((station.exit.x - 0.001, station.exit.y), start)
    assert from_exit is not None  # localised a hair inside the footprint: still leaves
    # Deep inside the footprint every neighbour is lethal: the report's "stuck in workstation".
    assert planner.path((station.processing.x, station.processing.y), start) is None


def test_planning_is_deterministic_whatever_was_planned_before(
    lab: tuple[Costmap, FpspPlanner],
) -> None:
    costmap, _ = lab
    pairs = [((4.25, 1.25), (6.4, 4.75)), ((1.0, 3.2), (7.6, 4.75)), ((3.1, 1.75), (1.9, 4.75))]
    robots = {"polybot02": (3.0, 3.25), "polybot03": (5.5, 3.0)}

    def run(order: list[int]) -> dict[int, FpspResult]:
        planner = FpspPlanner(build_costmap_like(costmap))
        return {
            k: planner.plan("polybot01", *pairs[k], plans_of_higher={}, robots=robots)
            for k in order
        }

    assert run([0, 1, 2]) == run([2, 1, 0]) == run([1, 0, 2])


def build_costmap_like(costmap: Costmap) -> Costmap:
    """A new costmap object with the same costs (so the planner builds everything anew)."""
    return Costmap(costmap.cost, costmap.resolution, costmap.origin)


# -- priority masks -----------------------------------------------------------


def test_mask_closes_cells_within_the_radii_of_plans_and_robots() -> None:
    costmap = Costmap(np.zeros((60, 80), dtype=np.uint8), RES)
    plan = straight_line(centre(costmap, 10, 30), centre(costmap, 60, 30))
    robot = centre(costmap, 40, 10)
    mask = prioritised_mask(costmap, [plan], [robot])
    x, y = costmap.cell_to_world(*np.meshgrid(np.arange(80), np.arange(60)))
    points = np.array(plan)
    to_plan = np.min(np.hypot(x[..., None] - points[:, 0], y[..., None] - points[:, 1]), axis=-1)
    to_robot = np.hypot(x - robot[0], y - robot[1])
    expected = (to_plan <= 0.35 + 1e-9) | (to_robot <= 0.25 + 1e-9)
    np.testing.assert_array_equal(mask, expected)


def test_mask_covers_a_sparse_path_between_its_points_and_clips_at_the_map_edge() -> None:
    costmap = Costmap(np.zeros((20, 100), dtype=np.uint8), RES)
    mask = prioritised_mask(costmap, [[(0.025, 0.025), (4.975, 0.025)]], [(-0.1, 0.5)])
    assert mask[0:7, :].all() and not mask[8:, 10:].any()
    assert mask[8, 0]  # the robot just off the map still reaches onto it


# -- the head-on corridor (issue 4 acceptance) --------------------------------

CORRIDOR = """
####################################
#..............######..............#
#..............######..............#
#..............######..............#
#..................................#
#..................................#
#..................................#
#..................................#
#..............######..............#
#..............######..............#
#..............######..............#
####################################
"""


def corridor_costmap(text: str = CORRIDOR, cell: float = 0.2) -> Costmap:
    """Two 2.8 x 2 m rooms joined by a corridor 1.2 m long and 0.8 m wide (0.2 m a character).

    Less a carrier's radius on either side, 0.36 m of the corridor's width is
    open: one higher-priority plan (0.35 m either side) closes it.
    """
    rows = text.strip().splitlines()
    coarse = np.array([[ch == "#" for ch in row] for row in rows[::-1]])
    scale = round(cell / RES)
    fine = np.kron(coarse, np.ones((scale, scale), dtype=bool))
    return build_costmap(OccupancyMap(np.where(fine, 100, 0).astype(np.int8), RES))


def test_head_on_corridor_lower_priority_waits_then_passes() -> None:
    costmap = corridor_costmap()
    planner = FpspPlanner(costmap)
    high_start, high_goal = (1.0, 1.2), (6.2, 0.6)
    low_start, low_goal = (5.0, 1.8), (1.0, 1.8)
    robots = {"polybot01": high_start, "polybot02": low_start}
    high = planner.plan("polybot01", high_start, high_goal, plans_of_higher={}, robots=robots)
    assert high.outcome == "path"
    # polybot01's plan through the corridor is lethal for polybot02, who waits ...
    low = planner.plan(
        "polybot02", low_start, low_goal, plans_of_higher={"polybot01": high.path}, robots=robots
    )
    assert low == FpspResult("wait")
    # ... while polybot01 drives through, its remaining path shrinking behind it ...
    outcomes = []
    for k in range(0, len(high.path), 4):
        robots["polybot01"] = high.path[k]
        result = planner.plan(
            "polybot02",
            low_start,
            low_goal,
            plans_of_higher={"polybot01": high.path[k:]},
            robots=robots,
        )
        if 3.0 <= high.path[k][0] <= 4.2:
            assert result.outcome == "wait"  # polybot01 is in the corridor
        outcomes.append(result.outcome)
    # ... and once it is clear, polybot02 passes: it waits, then goes, and never waits again.
    assert outcomes[0] == "wait" and outcomes[-1] == "path"
    first = outcomes.index("path")
    assert set(outcomes[first:]) == {"path"}
    robots["polybot01"] = high_goal
    passing = planner.plan(
        "polybot02", low_start, low_goal, plans_of_higher={"polybot01": (high_goal,)}, robots=robots
    )
    assert passing.outcome == "path" and passing.path[-1] == low_goal
    assert any(3.0 <= x <= 4.2 for x, _ in passing.path)  # through the corridor
    closed = prioritised_mask(costmap, [(high_goal,)], [high_goal])
    assert path_is_clear(passing.path, closed | costmap.lethal, costmap)


def test_no_path_even_unconstrained_fails() -> None:
    walled = CORRIDOR.replace("#" + "." * 34 + "#", "#" + "." * 17 + "#" + "." * 16 + "#")
    planner = FpspPlanner(corridor_costmap(walled))
    result = planner.plan(
        "polybot02", (5.0, 1.8), (1.0, 1.8), plans_of_higher={}, robots={"polybot02": (5.0, 1.8)}
    )
    assert result == FpspResult("fail") and result.path == ()


def test_the_agents_own_plan_and_position_do_not_block_it() -> None:
    planner = FpspPlanner(corridor_costmap())
    own = planner.plan("polybot02", (5.0, 1.8), (1.0, 1.8), plans_of_higher={}, robots={})
    assert own.outcome == "path"
    again = planner.plan(
        "polybot02",
        (5.0, 1.8),
        (1.0, 1.8),
        plans_of_higher={"polybot02": own.path},
        robots={"polybot02": (5.0, 1.8)},
    )
    assert again == own


def test_another_robot_on_the_goal_makes_it_wait() -> None:
    planner = FpspPlanner(corridor_costmap())
    result = planner.plan(
        "polybot02", (5.0, 1.8), (1.0, 1.8), plans_of_higher={}, robots={"polybot01": (1.1, 1.8)}
    )
    assert result.outcome == "wait"


# -- priority schemes ---------------------------------------------------------


def test_fixed_priority_is_by_id_ascending() -> None:
    agents = ["polybot03", "polybot01", "polybot05", "polybot02"]
    assert priority_order("fixed", agents) == ("polybot01", "polybot02", "polybot03", "polybot05")
    assert priority_order("fixed", agents, {"polybot05": 0.1}, ["polybot03"])[0] == "polybot01"


def test_shortest_remaining_first_with_ties_by_id_and_unknown_last() -> None:
    left = {"polybot01": 3.0, "polybot02": 1.0, "polybot03": 1.0}
    order = priority_order("shortest-remaining", ["polybot04", "polybot03", "polybot01"], left)
    assert order == ("polybot03", "polybot01", "polybot04")
    assert priority_order("shortest-remaining", ["b", "a"], left) == ("a", "b")


def test_promote_on_fail_puts_the_latest_failure_on_top() -> None:
    agents = ["polybot01", "polybot02", "polybot03", "polybot04"]
    promoted = promote(promote((), "polybot03"), "polybot04")
    assert promoted == ("polybot04", "polybot03")
    order = priority_order("promote-on-fail", agents, promoted=promoted)
    assert order == ("polybot04", "polybot03", "polybot01", "polybot02")
    assert promote(promoted, "polybot03") == ("polybot03", "polybot04")
    ghost = priority_order("promote-on-fail", ["polybot01"], promoted=("polybot09",))
    assert ghost == ("polybot01",)


@given(st.lists(st.sampled_from([f"polybot{k:02d}" for k in range(1, 8)]), max_size=7))
def test_every_scheme_orders_each_agent_once_whatever_the_input_order(agents: list[str]) -> None:
    left = {a: float(len(a) % 3) for a in agents}
    for scheme in SCHEMES:
        order = priority_order(scheme, agents, left, agents[:2])
        assert sorted(order) == sorted(set(agents))
        assert order == priority_order(scheme, agents[::-1], left, agents[:2])


def test_unknown_scheme_is_refused_by_name() -> None:
    with pytest.raises(TrafficError, match="'random' is not a priority scheme"):
        priority_order("random", ["a"])  # type: ignore[arg-type]


# -- straight line and the oracle ---------------------------------------------


@given(
    st.tuples(st.floats(-10, 10), st.floats(-10, 10)),
    st.tuples(st.floats(-10, 10), st.floats(-10, 10)),
    st.floats(0.01, 1.0),
)
def test_straight_line_has_exact_ends_and_equal_steps_within_spacing(
    a: tuple[float, float], b: tuple[float, float], spacing: float
) -> None:
    line = straight_line(a, b, spacing)
    assert line[0] == a and line[-1] == b and len(line) >= 2
    steps = [math.dist(p, q) for p, q in pairwise(line)]
    assert max(steps) <= spacing + 1e-9
    assert max(steps) - min(steps) <= 1e-9
    assert len(line) == 2 or min(steps) > spacing / 2 - 1e-9  # no more points than needed


def test_straight_line_default_spacing_is_one_cell_and_refuses_bad_spacing() -> None:
    line = straight_line((2.0, 2.5), (2.5, 2.5))
    assert len(line) == 11 and line[5] == pytest.approx((2.25, 2.5))
    with pytest.raises(ValueError, match="spacing"):
        straight_line((0.0, 0.0), (1.0, 0.0), 0.0)


def test_path_is_clear_checks_points_and_the_segments_between_them() -> None:
    frame = Costmap(np.zeros((5, 5), dtype=np.uint8), RES)
    lethal = np.zeros((5, 5), dtype=bool)
    lethal[2, 2] = True
    c = {(ix, iy): centre(frame, ix, iy) for ix in range(5) for iy in range(5)}
    assert path_is_clear([c[0, 2], c[1, 2]], lethal, frame)
    assert not path_is_clear([c[1, 2], c[3, 2]], lethal, frame)  # jumps over the lethal cell
    assert not path_is_clear([c[2, 2], c[3, 2]], lethal, frame)
    assert path_is_clear([c[2, 2], c[3, 2]], lethal, frame, exempt_ends=True)
    lethal[1, 2] = True  # (2, 1) and (1, 2) lethal: the diagonal from (1, 1) to (2, 2) ...
    lethal[2, 1] = True
    lethal[2, 2] = False
    assert path_is_clear([c[1, 1], c[2, 2]], lethal, frame)  # ... only touches their corner
    assert not path_is_clear([(-0.01, 0.02), c[0, 0]], lethal, frame)  # off the map


def test_plans_keep_a_carriers_radius_beyond_other_robots_disks() -> None:
    planner = FpspPlanner(corridor_costmap())
    start, goal = (1.0, 1.2), (6.2, 1.2)
    standing = (3.6, 1.2)  # in the middle of the 0.8 m corridor, 0.4 m from either wall
    free = planner.plan("polybot02", start, goal, plans_of_higher={}, robots={})
    assert free.outcome == "path"
    assert min(math.dist(p, standing) for p in free.path) < 0.1  # straight through it
    # The corridor has no 0.47 m to spare beside the standing carrier: wait, not squeeze by.
    result = planner.plan("polybot02", start, goal, plans_of_higher={}, robots={"x": standing})
    assert result.outcome == "wait"
    # In the open room, the detour keeps the keep-out, and the keep-out is disk + radius.
    in_room = (1.5, 1.0)
    around = planner.plan(
        "polybot02", (0.6, 1.0), (2.4, 1.0), plans_of_higher={}, robots={"x": in_room}
    )
    assert around.outcome == "path"
    assert planner.robot_keep_out == pytest.approx(0.25 + 0.22)
    assert min(math.dist(p, in_room) for p in around.path) >= planner.robot_keep_out - 0.036


def test_a_carrier_inside_anothers_keep_out_can_plan_its_way_out_but_not_closer() -> None:
    planner = FpspPlanner(corridor_costmap())
    here, other = (1.5, 1.2), (1.96, 1.2)  # 0.46 m apart: where the follower stops them
    robots = {"a": here, "b": other}
    away = planner.plan("a", here, (0.6, 1.2), plans_of_higher={}, robots=robots)
    assert away.outcome == "path"
    assert all(math.dist(p, other) >= planner.robot_keep_out - 0.036 for p in away.path[1:])
    # Past it, the way leads round it at the keep-out, not squeezing by.
    past = planner.plan("a", here, (2.8, 1.2), plans_of_higher={}, robots=robots)
    assert past.outcome == "path"
    assert all(math.dist(p, other) >= planner.robot_keep_out - 0.036 for p in past.path[1:])
    # A higher plan over its cell still makes it wait (the report's wait condition).
    high = {"b": ((1.5, 0.4), (1.5, 2.0))}
    held = planner.plan("a", here, (0.6, 1.2), plans_of_higher=high, robots=robots)
    assert held.outcome == "wait"

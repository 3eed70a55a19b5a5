"""The rolling-horizon STAP planner for large fleets, judged by the independent oracle."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from spice.traffic import TrafficError, conflicts
from spice.traffic.stap import Grid
from spice.traffic.stap.rolling import solve_rolling

from .test_contract import Scenario, contract, scenarios


def _reachable(sc: Scenario) -> bool:
    grid = Grid(sc.blocked)
    return all(grid.distance(sc.starts[a], sc.goals[a]) is not None for a in sc.starts)


def _solve(sc: Scenario, spacing: bool, window: int, period: int):  # type: ignore[no-untyped-def]
    names = sorted(sc.starts)
    return solve_rolling(
        sc.blocked,
        [sc.starts[a] for a in names],
        [sc.goals[a] for a in names],
        window=window,
        period=period,
        spacing=spacing,
        names=names,
    )


@contract(120)
@given(
    scenarios(max_agents=12),
    st.booleans(),
    st.sampled_from([(2, 1), (4, 2), (8, 4), (8, 8), (32, 16)]),
)
def test_no_conflicts_and_every_trajectory_is_whole(
    sc: Scenario, spacing: bool, horizon: tuple[int, int]
) -> None:
    assume(_reachable(sc))
    result = _solve(sc, spacing, *horizon)
    assert conflicts(result.plans, blocked=sc.blocked, spacing=spacing) == []
    by_agent = {p.agent: p for p in result.plans}
    assert sorted(by_agent) == sorted(sc.starts)
    for agent, p in by_agent.items():
        assert p.t0 == 0 and p.cells[0] == sc.starts[agent]
        assert len(p.cells) == result.steps + 1
    at_goal = sum(by_agent[a].cells[-1] == sc.goals[a] for a in sc.starts)
    assert result.reached == at_goal
    assert result.sum_of_costs >= result.lower_bound


@contract(40)
@given(scenarios(max_agents=10))
def test_the_same_inputs_give_the_same_plans(sc: Scenario) -> None:
    assume(_reachable(sc))
    assert _solve(sc, True, 8, 4).plans == _solve(sc, True, 8, 4).plans


def test_a_hundred_agents_on_the_open_floor_all_arrive_near_their_shortest_paths() -> None:
    rng = np.random.default_rng(7)
    picked = rng.choice(64 * 64, 200, replace=False)
    cells = [(int(i) // 64, int(i) % 64) for i in picked]
    floor = np.zeros((64, 64), dtype=bool)
    result = solve_rolling(floor, cells[:100], cells[100:])
    assert result.reached == 100
    assert result.lower_bound <= result.sum_of_costs <= 1.1 * result.lower_bound
    assert conflicts(result.plans, blocked=floor) == []


def test_an_agent_between_two_others_waits_for_them_instead_of_failing() -> None:
    # One row: b and c leave a's way only by going round through the bay above.
    floor = np.array([[1, 0, 1, 0, 1], [0, 0, 0, 0, 0]], dtype=bool)
    result = solve_rolling(floor, [(1, 2), (1, 4)], [(1, 0), (1, 3)], window=8, period=4)
    assert result.reached == 2
    assert conflicts(result.plans, blocked=floor) == []


@pytest.mark.parametrize(
    ("starts", "goals", "message"),
    [
        ([(0, 0)], [(5, 5)], "goal (5, 5) is not a free cell"),
        ([(0, 1)], [(0, 0)], "start (0, 1) is not a free cell"),
        ([(0, 0), (0, 0)], [(1, 0), (1, 1)], "two agents share a start cell"),
        ([(0, 0)], [(1, 0), (1, 1)], "1 starts for 2 goals"),
        ([(0, 0)], [(0, 2)], "cannot be reached"),
    ],
)
def test_bad_agents_are_one_clear_error(
    starts: list[tuple[int, int]], goals: list[tuple[int, int]], message: str
) -> None:
    floor = np.array([[0, 1, 0], [0, 0, 1]], dtype=bool)
    with pytest.raises(TrafficError, match=re.escape(message)):
        solve_rolling(floor, starts, goals)

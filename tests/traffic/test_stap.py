"""STAP on hand-made situations from the report (section 4.4.5)."""

from __future__ import annotations

import pytest

from spice.traffic import GoalTakenError, Plan, TrafficError, conflicts
from spice.traffic.stap import Grid, Token, plan

from .maps import grid, plan_and_commit, token

# Figure 4.11: green walks up the corridor; blue's goal, beside blue, is on
# green's path two steps later.
FIGURE_4_11 = """
#.#
#.#
#..
#.#
#.#
"""


@pytest.mark.parametrize(("spacing", "arrival"), [(True, 4), (False, 3)])
def test_figure_4_11_goal_on_a_later_path_waits_until_it_has_passed(
    spacing: bool, arrival: int
) -> None:
    t = token(FIGURE_4_11, {"green": (4, 1), "blue": (2, 2)})
    green = plan_and_commit(t, "green", (0, 1), spacing=spacing)
    assert green.cell_at(2) == (2, 1)
    blue = plan_and_commit(t, "blue", (2, 1), spacing=spacing)
    assert blue.cells == ((2, 2),) * arrival + ((2, 1),)
    assert conflicts([green, blue], blocked=grid(FIGURE_4_11), spacing=spacing) == []
    early = Plan("blue", 0, ((2, 2), (2, 1)))  # stopping the search at the goal
    assert conflicts([green, early], spacing=spacing) != []


ROOMS = """
...#####...
...........
...#####...
"""


@pytest.mark.parametrize("spacing", [True, False])
def test_head_on_in_a_corridor_is_resolved_by_waiting(spacing: bool) -> None:
    t = token(ROOMS, {"a": (0, 1), "b": (0, 9)})
    b = plan_and_commit(t, "b", (2, 1), spacing=spacing)
    a = plan_and_commit(t, "a", (2, 9), spacing=spacing)
    blocked = grid(ROOMS)
    assert conflicts([a, b], blocked=blocked, spacing=spacing) == []
    alone = plan(token(ROOMS, {"a": (0, 1)}), "a", (0, 1), (2, 9), 0, spacing=spacing)
    assert alone is not None
    assert conflicts([alone, b], blocked=blocked, spacing=spacing) != []
    assert a.t_end > alone.t_end


def test_swap_without_spacing_is_still_forbidden() -> None:
    # b backs into the pocket along the top row; a's shortest path runs the
    # other way along the same row and would swap cells with b at t=2.
    text = """
    ....
    #.##
    """
    t = token(text, {"a": (0, 0), "b": (0, 3)})
    b = plan_and_commit(t, "b", (1, 1), spacing=False)
    assert b.cells == ((0, 3), (0, 2), (0, 1), (1, 1))
    a = plan_and_commit(t, "a", (0, 3), spacing=False)
    starts = {"a": (0, 0), "b": (0, 3)}
    assert conflicts([a, b], starts, grid(text), spacing=False) == []
    assert a.t_end == 5
    naive = Plan("a", 0, ((0, 0), (0, 1), (0, 2), (0, 3)))
    assert [c.kind for c in conflicts([naive, b], spacing=False)] == ["swap"]


CORRIDOR = "......"


def test_spacing_keeps_a_one_cell_gap_behind_a_leader() -> None:
    t = token(CORRIDOR, {"lead": (0, 1), "tail": (0, 0)})
    lead = plan_and_commit(t, "lead", (0, 5))
    tail = plan_and_commit(t, "tail", (0, 4))
    assert tail.cells == ((0, 0), (0, 0), (0, 1), (0, 2), (0, 3), (0, 4))
    assert conflicts([lead, tail]) == []


def test_without_spacing_a_tail_follows_right_behind() -> None:
    t = token(CORRIDOR, {"lead": (0, 1), "tail": (0, 0)})
    lead = plan_and_commit(t, "lead", (0, 5), spacing=False)
    tail = plan_and_commit(t, "tail", (0, 4), spacing=False)
    assert tail.cells == ((0, 0), (0, 1), (0, 2), (0, 3), (0, 4))
    assert conflicts([lead, tail], spacing=False) == []
    assert {c.kind for c in conflicts([lead, tail])} == {"spacing"}


POCKET = """
.....
##.##
"""


def test_blocked_by_an_agent_without_a_plan_then_retry_after_it_moves() -> None:
    # Figure 4.10's point: orange cannot get past blue while blue has no
    # plan, so it waits a step and plans again once blue has one.
    t = token(POCKET, {"orange": (0, 0), "blue": (0, 2)})
    assert plan(t, "orange", (0, 0), (0, 4), 0) is None
    blue = plan_and_commit(t, "blue", (1, 2))
    t.advance(1)
    orange = plan_and_commit(t, "orange", (0, 4), t0=1)
    assert conflicts([blue, orange], {"orange": (0, 0)}, grid(POCKET)) == []


def test_unreachable_goal_gives_none() -> None:
    text = """
    ..#..
    ..#..
    """
    t = token(text, {"a": (0, 0)})
    assert plan(t, "a", (0, 0), (1, 4), 0) is None
    assert t.grid.distance((0, 0), (1, 4)) is None


def test_horizon_limit_gives_none() -> None:
    t = token(CORRIDOR, {"a": (0, 0)})
    assert plan(t, "a", (0, 0), (0, 5), 0, max_expansions=3) is None
    assert plan(t, "a", (0, 0), (0, 5), 0, max_expansions=6) is not None


def test_start_at_goal_is_a_one_cell_plan() -> None:
    t = token(CORRIDOR, {"a": (0, 2)})
    assert plan(t, "a", (0, 2), (0, 2), 3) == Plan("a", 3, ((0, 2),))


def test_a_lone_agent_takes_a_shortest_path() -> None:
    text = """
    .....
    .###.
    .....
    """
    t = token(text, {"a": (1, 0)})
    result = plan(t, "a", (1, 0), (1, 4), 0)
    assert result is not None
    assert result.t_end == Grid(grid(text)).distance((1, 0), (1, 4)) == 6


@pytest.mark.parametrize("goal", [(0, 4), (0, 2)])
def test_goals_are_never_shared(goal: tuple[int, int]) -> None:
    t = token(CORRIDOR, {"a": (0, 0), "b": (0, 5), "c": (0, 2)})
    plan_and_commit(t, "b", (0, 4))
    with pytest.raises(GoalTakenError, match="never shared"):
        plan(t, "a", (0, 0), goal, 0)


def test_bad_arguments_are_traffic_errors() -> None:
    t = token(POCKET, {"a": (0, 0)})
    with pytest.raises(TrafficError, match="blocked"):
        plan(t, "a", (0, 0), (1, 0), 0)
    with pytest.raises(TrafficError, match="off the grid"):
        plan(t, "a", (0, 0), (5, 5), 0)
    with pytest.raises(TrafficError, match="not at"):
        plan(t, "a", (0, 1), (0, 4), 0)
    with pytest.raises(TrafficError, match="not joined"):
        plan(t, "zed", (0, 1), (0, 4), 0)
    t.advance(2)
    with pytest.raises(TrafficError, match="before now"):
        plan(t, "a", (0, 0), (0, 4), 1)


def test_planning_does_not_change_the_token() -> None:
    t = token(ROOMS, {"a": (0, 1), "b": (0, 9)})
    plan_and_commit(t, "b", (2, 1))
    before = t.copy()
    plan(t, "a", (0, 1), (2, 9), 0)
    assert (t.occupancy, t.resting, t.t_end) == (before.occupancy, before.resting, before.t_end)


def test_replanning_mid_plan_replaces_the_rest_of_the_plan() -> None:
    t = token(ROOMS, {"a": (0, 1), "b": (0, 9)})
    first = plan_and_commit(t, "a", (2, 9))
    t.advance(3)
    here = t.position("a", 3)
    again = plan_and_commit(t, "a", (0, 0), t0=3)
    assert again.start == here
    b = plan_and_commit(t, "b", (2, 10), t0=3)
    plans = [first, again, b]
    assert conflicts(plans, {"a": (0, 1), "b": (0, 9)}, grid(ROOMS)) == []


def test_plan_is_a_frozen_value_with_cell_at() -> None:
    p = Plan("a", 5, ((0, 0), (0, 1)))
    assert (p.cell_at(5), p.cell_at(6), p.cell_at(100), p.t_end) == ((0, 0), (0, 1), (0, 1), 6)
    with pytest.raises(ValueError, match="starts at t=5"):
        p.cell_at(4)
    with pytest.raises(ValueError, match="no cells"):
        Plan("a", 0, ())


def test_token_needs_a_join_before_planning() -> None:
    t = Token(Grid(grid(CORRIDOR)))
    with pytest.raises(TrafficError, match="call join first"):
        plan(t, "a", (0, 0), (0, 3), 0)

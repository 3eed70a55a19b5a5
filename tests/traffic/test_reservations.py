"""The token: joining, committing, replacing and forgetting reservations."""

from __future__ import annotations

import pytest

from spice.traffic import GoalTakenError, Plan, TrafficError, conflicts
from spice.traffic.stap import plan

from .maps import grid, plan_and_commit, token

ROW = "......"
ROOMS = """
...#####...
...........
...#####...
"""


def test_an_agent_without_a_plan_is_a_static_obstacle_for_ever() -> None:
    t = token(ROW, {"a": (0, 2)})
    assert [t.occupant((0, 2), s) for s in (0, 10, 10_000)] == ["a"] * 3


def test_a_finished_plan_leaves_its_agent_at_the_goal() -> None:
    t = token(ROW, {"a": (0, 0)})
    p = plan_and_commit(t, "a", (0, 3))
    assert [t.occupant((0, s), s) for s in range(4)] == ["a"] * 4
    assert t.occupant((0, 3), 10**6) == "a"
    assert t.occupant((0, 0), 1) is None
    assert (t.goal_of("a"), t.plan_of("a"), t.t_end) == ((0, 3), p, 3)


def test_a_plan_starting_later_keeps_the_agent_where_it_is_until_then() -> None:
    t = token(ROW, {"a": (0, 1), "b": (0, 0)})
    a = plan_and_commit(t, "a", (0, 4), t0=3)
    assert [t.occupant((0, 1), s) for s in range(4)] == ["a"] * 4
    b = plan_and_commit(t, "b", (0, 3))
    assert conflicts([a, b], {"a": (0, 1), "b": (0, 0)}) == []


def test_replacing_a_plan_frees_the_rest_of_the_old_one() -> None:
    t = token(ROOMS, {"a": (1, 0)})
    old = plan_and_commit(t, "a", (1, 10))
    t.advance(2)
    plan_and_commit(t, "a", (0, 0), t0=2)
    assert all(t.occupant(old.cell_at(s), s) is None for s in range(4, old.t_end + 1))
    assert t.goal_of("a") == (0, 0)


def test_advance_forgets_the_past_and_ended_plans() -> None:
    t = token(ROOMS, {"a": (1, 0), "b": (0, 10)})
    plan_and_commit(t, "a", (1, 10))
    plan_and_commit(t, "b", (2, 0))
    before = t.reservation_count
    t.advance(5)
    n = t.grid.size
    assert 0 < t.reservation_count < before
    assert min(key // n for key in t.occupancy) >= 5
    t.advance(100)
    assert (t.reservation_count, t.plan_of("a"), t.plan_of("b")) == (0, None, None)
    assert (t.position("a", 100), t.position("b", 100)) == ((1, 10), (2, 0))
    with pytest.raises(TrafficError, match="back"):
        t.advance(99)


def test_a_long_run_keeps_the_table_bounded() -> None:
    # Two shuttles cross the corridor in opposite directions, 400 steps.
    ends = {"a": ((0, 0), (0, 10)), "b": ((2, 10), (2, 0))}
    t = token(ROOMS, {name: pair[0] for name, pair in ends.items()})
    plans, peak = [], 0
    for now in range(400):
        t.advance(now)
        for name, pair in sorted(ends.items()):
            if t.plan_of(name) is None:
                goal = pair[1] if t.goal_of(name) == pair[0] else pair[0]
                p = plan(t, name, t.position(name, now), goal, now)
                if p is not None:
                    t.commit(p)
                    plans.append(p)
        peak = max(peak, t.reservation_count)
    assert len(plans) > 20
    assert peak < 60
    assert conflicts(plans, {name: pair[0] for name, pair in ends.items()}, grid(ROOMS)) == []


def test_join_refuses_a_taken_or_reserved_cell() -> None:
    t = token(ROW, {"a": (0, 0), "b": (0, 5)})
    plan_and_commit(t, "a", (0, 3))
    with pytest.raises(GoalTakenError):
        t.join("c", (0, 3))
    with pytest.raises(GoalTakenError):
        t.join("c", (0, 5))
    with pytest.raises(TrafficError, match="on the plan of 'a'"):
        t.join("c", (0, 2))
    with pytest.raises(TrafficError, match="already joined"):
        t.join("a", (0, 4))
    with pytest.raises(TrafficError, match="blocked"):
        token("#.", {}).join("c", (0, 0))


def test_leave_removes_every_reservation() -> None:
    t = token(ROW, {"a": (0, 0), "b": (0, 5)})
    plan_and_commit(t, "a", (0, 3))
    t.leave("a")
    assert t.agents == ("b",)
    assert t.reservation_count == 0
    assert t.occupant((0, 3), 10) is None
    t.join("c", (0, 3))


def test_commit_checks_the_shape_of_a_plan() -> None:
    t = token(ROW, {"a": (0, 0), "b": (0, 5)})
    with pytest.raises(TrafficError, match="jumps"):
        t.commit(Plan("a", 0, ((0, 0), (0, 2))))
    with pytest.raises(TrafficError, match="starts at"):
        t.commit(Plan("a", 0, ((0, 1), (0, 2))))
    with pytest.raises(GoalTakenError):
        t.commit(Plan("a", 0, ((0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (0, 5))))
    with pytest.raises(TrafficError, match="not joined"):
        t.commit(Plan("z", 0, ((0, 3),)))
    t.advance(1)
    with pytest.raises(TrafficError, match="before now"):
        t.commit(Plan("a", 0, ((0, 0),)))
    wrap = token("..\n..", {"a": (0, 1)})
    with pytest.raises(TrafficError, match="jumps"):
        wrap.commit(Plan("a", 0, ((0, 1), (1, 0))))


def test_copy_is_independent() -> None:
    t = token(ROW, {"a": (0, 0)})
    snapshot = t.copy()
    plan_and_commit(t, "a", (0, 3))
    assert (snapshot.reservation_count, snapshot.goal_of("a")) == (0, (0, 0))
    assert grid(ROW).shape == (1, 6)

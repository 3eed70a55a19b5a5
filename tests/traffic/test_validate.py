"""The oracle itself: it must find each kind of conflict, and only those."""

from __future__ import annotations

import dataclasses

import pytest

from spice.traffic import Conflict, Plan, conflicts

from .maps import grid

OPEN = grid(
    """
    ....
    ....
    """
)


def p(agent: str, t0: int, *cells: tuple[int, int]) -> Plan:
    return Plan(agent=agent, t0=t0, cells=cells)


def kinds(found: list[Conflict]) -> list[str]:
    return [c.kind for c in found]


def test_valid_plans_have_no_conflict() -> None:
    plans = [p("a", 0, (0, 0), (0, 1), (0, 2)), p("b", 0, (1, 3), (1, 2), (1, 1))]
    assert conflicts(plans, blocked=OPEN) == []


def test_vertex_conflict_names_both_agents_time_and_cell() -> None:
    plans = [p("a", 0, (0, 0), (0, 1)), p("b", 0, (0, 2), (0, 1))]
    assert Conflict("vertex", 1, ("a", "b"), (0, 1)) in conflicts(plans, spacing=False)


def test_swap_conflict_is_reported_once() -> None:
    plans = [p("a", 0, (0, 0), (0, 1)), p("b", 0, (0, 1), (0, 0))]
    assert conflicts(plans, spacing=False) == [Conflict("swap", 1, ("a", "b"), (0, 1))]


def test_following_is_a_spacing_conflict_only_with_spacing() -> None:
    plans = [p("a", 0, (0, 1), (0, 2)), p("b", 0, (0, 0), (0, 1))]
    assert conflicts(plans, spacing=False) == []
    assert conflicts(plans) == [Conflict("spacing", 1, ("b", "a"), (0, 1))]


def test_blocked_and_off_grid_cells() -> None:
    walls = grid("#.")
    found = conflicts([p("a", 0, (0, 1), (0, 0)), p("b", 5, (0, 3))], blocked=walls)
    assert kinds(found) == ["blocked", "blocked"]
    assert [c.time for c in found] == [1, 5]


def test_teleport_within_a_plan_and_between_plans() -> None:
    assert kinds(conflicts([p("a", 0, (0, 0), (1, 1))])) == ["teleport"]
    replanned = [p("a", 0, (0, 0), (0, 1)), p("a", 3, (1, 3), (1, 2))]
    assert conflicts(replanned) == [Conflict("teleport", 3, ("a",), (1, 3))]
    away = [p("a", 0, (1, 3), (1, 2))]
    assert conflicts(away, {"a": (0, 0)}) == [Conflict("teleport", 0, ("a",), (1, 3))]


def test_an_agent_at_its_goal_stays_there_for_ever() -> None:
    plans = [p("a", 0, (0, 0), (0, 1)), p("b", 7, (1, 1), (0, 1))]
    assert "vertex" in kinds(conflicts(plans, spacing=False))


def test_static_agents_are_obstacles_until_their_first_plan() -> None:
    starts = {"s": (0, 2), "b": (1, 2)}
    through = [p("a", 0, (0, 0), (0, 1), (0, 2))]
    found = conflicts(through, starts)
    assert Conflict("vertex", 2, ("a", "s"), (0, 2)) in found
    assert Conflict("spacing", 2, ("a", "s"), (0, 2)) in found
    later = [p("b", 3, (1, 2), (1, 3)), p("a", 4, (1, 0), (1, 1), (1, 2))]
    assert conflicts(later, starts) == []


def test_a_later_plan_replaces_the_rest_of_the_earlier_one() -> None:
    plans = [p("a", 0, (0, 0), (0, 1), (0, 2), (0, 3)), p("a", 1, (0, 1), (1, 1))]
    assert conflicts([*plans, p("b", 0, (1, 3), (0, 3))]) == []


def test_conflict_is_a_frozen_value() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        Conflict("vertex", 0, ("a",), (0, 0)).time = 1  # type: ignore[misc]

"""Contract of a token-passing grid planner, judged by the independent oracle.

`PlannerContract` holds the properties any planner with STAP's signature
must have; subclass it per implementation (and per setting) and implement
`planner`. Random small grids come from hypothesis: the oracle must find no
conflict among all committed plans, in one-shot and lifelong runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from spice.traffic import Cell, GoalTakenError, Plan, conflicts
from spice.traffic.stap import Grid, Token, plan

from .maps import grid


# Each subclass runs the same hypothesis test methods with another planner;
# that is the point of a contract class, so "differing executors" is expected
# (they only share the example database, which is a harmless seed).
def contract(examples: int) -> settings:
    return settings(
        max_examples=examples,
        deadline=None,
        suppress_health_check=[HealthCheck.differing_executors],
    )


@dataclass(frozen=True)
class Scenario:
    """A random grid with distinct starts and distinct goals (never a start)."""

    blocked: npt.NDArray[np.bool_]
    starts: dict[str, Cell]
    goals: dict[str, Cell]
    seed: int


@st.composite
def scenarios(draw: st.DrawFn, max_agents: int = 8) -> Scenario:
    height, width = draw(st.integers(6, 12)), draw(st.integers(6, 12))
    density = draw(st.sampled_from([0.0, 0.1, 0.2, 0.3]))
    seed = draw(st.integers(0, 2**32 - 1))
    agents = draw(st.integers(2, max_agents))
    rng = np.random.default_rng(seed)
    blocked = rng.random((height, width)) < density
    free = np.argwhere(~blocked)
    assume(len(free) >= 2 * agents)
    cells = [(int(free[k][0]), int(free[k][1])) for k in rng.choice(len(free), 2 * agents, False)]
    names = [f"r{k}" for k in range(agents)]
    return Scenario(
        blocked,
        dict(zip(names, cells[:agents], strict=True)),
        dict(zip(names, cells[agents:], strict=True)),
        seed,
    )


def joined(sc: Scenario) -> Token:
    token = Token(Grid(sc.blocked))
    for name in sorted(sc.starts):
        token.join(name, sc.starts[name])
    return token


class PlannerContract:
    """Properties every token-passing planner must keep."""

    spacing: ClassVar[bool] = True

    def planner(self, token: Token, agent: str, start: Cell, goal: Cell, t0: int) -> Plan | None:
        raise NotImplementedError

    def one_shot(self, sc: Scenario) -> list[Plan]:
        token, plans = joined(sc), []
        for name in sorted(sc.starts):
            result = self.planner(token, name, sc.starts[name], sc.goals[name], 0)
            if result is not None:
                token.commit(result)
                plans.append(result)
        return plans

    @contract(150)
    @given(scenarios())
    def test_sequential_plans_are_conflict_free(self, sc: Scenario) -> None:
        plans = self.one_shot(sc)
        assert conflicts(plans, sc.starts, sc.blocked, spacing=self.spacing) == []
        for p in plans:
            assert (p.start, p.goal, p.t0) == (sc.starts[p.agent], sc.goals[p.agent], 0)

    @contract(60)
    @given(scenarios(max_agents=6), st.integers(20, 60))
    def test_lifelong_runs_are_conflict_free_and_bounded(self, sc: Scenario, steps: int) -> None:
        rng = np.random.default_rng(sc.seed)
        free = [(int(r), int(c)) for r, c in np.argwhere(~sc.blocked)]
        token, plans = joined(sc), []
        for now in range(steps):
            token.advance(now)
            for name in token.agents:
                # New goal on arrival; now and then a new goal mid-plan too.
                if token.plan_of(name) is not None and rng.random() > 0.05:
                    continue
                goal = free[int(rng.integers(len(free)))]
                if any(token.goal_of(other) == goal for other in token.agents if other != name):
                    continue
                result = self.planner(token, name, token.position(name, now), goal, now)
                if result is not None:
                    token.commit(result)
                    plans.append(result)
            n = token.grid.size
            assert all(key // n >= now for key in token.occupancy)
        assert conflicts(plans, sc.starts, sc.blocked, spacing=self.spacing) == []

    @contract(30)
    @given(scenarios())
    def test_same_inputs_give_identical_plans(self, sc: Scenario) -> None:
        assert self.one_shot(sc) == self.one_shot(sc)

    def test_refuses_another_agents_goal(self) -> None:
        token = Token(Grid(grid("....")))
        token.join("a", (0, 0))
        token.join("b", (0, 3))
        with pytest.raises(GoalTakenError):
            self.planner(token, "a", (0, 0), (0, 3), 0)

    def test_unreachable_goal_gives_none(self) -> None:
        token = Token(Grid(grid(".#.")))
        token.join("a", (0, 0))
        assert self.planner(token, "a", (0, 0), (0, 2), 0) is None


class TestStapWithSpacing(PlannerContract):
    spacing = True

    def planner(self, token: Token, agent: str, start: Cell, goal: Cell, t0: int) -> Plan | None:
        return plan(token, agent, start, goal, t0, spacing=True)


class TestStapWithoutSpacing(PlannerContract):
    spacing = False

    def planner(self, token: Token, agent: str, start: Cell, goal: Cell, t0: int) -> Plan | None:
        return plan(token, agent, start, goal, t0, spacing=False)


@settings(max_examples=100, deadline=None)
@given(scenarios())
def test_stap_plans_are_shortest_when_alone_and_never_end_waiting(sc: Scenario) -> None:
    grid_ = Grid(sc.blocked)
    for name in sorted(sc.starts):
        token = Token(grid_)
        token.join(name, sc.starts[name])
        result = plan(token, name, sc.starts[name], sc.goals[name], 0)
        distance = grid_.distance(sc.starts[name], sc.goals[name])
        assert (result is None) == (distance is None)
        if result is not None:
            assert result.t_end == distance
    for p in TestStapWithSpacing().one_shot(sc):
        assert len(p.cells) == 1 or p.cells[-1] != p.cells[-2]
        assert p.t_end >= (grid_.distance(p.start, p.goal) or 0)

"""The token: shared reservation state of space-time planning (report, section 4.4.5).

In the token passing algorithm (Ma et al., report reference [23]) the token is
the central memory holding every agent's current cell, plan and goal; agents
plan one after another against it. Here it is the reservation table of the
STAP planner:

- `occupancy`: ``(t * cells + cell) -> agent`` for every timestep an agent
  is on a plan. Measured on this table's access pattern (three lookups per
  successor, 64 x 64 grid): a dict keyed by one int takes 111 ns, by a
  ``(t, cell)`` tuple 169 ns, a numpy ``[t, cell]`` array 240 ns, per-timestep
  lists 66 ns. Lists win per lookup but need a ring buffer sized to the
  horizon and bounds checks, and lookups are about a tenth of a plan's time,
  so the sparse int-keyed dict is kept: its size is the plans' future only.
- `resting`: ``cell -> (agent, since)`` for every agent standing still for
  ever: an agent without a plan since it joined, or after the end of its plan.
  These are the static obstacles of the report; one entry per agent, which
  also makes "goals are never shared" a dict lookup.

The token is the mutable state of the STAP component (DESIGN: components may
update tables in place as long as the result depends only on the events
folded so far). `spice.traffic.stap.planner.plan` only reads it; `commit`, `advance`,
`join` and `leave` change it. Agents are integer-coded internally, in join
order, so the table stores small ints.
"""

from __future__ import annotations

import copy

from spice.traffic.errors import GoalTakenError, TrafficError
from spice.traffic.model import Cell, Plan
from spice.traffic.stap.grid import Grid

__all__ = ["Token"]


class Token:
    """Reservations of all agents on one grid, from timestep `now` on."""

    def __init__(self, grid: Grid, now: int = 0) -> None:
        """An empty token on `grid`; no plan may start before `now`."""
        self.grid = grid
        self.now = now
        self.t_end = now
        """The end of the longest plan committed so far (never decreases)."""
        self.occupancy: dict[int, int] = {}
        self.resting: dict[int, tuple[int, int]] = {}
        self._ids: dict[str, int] = {}
        self._names: dict[int, str] = {}
        self._rest_cell: dict[int, int] = {}  # agent -> its key in `resting`
        self._plans: dict[int, Plan] = {}
        self._expiry: dict[int, list[int]] = {}  # t -> occupancy keys at t, for `advance`
        self._next_id = 0

    @property
    def agents(self) -> tuple[str, ...]:
        """The joined agents, sorted by name."""
        return tuple(sorted(self._ids))

    @property
    def reservation_count(self) -> int:
        """The number of (timestep, cell) entries held; bounded by `advance`."""
        return len(self.occupancy)

    def agent_id(self, agent: str) -> int:
        """The integer code of a joined agent."""
        try:
            return self._ids[agent]
        except KeyError:
            raise TrafficError(
                f"agent {agent!r} has not joined the token; call join first"
            ) from None

    def plan_of(self, agent: str) -> Plan | None:
        """The agent's current plan, or None once it has ended and been advanced past."""
        return self._plans.get(self.agent_id(agent))

    def goal_of(self, agent: str) -> Cell:
        """The cell where the agent will rest: its plan's goal, or where it stands."""
        return self.grid.cell(self._rest_cell[self.agent_id(agent)])

    def position(self, agent: str, t: int) -> Cell:
        """The agent's cell at timestep `t` (`t >= now`)."""
        plan = self._plans.get(self.agent_id(agent))
        if plan is None or t >= plan.t_end:
            return self.goal_of(agent)
        return plan.cell_at(max(t, plan.t0))

    def occupant(self, cell: Cell, t: int) -> str | None:
        """The agent at `cell` at timestep `t` (`t >= now`), or None."""
        i = self.grid.index(cell)
        owner = self.occupancy.get(t * self.grid.size + i)
        if owner is None:
            rest = self.resting.get(i)
            owner = rest[0] if rest is not None and rest[1] <= t else None
        return None if owner is None else self._names[owner]

    def join(self, agent: str, cell: Cell) -> None:
        """Add `agent` resting at `cell` from `now` (the report's join request).

        Refused when the cell is blocked, is another agent's goal or resting
        place, or lies on another agent's plan from `now` on: the planner's
        state would no longer be conflict free.
        """
        if agent in self._ids:
            raise TrafficError(f"agent {agent!r} has already joined; call leave first")
        i = self.grid.index(cell)
        self._check_goal_free(-1, i, cell)
        n = self.grid.size
        for t in range(self.now - 1, self.t_end + 2):  # spacing: one step either side
            owner = self.occupancy.get(t * n + i)
            if owner is not None:
                raise TrafficError(
                    f"cell {cell} is on the plan of {self._names[owner]!r} at t={t}; "
                    "join elsewhere or later"
                )
        a = self._next_id
        self._next_id += 1
        self._ids[agent], self._names[a] = a, agent
        self._rest_cell[a] = i
        self.resting[i] = (a, self.now)

    def leave(self, agent: str) -> None:
        """Remove `agent` and all its reservations (fewer constraints stay valid)."""
        a = self.agent_id(agent)
        plan = self._plans.pop(a, None)
        if plan is not None:
            self._drop_from(a, plan, self.now)
        del self.resting[self._rest_cell.pop(a)]
        del self._ids[agent]
        del self._names[a]

    def commit(self, plan: Plan) -> None:
        """Reserve `plan` for its agent, replacing its plan from `plan.t0` on.

        The plan must come from `spice.traffic.stap.planner.plan` on this token's
        current state (commit checks its shape, not its conflicts; the oracle
        `spice.traffic.validate.conflicts` does that).
        """
        a = self.agent_id(plan.agent)
        if plan.t0 < self.now:
            raise TrafficError(
                f"plan of {plan.agent!r} starts at t={plan.t0}, before now={self.now}"
            )
        here = self.position(plan.agent, plan.t0)
        if plan.start != here:
            raise TrafficError(
                f"plan of {plan.agent!r} starts at {plan.start} but the agent is at {here} "
                f"at t={plan.t0}; plan from its position"
            )
        codes = self._codes(plan)
        self._check_goal_free(a, codes[-1], plan.goal)
        old = self._plans.get(a)
        if old is not None:
            self._drop_from(a, old, plan.t0)
        # The agent rests at its old cell until t0: that wait becomes a timed
        # reservation because its resting entry moves to the new goal.
        rest_i = self._rest_cell[a]
        since = self.resting.pop(rest_i)[1]
        self._reserve(a, [rest_i] * max(0, plan.t0 - max(since, self.now)), max(since, self.now))
        self._reserve(a, codes[:-1], plan.t0)
        self._rest_cell[a] = codes[-1]
        self.resting[codes[-1]] = (a, plan.t_end)
        self._plans[a] = plan
        self.t_end = max(self.t_end, plan.t_end)

    def advance(self, t: int) -> None:
        """Move `now` to `t`: forget reservations before `t` and plans ended by `t`.

        This keeps the table bounded over a long run: it only ever holds the
        future of the current plans.
        """
        if t < self.now:
            raise TrafficError(f"cannot advance the token back from now={self.now} to t={t}")
        # Buckets only exist from `now` on (nothing is reserved in the past).
        if t - self.now <= len(self._expiry):
            past = [s for s in range(self.now, t) if s in self._expiry]
        else:
            past = sorted(s for s in self._expiry if s < t)
        for s in past:
            for key in self._expiry.pop(s):
                self.occupancy.pop(key, None)  # keys of a replaced plan are gone already
        for a in sorted(self._plans):
            if self._plans[a].t_end <= t:
                del self._plans[a]
        self.now = t

    def copy(self) -> Token:
        """An independent snapshot (the grid is shared: it is immutable)."""
        clone = copy.copy(self)
        for name in ("occupancy", "resting", "_ids", "_names", "_rest_cell", "_plans"):
            setattr(clone, name, dict(getattr(self, name)))
        clone._expiry = {t: list(keys) for t, keys in self._expiry.items()}
        return clone

    def check_goal(self, agent: str, goal: Cell) -> None:
        """Raise `GoalTakenError` if `goal` is another agent's goal or resting place."""
        self._check_goal_free(self.agent_id(agent), self.grid.index(goal), goal)

    def _check_goal_free(self, a: int, i: int, cell: Cell) -> None:
        rest = self.resting.get(i)
        if rest is not None and rest[0] != a:
            raise GoalTakenError(
                f"cell {cell} is the goal or resting place of {self._names[rest[0]]!r}; "
                "goals are never shared, pick another (a queue point)"
            )

    def _codes(self, plan: Plan) -> list[int]:
        codes = [self.grid.index(cell) for cell in plan.cells]
        width = self.grid.width
        for k in range(1, len(codes)):
            step = abs(codes[k] - codes[k - 1])
            if step not in (0, 1, width) or (
                step == 1 and codes[k] // width != codes[k - 1] // width
            ):
                raise TrafficError(
                    f"plan of {plan.agent!r} jumps from {plan.cells[k - 1]} to {plan.cells[k]} "
                    f"at t={plan.t0 + k}; consecutive cells must be equal or 4-adjacent"
                )
        return codes

    def _reserve(self, a: int, codes: list[int], t0: int) -> None:
        n = self.grid.size
        for k, i in enumerate(codes):
            key = (t0 + k) * n + i
            self.occupancy[key] = a
            self._expiry.setdefault(t0 + k, []).append(key)

    def _drop_from(self, a: int, plan: Plan, t: int) -> None:
        """Release the timed reservations of `plan` at timesteps >= `t`.

        Before `plan.t0` the agent waited at the plan's start (see `commit`).
        """
        n = self.grid.size
        start = self.grid.index(plan.start)
        for s in range(max(t, self.now), plan.t_end):
            i = start if s < plan.t0 else self.grid.index(plan.cell_at(s))
            if self.occupancy.get(s * n + i) == a:
                del self.occupancy[s * n + i]

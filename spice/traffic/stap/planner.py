"""STAP: space-time A* with token passing (report, sections 3.4 and 4.4.5).

Agents plan one after another, first come first served, each against the
plans already in the `Token` (Ma et al., "Lifelong Multi-Agent Path Finding
for Online Pickup and Delivery Tasks", report reference [23]). A plan is a
sequence of 4-connected moves and waits of one unit timestep that never

- shares a cell with another agent at the same timestep (vertex conflict),
- swaps cells with another agent in one step (edge conflict),
- enters a cell another agent occupied at the previous timestep (the
  report's spacing constraint, on by default; it makes real robots keep a
  one-cell gap, at the cost of longer plans),
- enters the cell of an agent without a plan, or of an agent whose plan has
  ended (static obstacles, for ever).

With spacing, an agent at cell c at time t forbids every other agent at c at
t - 1, t and t + 1; that single rule covers vertex, swap and spacing conflicts
in both directions, so the search checks three table entries per successor.

The goal condition. The report plans at least until the end of the longest
existing plan, so that nobody passes the goal after the agent has stopped
there, then trims the trailing waits. This planner accepts the goal at the
earliest time from which the agent can stay there for ever: no other agent
occupies the goal afterwards (nor one step before, with spacing). That is the
condition the report's rule ensures, checked exactly: the plans are the same
or arrive earlier, and the search needs no wait states until that end.

Horizon (report: 4 x the number of vertices): the search stops after
``4 x free cells`` expansions and returns None, meaning "wait a step and plan
again". Each timestep of a plan costs at least one expansion, so plans are
also no longer than that many timesteps. After the end of every other plan
the world is static; an agent reaching a cell then dominates any later
arrival there, which lets a search that cannot succeed end early.

The heuristic is the exact BFS distance on the static grid (`Grid`), raised to
the earliest admissible arrival; with it A* expands little more than the path.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass
from heapq import heappop, heappush

from spice.traffic.errors import TrafficError
from spice.traffic.model import Cell, Plan
from spice.traffic.stap.grid import UNREACHABLE, Grid
from spice.traffic.stap.reservations import Token

__all__ = ["HORIZON_FACTOR", "plan"]

HORIZON_FACTOR = 4
"""Expansions allowed per free cell before a search gives up (report: 4)."""


def plan(
    token: Token,
    agent: str,
    start: Cell,
    goal: Cell,
    t0: int,
    *,
    spacing: bool = True,
    max_expansions: int | None = None,
    grid: Grid | None = None,
) -> Plan | None:
    """A conflict-free plan for `agent` from `start` at `t0` to rest at `goal`.

    `start` must be where the token has the agent at `t0`. Returns None when
    the goal cannot be reached on the static grid, or no plan is found
    within the horizon (`max_expansions`, default ``4 x free cells``): the
    caller waits a step and plans again. Raises `GoalTakenError` if `goal`
    is another agent's goal or resting cell, `TrafficError` for any other bad
    argument. The token is only read; `Token.commit` reserves the plan.

    `grid` searches on another grid of the token's shape, one with fewer open
    cells and moves (a workstation's lane is open only to the carrier it
    called in); the token's own grid must be open wherever any agent goes.
    """
    if grid is None:
        grid = token.grid
    elif (grid.height, grid.width) != (token.grid.height, token.grid.width):
        raise TrafficError(
            f"search grid is {grid.height} x {grid.width}, the token's "
            f"{token.grid.height} x {token.grid.width}; plan on grids of one shape"
        )
    me = token.agent_id(agent)
    if t0 < token.now:
        raise TrafficError(f"cannot plan {agent!r} from t={t0}, before now={token.now}")
    here = token.position(agent, t0)
    if start != here:
        raise TrafficError(f"{agent!r} is at {here} at t={t0}, not at {start}; plan from there")
    s_i, g_i = grid.index(start), grid.index(goal)
    token.check_goal(agent, goal)
    h = grid.distances(goal)
    if h[s_i] >= UNREACHABLE:
        return None
    limit = HORIZON_FACTOR * grid.free_count if max_expansions is None else max_expansions
    t_min = _earliest_rest(token, me, g_i, t0, spacing)
    if t_min - t0 > limit:
        return None
    codes = _search(
        _Problem(
            neighbours=grid.neighbours,
            h=h,
            occupancy=token.occupancy,
            rest={i: since for i, (owner, since) in token.resting.items() if owner != me},
            resting=token.resting,
            me=me,
            n=grid.size,
            spacing=spacing,
            start=s_i,
            goal=g_i,
            t0=t0,
            t_min=t_min,
            t_static=max(t0, token.t_end + 1),  # no plan reaches past it: the world is static
            limit=limit,
        )
    )
    if codes is None:
        return None
    # The goal test already picks the earliest time the agent may stay, so a
    # search never ends on a wait; trimming keeps the report's rule explicit.
    while len(codes) > 1 and codes[-1] == codes[-2]:
        codes.pop()
    return Plan(agent=agent, t0=t0, cells=tuple(grid.cell(i) for i in codes))


def _earliest_rest(token: Token, me: int, g_i: int, t0: int, spacing: bool) -> int:
    """The first time from which `me` may stay at the goal for ever."""
    n = token.grid.size
    occupancy = token.occupancy
    for t in range(token.t_end, t0 - 1, -1):
        owner = occupancy.get(t * n + g_i)
        if owner is not None and owner != me:
            return t + (2 if spacing else 1)
    return t0


@dataclass(frozen=True, slots=True)
class _Problem:
    """One search: the grid and token tables it reads, cells as int codes."""

    neighbours: list[tuple[int, ...]]
    h: array[int]
    occupancy: dict[int, int]
    rest: dict[int, int]  # cell -> since, other agents only
    resting: dict[int, tuple[int, int]]
    me: int
    n: int
    spacing: bool
    start: int
    goal: int
    t0: int
    t_min: int
    t_static: int
    limit: int


def _search(p: _Problem) -> list[int] | None:
    """Space-time A* over states ``tau * n + cell`` (tau = t - t0); cells or None.

    The heap holds single ints ``f * m + (m - 1 - state)``: lowest f first,
    then the latest timestep (deepest, so ties run straight to the goal),
    then the highest cell code; unique per state, so the order is total.
    Each state's cost is its tau, so a state is final when first pushed.
    One long function on purpose: this loop is the planner's hot path, and a
    call per check would cost more than the check.
    """
    neighbours, h, occupancy, rest, me, n = p.neighbours, p.h, p.occupancy, p.rest, p.me, p.n
    spacing, t0, g_i, limit = p.spacing, p.t0, p.goal, p.limit
    pad = 1 if spacing else 0
    m = (limit + 2) * n
    base = t0 * n  # occupancy key = state + base
    tau_min, tau_static = p.t_min - t0, p.t_static - t0
    parent = {p.start: -1}
    settled: dict[int, int] = {}  # cell -> earliest tau pushed once the world is static
    heap = [max(h[p.start], tau_min) * m + m - 1 - p.start]
    expansions = 0
    while heap:
        s = m - 1 - heappop(heap) % m
        tau, i = divmod(s, n)
        if i == g_i and tau >= tau_min:
            return _unwind(parent, s, n)
        expansions += 1
        if expansions > limit:
            return None
        tau1 = tau + 1
        row = tau1 * n
        t1 = t0 + tau1
        static = tau1 >= tau_static
        for j in neighbours[i]:
            s1 = row + j
            if s1 in parent:
                continue
            since = rest.get(j)
            if since is not None and since <= t1 + pad:
                continue
            k = s1 + base
            o = occupancy.get(k)
            if o is not None and o != me:
                continue
            if spacing:
                o = occupancy.get(k - n)
                if o is not None and o != me:
                    continue
                o = occupancy.get(k + n)
                if o is not None and o != me:
                    continue
            elif j != i:
                o = occupancy.get(k - n)  # who is at j now: a swap if it comes to i
                if o is not None and o != me and _at(p, o, i, k - j + i, t1):
                    continue
            if static:
                if settled.get(j, tau1 + 1) <= tau1:
                    continue
                settled[j] = tau1
            parent[s1] = s
            f = tau1 + h[j]
            heappush(heap, (f if f > tau_min else tau_min) * m + m - 1 - s1)
    return None


def _at(p: _Problem, agent: int, i: int, key: int, t: int) -> bool:
    """Whether `agent` is at cell `i` at time `t` (occupancy `key`), plan or rest."""
    if p.occupancy.get(key) == agent:
        return True
    rest = p.resting.get(i)  # a plan ending at t rests from t
    return rest is not None and rest[0] == agent and rest[1] <= t


def _unwind(parent: dict[int, int], s: int, n: int) -> list[int]:
    """The cell codes from the start state to state `s`."""
    codes = []
    while s >= 0:
        codes.append(s % n)
        s = parent[s]
    codes.reverse()
    return codes

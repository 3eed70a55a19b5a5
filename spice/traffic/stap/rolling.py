"""STAP for hundreds of agents: rolling-horizon planning with a one-step fallback.

The lab's STAP plans every agent all the way to its goal against every plan
already made, and an agent it cannot plan waits for the token to change
(`spice.traffic.stap.planner`). With hundreds of agents on a floor that
stops working: late agents find every way taken and wait for ever. This
planner plans the way warehouse fleets do (Li et al., "Lifelong Multi-Agent
Path Finding in Large-Scale Warehouses", AAAI 2021: rolling-horizon collision
resolution; Silver's windowed cooperative A*):

- every `period` steps, all agents are planned again in priority order, each
  for the next `window` steps only, against a reservation table of that
  window (`rolling_kernel.epoch`), and the first `period` steps are run;
- where an agent has no conflict-free window path it takes one step of
  PIBT's greedy rule instead (Okumura et al., "Priority Inheritance with
  Backtracking", 2022, without the inheritance): the free neighbour nearest
  its goal, else it waits, which the table always allows; so no agent is ever
  left without a plan;
- priorities are PIBT's: an agent not at its goal gains priority each epoch
  it does not get nearer, and loses it when it does; agents at their goal
  come last (they may be moved aside).

The moves obey STAP's rules (vertex, swap and, by default, the report's
spacing constraint); `spice.traffic.conflicts` judges the result
independently in the tests and `bench/stap_planning.py`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spice.traffic.errors import TrafficError
from spice.traffic.model import Cell, Plan
from spice.traffic.stap import rolling_kernel as kernel

__all__ = ["PERIOD", "WINDOW", "RollingResult", "solve_rolling"]

WINDOW = 32
"""Steps each epoch plans ahead."""
PERIOD = 16
"""Steps run per epoch before every agent plans again: half the window, so each
run step was planned with at least 16 steps of look-ahead. On the open 64 x 64
grid with 1000 agents (bench/stap_planning.py) shorter periods replan more and
reach fewer goals: agents re-decide before their detours pay off (8 and 8, 97-99%;
32 and 16, 99.6-100%; bench/RESULTS.md)."""


@dataclass(frozen=True, slots=True)
class RollingResult:
    """What `solve_rolling` did: every agent's trajectory, and how well it went."""

    plans: tuple[Plan, ...]
    """One plan per agent from t = 0: its cell at every step until the end."""
    reached: int
    """Agents standing on their goal at the end."""
    steps: int
    """Steps run."""
    sum_of_costs: int
    """Over agents at their goal: the step from which each stayed there."""
    lower_bound: int
    """Over the same agents: their distances on the empty floor."""
    fallbacks: int
    """Agent-epochs planned by the one-step fallback."""
    seconds: float
    """Planning time (wall clock, excluding the distance tables)."""


def solve_rolling(
    blocked: npt.ArrayLike,
    starts: Sequence[Cell],
    goals: Sequence[Cell],
    *,
    window: int = WINDOW,
    period: int = PERIOD,
    spacing: bool = True,
    max_steps: int | None = None,
    names: Sequence[str] | None = None,
) -> RollingResult:
    """Move every agent from its start to its goal on the grid `blocked` (True: wall).

    Runs epochs until every agent stands on its goal or `max_steps` (default
    four times the floor's rows plus columns) have run. Starts must be
    distinct free cells, and so must goals; TrafficError otherwise.
    """
    grid = np.asarray(blocked, dtype=bool)
    if grid.ndim != 2 or not 1 <= period <= window:
        raise TrafficError(
            f"needs a 2-D grid and 1 <= period <= window, not {grid.shape}, {period}, {window}"
        )
    rows, cols = grid.shape
    pos = _indices(grid, starts, "start")
    target = _indices(grid, goals, "goal")
    if len(pos) != len(target):
        raise TrafficError(f"{len(starts)} starts for {len(goals)} goals")
    agents = [f"agent{k:04d}" for k in range(len(pos))] if names is None else list(names)
    nbr = _neighbours(grid)
    dist = kernel.distances(nbr, target)
    if len(pos) and (dist[np.arange(len(pos)), pos] < 0).any():
        raise TrafficError("a goal cannot be reached from its agent's start")
    limit = 4 * (rows + cols) if max_steps is None else max_steps
    cells = nbr.shape[0] * (window + 2)
    seen, parent = np.zeros(cells, np.int64), np.zeros(cells, np.int32)
    keys, nodes = np.zeros(cells, np.int64), np.zeros(cells, np.int32)
    paths = np.zeros((len(pos), window + 1), np.int32)
    trail = [pos.copy()]
    stalled = np.zeros(len(pos), np.int64)
    stamp = fallbacks = steps = 0
    started = time.perf_counter()
    while steps < limit and (pos != target).any():
        remaining = dist[np.arange(len(pos)), pos]
        # lexsort's last key sorts first: at the goal last, then the most stalled,
        # the farthest, the lowest index.
        order = np.lexsort((np.arange(len(pos)), -remaining, -stalled, pos == target))
        stamp, fell = kernel.epoch(
            order.astype(np.int32),
            pos,
            target,
            dist,
            nbr,
            window,
            period,
            spacing,
            paths,
            stamp,
            seen,
            parent,
            keys,
            nodes,
        )
        fallbacks += fell
        run = min(period, limit - steps)
        trail.extend(paths[:, 1 : run + 1].T.copy())
        moved = paths[:, run]
        closer = dist[np.arange(len(pos)), moved] < remaining
        stalled = np.where(closer | (moved == target), 0, stalled + 1)
        pos, steps = moved.copy(), steps + run
    seconds = time.perf_counter() - started
    return _result(agents, np.array(trail), target, dist, cols, steps, fallbacks, seconds)


def _indices(
    grid: npt.NDArray[np.bool_], cells: Sequence[Cell], what: str
) -> npt.NDArray[np.int32]:
    rows, cols = grid.shape
    out = np.empty(len(cells), np.int32)
    for k, (r, c) in enumerate(cells):
        if not (0 <= r < rows and 0 <= c < cols) or grid[r, c]:
            raise TrafficError(f"{what} {(r, c)} is not a free cell of the {rows} x {cols} grid")
        out[k] = r * cols + c
    if len(set(out.tolist())) != len(out):
        raise TrafficError(f"two agents share a {what} cell")
    return out


def _neighbours(grid: npt.NDArray[np.bool_]) -> npt.NDArray[np.int32]:
    """Each free cell's 4 neighbours (up, down, left, right) as cell indices, -1 for none."""
    rows, cols = grid.shape
    free = ~grid
    index = np.indices(grid.shape)
    r, c = index[0], index[1]
    out = np.full((rows * cols, 4), -1, np.int32)
    for j, (dr, dc) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1))):
        nr, nc = r + dr, c + dc
        ok = free & (nr >= 0) & (nr < rows) & (nc >= 0) & (nc < cols)
        ok[ok] &= free[nr[ok], nc[ok]]
        out[:, j] = np.where(ok, nr * cols + nc, -1).ravel()
    return out


def _result(
    agents: list[str],
    trail: npt.NDArray[np.int32],
    target: npt.NDArray[np.int32],
    dist: npt.NDArray[np.int32],
    cols: int,
    steps: int,
    fallbacks: int,
    seconds: float,
) -> RollingResult:
    plans, soc, lower, reached = [], 0, 0, 0
    for a, name in enumerate(agents):
        column = trail[:, a]
        plans.append(
            Plan(agent=name, t0=0, cells=tuple((int(i) // cols, int(i) % cols) for i in column))
        )
        if column[-1] == target[a]:
            away = np.flatnonzero(column != target[a])
            reached += 1
            soc += int(away[-1]) + 1 if away.size else 0
            lower += int(dist[a, column[0]])
    return RollingResult(tuple(plans), reached, steps, soc, lower, fallbacks, seconds)

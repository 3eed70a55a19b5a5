"""An independent oracle for grid plans: does any pair of agents collide?

Written apart from the planner and its reservation table, and as plainly as
possible, so that tests and pipelines can trust it to judge any planner
(STYLE: independent oracles; compare `pypibt`'s `is_valid_mapf_solution`).
It replays every agent's trajectory timestep by timestep and reports, in the
sense of the report's section 4.4.5:

- ``vertex``: two agents in one cell at one timestep;
- ``swap``: two agents exchanging cells in one step;
- ``spacing``: an agent entering a cell another agent occupied at the
  previous timestep (only with ``spacing=True``);
- ``blocked``: a plan cell off the grid or on a blocked cell;
- ``teleport``: consecutive cells of a trajectory that are neither equal nor
  4-adjacent, within a plan or where a plan takes over from the previous one.

An agent may have several plans (one per goal over a run): each holds from
its `t0` until the next one starts, the last one for ever after its end.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from spice.traffic.model import Cell, Plan

__all__ = ["Conflict", "ConflictKind", "conflicts"]

ConflictKind = Literal["vertex", "swap", "spacing", "blocked", "teleport"]


@dataclass(frozen=True, slots=True)
class Conflict:
    """A violation found at timestep `time` involving `agents` at `cell`.

    For ``spacing`` the first agent is the one that moved in, the second the
    one that was there before.
    """

    kind: ConflictKind
    time: int
    agents: tuple[str, ...]
    cell: Cell


def conflicts(
    plans: Iterable[Plan],
    starts: Mapping[str, Cell] | None = None,
    blocked: npt.ArrayLike | None = None,
    *,
    spacing: bool = True,
) -> list[Conflict]:
    """Every conflict among `plans`, in time order; empty when they are valid.

    `starts` gives where each agent stands before its first plan (for ever,
    if it has none); an agent missing from it is absent until its first
    plan. `blocked` is the grid (``blocked[row, col]``); without it cells are
    not checked against walls.
    """
    by_agent: dict[str, list[Plan]] = {}
    for p in plans:
        by_agent.setdefault(p.agent, []).append(p)
    starts = dict(starts or {})
    names = sorted(set(by_agent) | set(starts))
    all_plans = [p for name in names for p in by_agent.get(name, [])]
    lo = min([p.t0 for p in all_plans], default=0)
    hi = max([p.t_end for p in all_plans], default=0) + 2
    found = _shape_conflicts(all_plans, blocked)
    tracks = {
        name: _track(sorted(by_agent.get(name, []), key=lambda p: p.t0), starts.get(name), lo, hi)
        for name in names
    }
    found += _teleports(by_agent, tracks, starts, lo)
    for t in range(lo, hi + 1):
        found += _vertex(tracks, names, t - lo, t)
        if t > lo:
            found += _moves(tracks, names, t - lo, t, spacing)
    return sorted(found, key=lambda c: (c.time, c.kind, c.agents, c.cell))


def _track(plans: list[Plan], start: Cell | None, lo: int, hi: int) -> list[Cell | None]:
    """The agent's cell at every timestep lo..hi (None where absent)."""
    cells: list[Cell | None] = [start] * (hi - lo + 1)
    for k, p in enumerate(plans):
        until = plans[k + 1].t0 if k + 1 < len(plans) else hi + 1
        for t in range(p.t0, until):
            cells[t - lo] = p.cells[min(t - p.t0, len(p.cells) - 1)]
    return cells


def _shape_conflicts(plans: list[Plan], blocked: npt.ArrayLike | None) -> list[Conflict]:
    grid = None if blocked is None else np.asarray(blocked, dtype=bool)
    found = []
    for p in plans:
        for k, (row, col) in enumerate(p.cells):
            if grid is not None and not (
                0 <= row < grid.shape[0] and 0 <= col < grid.shape[1] and not grid[row, col]
            ):
                found.append(Conflict("blocked", p.t0 + k, (p.agent,), (row, col)))
            if k and abs(row - p.cells[k - 1][0]) + abs(col - p.cells[k - 1][1]) > 1:
                found.append(Conflict("teleport", p.t0 + k, (p.agent,), (row, col)))
    return found


def _teleports(
    by_agent: dict[str, list[Plan]],
    tracks: dict[str, list[Cell | None]],
    starts: dict[str, Cell],
    lo: int,
) -> list[Conflict]:
    """Plans that do not start next to where the agent was one step before."""
    found = []
    for name, plans in sorted(by_agent.items()):
        for p in plans:
            before = tracks[name][p.t0 - lo - 1] if p.t0 > lo else starts.get(name)
            if before is not None and abs(before[0] - p.start[0]) + abs(before[1] - p.start[1]) > 1:
                found.append(Conflict("teleport", p.t0, (name,), p.start))
    return found


def _vertex(
    tracks: dict[str, list[Cell | None]], names: list[str], k: int, t: int
) -> list[Conflict]:
    at: dict[Cell, list[str]] = {}
    for name in names:
        cell = tracks[name][k]
        if cell is not None:
            at.setdefault(cell, []).append(name)
    return [Conflict("vertex", t, tuple(who), cell) for cell, who in at.items() if len(who) > 1]


def _moves(
    tracks: dict[str, list[Cell | None]], names: list[str], k: int, t: int, spacing: bool
) -> list[Conflict]:
    """Swap and spacing conflicts of the step from t - 1 to t."""
    before: dict[Cell, list[str]] = {}
    for name in names:
        cell = tracks[name][k - 1]
        if cell is not None:
            before.setdefault(cell, []).append(name)
    found = []
    for a in names:
        old, new = tracks[a][k - 1], tracks[a][k]
        if old is None or new is None or old == new:
            continue
        for b in before.get(new, []):
            if b == a:
                continue
            if tracks[b][k] == old:
                if a < b:
                    found.append(Conflict("swap", t, (a, b), new))
            elif spacing:
                found.append(Conflict("spacing", t, (a, b), new))
    return found

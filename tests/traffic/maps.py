"""Tiny grids for the traffic tests, drawn as text: '#' blocked, '.' free."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spice.traffic import Cell, Plan
from spice.traffic.stap import Grid, Token, plan


def grid(text: str) -> npt.NDArray[np.bool_]:
    """The blocked array of a text map (rows top to bottom, no blank lines)."""
    rows = [line.strip() for line in text.strip().splitlines()]
    return np.array([[ch == "#" for ch in row] for row in rows], dtype=bool)


def token(text: str, starts: dict[str, Cell]) -> Token:
    """A token on the map with `starts` joined, in sorted name order."""
    t = Token(Grid(grid(text)))
    for name in sorted(starts):
        t.join(name, starts[name])
    return t


def plan_and_commit(t: Token, agent: str, goal: Cell, t0: int = 0, spacing: bool = True) -> Plan:
    """Plan `agent` from where it is at `t0`, commit, and return the plan."""
    result = plan(t, agent, t.position(agent, t0), goal, t0, spacing=spacing)
    assert result is not None, f"no plan for {agent} to {goal}"
    t.commit(result)
    return result

"""The value types of grid planning: cells and plans (report, section 4.4.5).

A cell is ``(row, col)`` of the planner's grid, row being the y index. A plan
is the sequence of cells an agent occupies at consecutive unit timesteps,
starting at its own start step `t0`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Cell", "Plan"]

Cell = tuple[int, int]
"""A grid cell as ``(row, col)``."""


@dataclass(frozen=True, slots=True)
class Plan:
    """The cells `agent` occupies at timesteps ``t0, t0 + 1, ...``.

    After its last cell the agent stays at its goal for ever, so `cell_at` is
    defined for every ``t >= t0``.
    """

    agent: str
    t0: int
    cells: tuple[Cell, ...]

    def __post_init__(self) -> None:
        if not self.cells:
            raise ValueError(f"the plan of agent {self.agent!r} has no cells; give it at least one")

    @property
    def start(self) -> Cell:
        """The cell at `t0`."""
        return self.cells[0]

    @property
    def goal(self) -> Cell:
        """The last cell, where the agent stays after the plan ends."""
        return self.cells[-1]

    @property
    def t_end(self) -> int:
        """The timestep of the last cell (the arrival at the goal)."""
        return self.t0 + len(self.cells) - 1

    def cell_at(self, t: int) -> Cell:
        """The cell at timestep `t` (the goal after `t_end`)."""
        if t < self.t0:
            raise ValueError(
                f"the plan of {self.agent!r} starts at t={self.t0}, not before (t={t})"
            )
        return self.cells[min(t - self.t0, len(self.cells) - 1)]

"""The roles a strategy or a fleet fills, as base classes the runtime can ask questions of.

`Traffic` is a strategy's planner component (`Strategy.traffic`), `Plant` the
world that moves the carriers (the simulator; real robots are another). The
runtime asks them for what `spice state` shows, without knowing which
planner or plant it has.
"""

from __future__ import annotations

from typing import Any

from spice.kernel.component import Component
from spice.kernel.positions import TracksPositions

__all__ = ["Plant", "Traffic"]


class Traffic(TracksPositions):
    """A strategy's traffic component: plans the carriers' paths."""

    def plan_of(self, carrier: str) -> dict[str, Any] | None:
        """The carrier's plan from now on, as JSON-ready data (`planner`, `waypoints`, ...)."""
        return None

    def synchronised_step(self) -> int | None:
        """The step of a synchronised execution (STAP), None for planners without one."""
        return None


class Plant(Component):
    """The world that turns the carriers' commands into their poses."""

    def pose_of(self, carrier: str) -> tuple[float, float, float] | None:
        """The carrier's pose (x, y, theta) as the plant has it, None for one not on."""
        return None

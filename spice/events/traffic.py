"""Events of the traffic planners: the plans they give carriers."""

from __future__ import annotations

from typing import ClassVar

import msgspec

from spice.events._base import Event, NonNegInt

__all__ = ["PlanEmitted", "Waypoint"]


class Waypoint(msgspec.Struct, frozen=True, kw_only=True):
    """One point of a plan: a world position and the run time to be there.

    For a spatial planner (FPSP) `t_ns` is the time the plan was made; for a
    space-time planner (STAP) it is the time step at which the carrier must
    occupy the point.
    """

    x: float
    y: float
    t_ns: NonNegInt


class PlanEmitted(Event, frozen=True, kw_only=True):
    """A planner gave a carrier a path to a goal (a decision)."""

    topic: ClassVar[str] = "/traffic/plan"

    carrier: str
    planner: str
    waypoints: tuple[Waypoint, ...]

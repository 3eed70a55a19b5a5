"""Events of traffic management: goals, plans and the execution of plans."""

from __future__ import annotations

from typing import ClassVar

import msgspec

from spice.events._base import Event, NonNegInt

__all__ = ["GoalReached", "GoalSet", "PlanEmitted", "PlanFailed", "StepAdvanced", "Waypoint"]


class Waypoint(msgspec.Struct, frozen=True, kw_only=True, gc=False):
    """One point of a plan, world frame, metres."""

    x: float
    y: float


class GoalSet(Event, frozen=True, kw_only=True):
    """A carrier asks its planner for a path to a pose.

    `purpose` says why: `queue`, `processing` (through the entry), `exit`.
    """

    topic: ClassVar[str] = "/traffic/goal"

    carrier: str
    x: float
    y: float
    theta: float
    purpose: str


class PlanEmitted(Event, frozen=True, kw_only=True):
    """A planner gave a carrier a path to its goal.

    For the space-time planner (STAP) waypoint i is the cell the carrier must
    occupy at execution step `start_step + i`; for spatial planners the
    waypoints are a path and `start_step` is 0.
    """

    topic: ClassVar[str] = "/traffic/plan"

    carrier: str
    planner: str
    start_step: NonNegInt
    waypoints: tuple[Waypoint, ...]


class PlanFailed(Event, frozen=True, kw_only=True):
    """A planner found no path for now; the carrier waits a step and asks again."""

    topic: ClassVar[str] = "/traffic/plan_failed"

    carrier: str
    planner: str
    reason: str


class StepAdvanced(Event, frozen=True, kw_only=True):
    """STAP's synchronised execution moved to its next step (report 4.4.5).

    All carriers with a plan were within the tolerance of their waypoint.
    """

    topic: ClassVar[str] = "/traffic/step"

    step: NonNegInt


class GoalReached(Event, frozen=True, kw_only=True):
    """A carrier's plan is done and it stands at its goal (the navigator's result)."""

    topic: ClassVar[str] = "/traffic/goal_reached"

    carrier: str
    purpose: str

"""Errors of the traffic planners.

`TrafficError` is the area's subclass of `SpiceError`; it also derives from
`ValueError` because every case is a bad argument (an unknown agent, a cell
off the grid, a goal that belongs to another carrier).
"""

from __future__ import annotations

from spice.errors import SpiceError

__all__ = ["GoalTakenError", "TrafficError"]


class TrafficError(SpiceError, ValueError):
    """A planner or its reservation table was asked something that cannot hold."""


class GoalTakenError(TrafficError):
    """A goal is another carrier's goal or the cell where it stands without a plan.

    Goals are never shared (report, section 3.4): a carrier stays at its goal
    forever after arriving, so two carriers aiming at one cell would collide.
    """

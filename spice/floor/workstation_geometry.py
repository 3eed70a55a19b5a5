"""Where a workstation's gantry, footprint and static queue points lie (report 3.3.2, 3.5).

A workstation is a 1 m gantry that carriers drive straight through along its
heading h, all poses facing h:

    entry      = centre - 0.5 m * (cos h, sin h)
    processing = centre
    exit       = centre + 0.5 m * (cos h, sin h)

Its footprint, lethal in the costmap (report 4.5.1), is the 1 m square centred
on the centre with sides along and across the heading.

The three static queue points (report 3.5: "0.75 m to the side of the
workstation center, spaced by 0.6 m from entry towards the exit") lie on a line
parallel to the heading, 0.75 m to one side of the centre, at -0.6, 0 and
+0.6 m along the heading. Read so, the row is centred on the workstation (it
spans 1.2 m beside the 1 m gantry, its first point 0.1 m short of the entry),
and "from entry towards the exit" fixes the order: queue point 0, the head of
the queue, is the one nearest the entry. Each queuing carrier faces away from
the workstation, perpendicular to the heading, so all three are parallel and
each can drive straight out of its spot (the report's reason).

The side is the workstation's `left` (h + 90 degrees, the left of a carrier
driving through) or `right` (h - 90 degrees); the scenario picks it, because
neighbouring workstations may leave room on one side only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from spice.floor._frame import FloatArray, Pose2D

__all__ = [
    "GANTRY_LENGTH",
    "QUEUE_OFFSET",
    "QUEUE_POINTS",
    "QUEUE_SPACING",
    "QueueSide",
    "WorkstationGeometry",
    "footprint_clearance",
    "workstation_geometry",
]

QueueSide = Literal["left", "right"]

#: Side of the square gantry, entry to exit (report 3.3.2, 4.5.1).
GANTRY_LENGTH = 1.0
#: Distance of the queue points from the centre line (report 3.5).
QUEUE_OFFSET = 0.75
#: Spacing of the queue points along the heading (report 3.5).
QUEUE_SPACING = 0.6
#: Number of static queue points per workstation (report 3.5, figure 3.5).
QUEUE_POINTS = 3


@dataclass(frozen=True, eq=False)
class WorkstationGeometry:
    """The poses and shapes of one placed workstation (world frame)."""

    entry: Pose2D
    processing: Pose2D
    exit: Pose2D
    footprint: FloatArray
    """The lethal 1 m square, 4 x 2 corners counter-clockwise (read-only)."""
    queue_points: tuple[Pose2D, ...]
    """The static queue points, head of the queue (nearest the entry) first."""


def workstation_geometry(
    x: float, y: float, heading: float, queue_side: QueueSide = "left"
) -> WorkstationGeometry:
    """The gantry poses, footprint and static queue points of a workstation at (x, y, heading)."""
    if queue_side not in ("left", "right"):
        raise ValueError(f"queue_side must be 'left' or 'right', not {queue_side!r}")
    along = np.array([math.cos(heading), math.sin(heading)])
    across = np.array([-along[1], along[0]])  # the workstation's left
    centre = np.array([x, y])
    half = GANTRY_LENGTH / 2

    def pose(point: FloatArray, theta: float) -> Pose2D:
        return Pose2D(float(point[0]), float(point[1]), theta)

    corners = [centre + sa * half * along + sc * half * across for sa, sc in _SQUARE]
    footprint = np.array(corners)
    footprint.flags.writeable = False
    sign = 1.0 if queue_side == "left" else -1.0
    facing = _wrap(heading + sign * math.pi / 2)
    offsets = (np.arange(QUEUE_POINTS) - (QUEUE_POINTS - 1) / 2) * QUEUE_SPACING
    queue = tuple(pose(centre + sign * QUEUE_OFFSET * across + s * along, facing) for s in offsets)
    facing_through = _wrap(heading)
    return WorkstationGeometry(
        entry=pose(centre - half * along, facing_through),
        processing=pose(centre, facing_through),
        exit=pose(centre + half * along, facing_through),
        footprint=footprint,
        queue_points=queue,
    )


# Corners of the unit square as (along, across) signs, counter-clockwise.
_SQUARE = ((-1, -1), (1, -1), (1, 1), (-1, 1))


def footprint_clearance(geometry: WorkstationGeometry, x: float, y: float) -> float:
    """Distance from world point (x, y) to the footprint square; 0 inside it."""
    centre = geometry.processing
    c, s = math.cos(centre.theta), math.sin(centre.theta)
    dx, dy = x - centre.x, y - centre.y
    half = GANTRY_LENGTH / 2
    along = max(abs(c * dx + s * dy) - half, 0.0)
    across = max(abs(-s * dx + c * dy) - half, 0.0)
    return math.hypot(along, across)


def _wrap(angle: float) -> float:
    """`angle` in (-pi, pi]."""
    wrapped = math.remainder(angle, math.tau)
    return math.pi if wrapped == -math.pi else wrapped

"""A path-following controller of the DWB kind, for spatial plans (FPSP, report 4.4.4).

The real robots followed FPSP's paths with Nav2's DWB controller, whose
critics trade path alignment for smoothness, so robots cut corners (report
5.3). This is the usual pure-pursuit reduction of that behaviour: steer
towards the point one look-ahead distance along the path, at full speed on
straight stretches and slower in turns and near the goal, and stop when
another robot is close ahead (what the local costmap did with the lidar).

Pure functions, plain floats: called every control period for every carrier.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from spice.sim.kinematics import wrap_angle

__all__ = ["FOLLOWER", "FollowParams", "blocked_ahead", "follow"]


@dataclass(frozen=True, slots=True)
class FollowParams:
    """Look-ahead, speeds and tolerances of the path follower.

    `lookahead` 0.3 m is a little more than a carrier's diameter, what makes
    pure pursuit cut corners about as much as the report's videos show;
    `goal_tolerance` 0.1 m is the STAP controller's d_max, so both strategies
    stop at their goals alike; `stop_distance` is the gap (centre to centre)
    below which a carrier ahead stops it: 2 x 0.22 m radius plus 0.16 m.
    """

    lookahead: float = 0.3
    v_max: float = 0.4
    v_min: float = 0.05
    omega_max: float = 1.56
    turn_in_place: float = 0.8
    goal_tolerance: float = 0.1
    stop_distance: float = 0.6
    ahead_angle: float = 0.6


FOLLOWER = FollowParams()


def follow(
    x: float,
    y: float,
    theta: float,
    path: Sequence[tuple[float, float]],
    start: int,
    goal_theta: float | None,
    params: FollowParams = FOLLOWER,
) -> tuple[float, float, int]:
    """(v, omega, progress) to follow `path` from the robot's pose.

    `start` is the index of the path point the robot had reached last time
    (its progress); the returned progress never goes back, so a robot that
    cuts a corner does not turn round to the point it skipped.
    """
    last = len(path) - 1
    gx, gy = path[last]
    if math.hypot(gx - x, gy - y) <= params.goal_tolerance:
        if goal_theta is None:
            return 0.0, 0.0, last
        error = wrap_angle(goal_theta - theta)
        return 0.0, _clamp(error, params.omega_max) if abs(error) > 0.05 else 0.0, last
    i = start
    while i < last and math.hypot(path[i][0] - x, path[i][1] - y) < params.lookahead:
        i += 1
    tx, ty = path[i]
    heading = wrap_angle(math.atan2(ty - y, tx - x) - theta)
    omega = _clamp(2.0 * heading, params.omega_max)
    if abs(heading) > params.turn_in_place:
        return 0.0, omega, i
    remaining = math.hypot(gx - x, gy - y)
    v = params.v_max * max(0.0, math.cos(heading)) * min(1.0, remaining / params.lookahead)
    return max(v, params.v_min), omega, i


def blocked_ahead(
    x: float,
    y: float,
    theta: float,
    others: Sequence[tuple[float, float]],
    params: FollowParams = FOLLOWER,
) -> bool:
    """Whether another robot is within the stop distance in front (the local costmap's stop)."""
    for ox, oy in others:
        dx, dy = ox - x, oy - y
        distance = math.hypot(dx, dy)
        if distance < params.stop_distance:
            bearing = abs(wrap_angle(math.atan2(dy, dx) - theta))
            if bearing < params.ahead_angle:
                return True
    return False


def _clamp(value: float, limit: float) -> float:
    return -limit if value < -limit else limit if value > limit else value

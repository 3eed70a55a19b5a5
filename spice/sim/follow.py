"""A path-following controller of the DWB kind, for spatial plans (FPSP, report 4.4.4).

The real robots followed FPSP's paths with Nav2's DWB controller, whose
critics trade path alignment for smoothness, so robots cut corners (report
5.3). This is the usual pure-pursuit reduction of that behaviour: steer
towards the point one look-ahead distance along the path, at full speed on
straight stretches and slower in turns and near the goal, and stop when
the next second of driving would bring it too close to another robot, from
whichever side (what DWB's obstacle critic did on the lidar's local
costmap; `blocked_ahead` says why this rule and not a cone ahead).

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
    stop at their goals alike. `stop_distance` 0.46 m (centre to centre) is
    two 0.22 m radii plus 2 cm, one sigma of the localisation noise: less
    than the 0.47 m FPSP keeps its plans off other carriers
    (`spice.traffic.fpsp.planner.FpspPlanner.robot_keep_out`), so a planned path
    never stops its follower, and less than the 0.5 m between queue points.
    `horizon` 1 s of driving, checked at `samples` points, covers the
    braking distance from full speed (0.16 m at 0.5 m/s^2) with the other
    coming on as fast.
    """

    lookahead: float = 0.3
    v_max: float = 0.4
    v_min: float = 0.05
    omega_max: float = 1.56
    turn_in_place: float = 0.8
    goal_tolerance: float = 0.1
    stop_distance: float = 0.46
    horizon: float = 1.0
    samples: int = 5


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
    remaining = math.hypot(gx - x, gy - y)
    if remaining <= params.goal_tolerance:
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
    v = params.v_max * max(0.0, math.cos(heading)) * min(1.0, remaining / params.lookahead)
    return max(v, params.v_min), omega, i


def blocked_ahead(
    x: float,
    y: float,
    theta: float,
    v: float,
    omega: float,
    others: Sequence[tuple[float, float, float, float]],
    params: FollowParams = FOLLOWER,
) -> bool:
    """Whether driving (v, omega) would bring the carrier too close to another (the local costmap).

    `others` are (x, y, vx, vy) of the other carriers. DWB scores each
    candidate trajectory against the local costmap, where the lidar puts the
    other robots, and refuses one whose footprint would touch them. Here the
    carrier's centre is rolled out along the arc of (v, omega) for `horizon`
    seconds at `samples` points, the others at their velocities; the command
    is refused if at one of those times the carrier comes within
    `stop_distance` of another AND nearer to it than it is now. So a carrier
    closing in from any side stops, while one backing off, turning on the
    spot (v = 0) or passing at a safe distance goes on.

    Why not the simpler rules: the old cone (stop for a robot within 0.6 m and
    0.6 rad of the heading) let carriers drive into neighbours beside them
    while turning, 26 of the 37 contacts of a 5-carrier FPSP run; rolling out
    against the others standing still left two carriers converging at an angle
    to meet side by side (7 of 8 contacts). The real local costmap, refreshed
    with every scan and inflated, kept the robots further apart than a
    snapshot of bare discs; predicting the others over the horizon stands in
    for that margin (bench/RESULTS.md, "FPSP error profile").
    """
    if v == 0.0:
        return False
    safe = params.stop_distance
    horizon = params.horizon
    near = []
    for ox, oy, ovx, ovy in others:
        d2 = (ox - x) ** 2 + (oy - y) ** 2
        reach = (abs(v) + math.hypot(ovx, ovy)) * horizon + safe
        if d2 < reach * reach:
            near.append((ox, oy, ovx, ovy, d2))
    if not near:
        return False
    safe2 = safe * safe
    n = params.samples
    for k in range(1, n + 1):
        t = horizon * k / n
        px, py = _along_arc(x, y, theta, v, omega, t)
        for ox, oy, ovx, ovy, d2 in near:
            d = (px - ox - ovx * t) ** 2 + (py - oy - ovy * t) ** 2
            if d < safe2 and d < d2:
                return True
    return False


def _along_arc(
    x: float, y: float, theta: float, v: float, omega: float, t: float
) -> tuple[float, float]:
    """Where (v, omega) held for t seconds takes the point (x, y) heading theta (the chord)."""
    half = 0.5 * omega * t
    chord = v * t * (math.sin(half) / half if abs(half) > 1e-6 else 1.0)
    return x + chord * math.cos(theta + half), y + chord * math.sin(theta + half)


def _clamp(value: float, limit: float) -> float:
    return -limit if value < -limit else limit if value > limit else value

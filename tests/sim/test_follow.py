"""The DWB-like path follower: reaches the goal, cuts corners a little, stops for robots ahead."""

from __future__ import annotations

import math

from hypothesis import assume, given
from hypothesis import strategies as st

from spice.sim.follow import FOLLOWER, blocked_ahead, follow
from spice.sim.kinematics import BodyState, step


def l_path() -> list[tuple[float, float]]:
    return [(i * 0.05, 0.0) for i in range(41)] + [(2.0, j * 0.05) for j in range(1, 41)]


def drive(path: list[tuple[float, float]], ticks: int = 400) -> tuple[BodyState, float]:
    body, progress, worst = BodyState(0.0, 0.0, 0.0), 0, 0.0
    for _ in range(ticks):
        v, w, progress = follow(body.x, body.y, body.theta, path, progress, math.pi / 2)
        body = step(body, v, w, 0.1)
        worst = max(worst, min(math.hypot(body.x - px, body.y - py) for px, py in path))
    return body, worst


def test_it_reaches_the_goal_and_its_heading() -> None:
    body, _ = drive(l_path())
    assert math.hypot(body.x - 2.0, body.y - 2.0) <= FOLLOWER.goal_tolerance + 0.02
    assert abs(body.theta - math.pi / 2) < 0.1


def test_it_cuts_the_corner_but_stays_near_the_path() -> None:
    _, worst = drive(l_path())
    assert 0.02 < worst < FOLLOWER.lookahead


@given(st.floats(-3.0, 3.0))
def test_progress_never_goes_back(theta: float) -> None:
    path = l_path()
    _, _, first = follow(1.0, 0.0, theta, path, 0, None)
    _, _, again = follow(0.0, 0.0, theta, path, first, None)
    assert again >= first


def test_a_robot_ahead_stops_it_one_behind_does_not() -> None:
    assert blocked_ahead(0.0, 0.0, 0.0, 0.4, 0.0, [(0.7, 0.05, 0.0, 0.0)])
    assert not blocked_ahead(0.0, 0.0, 0.0, 0.4, 0.0, [(-0.5, 0.0, 0.0, 0.0)])
    assert not blocked_ahead(0.0, 0.0, 0.0, 0.4, 0.0, [(1.5, 0.0, 0.0, 0.0)])


def test_a_robot_beside_it_stops_a_turn_towards_it_not_a_turn_away() -> None:
    beside = [(0.3, 0.45, 0.0, 0.0)]  # 0.54 m away, 56 degrees to the left
    assert blocked_ahead(0.0, 0.0, 0.0, 0.4, 1.0, beside)  # the cone rule missed this one
    assert not blocked_ahead(0.0, 0.0, 0.0, 0.4, -1.0, beside)


def test_backing_off_and_turning_on_the_spot_are_never_blocked() -> None:
    touching = [(0.45, 0.0, 0.0, 0.0)]
    assert not blocked_ahead(0.0, 0.0, 0.0, -0.2, 0.0, touching)
    assert not blocked_ahead(0.0, 0.0, 0.0, 0.0, 1.5, touching)
    assert not blocked_ahead(0.0, 0.0, math.pi, 0.4, 0.0, touching)  # driving away from it


def test_a_robot_crossing_its_way_stops_it_before_they_meet() -> None:
    # Standing still it would be 0.7 m off the path; coming on at 0.4 m/s it is in the way.
    crossing = [(0.6, -0.7, 0.0, 0.4)]
    assert blocked_ahead(0.0, 0.0, 0.0, 0.4, 0.0, crossing)
    assert not blocked_ahead(0.0, 0.0, 0.0, 0.4, 0.0, [(0.6, -0.7, 0.0, 0.0)])


@given(
    st.floats(0.3, 2 * math.pi - 0.3),
    st.floats(-0.3, 0.3),
    st.floats(0.6, 1.6),
    st.floats(0.6, 1.6),
)
def test_two_carriers_on_crossing_straight_paths_never_touch(
    angle: float, offset: float, da: float, db: float
) -> None:
    """Closed loop, no noise: each follows a straight path across the other's, both check."""
    starts = [(-da, offset), (-db * math.cos(angle), -db * math.sin(angle))]
    goals = [(3.0, offset), (3.0 * math.cos(angle), 3.0 * math.sin(angle))]
    assume(math.dist(*starts) > 0.6)
    paths = [
        [(a[0] + (b[0] - a[0]) * k / 80, a[1] + (b[1] - a[1]) * k / 80) for k in range(81)]
        for a, b in zip(starts, goals, strict=True)
    ]
    bodies = [BodyState(starts[0][0], starts[0][1], 0.0), BodyState(*starts[1], angle)]
    progress = [0, 0]
    closest = math.inf
    for _ in range(200):
        moved = []
        for k, body in enumerate(bodies):
            other = bodies[1 - k]
            v, w, progress[k] = follow(body.x, body.y, body.theta, paths[k], progress[k], None)
            velocity = (other.v * math.cos(other.theta), other.v * math.sin(other.theta))
            if blocked_ahead(body.x, body.y, body.theta, v, w, [(other.x, other.y, *velocity)]):
                v = 0.0
            moved.append(step(body, v, w, 0.1))
        bodies = moved
        closest = min(closest, math.hypot(bodies[0].x - bodies[1].x, bodies[0].y - bodies[1].y))
    assert closest > 2 * 0.22

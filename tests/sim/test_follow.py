"""The DWB-like path follower: reaches the goal, cuts corners a little, stops for robots ahead."""

from __future__ import annotations

import math

from hypothesis import given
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
    assert blocked_ahead(0.0, 0.0, 0.0, [(0.5, 0.05)])
    assert not blocked_ahead(0.0, 0.0, 0.0, [(-0.5, 0.0)])
    assert not blocked_ahead(0.0, 0.0, 0.0, [(1.5, 0.0)])

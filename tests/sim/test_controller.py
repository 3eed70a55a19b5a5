"""The STAP controller (report 4.4.5): cases A, B, C, bounds, and the loop closed with `step`."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from spice.sim import (
    STAP_CONTROLLER,
    BodyState,
    ControllerParams,
    NoiseSource,
    SimError,
    step,
    stream_id,
    track,
)

P = STAP_CONTROLLER


def test_case_a_turns_on_the_spot_towards_the_goal() -> None:
    assert track(0.0, 0.0, 0.0, 1.0, 0.5, None) == pytest.approx((0.0, math.atan(0.5)))
    assert track(0.0, 0.0, 0.0, 0.0, -1.0, 0.3) == (0.0, -1.56)  # phi = -pi/2, bounded
    # Goal behind: phi = pi is bounded to omega_max, turning counter-clockwise.
    assert track(0.0, 0.0, 0.0, -1.0, 0.0, None) == (0.0, 1.56)
    # The heading difference is wrapped: from heading 3.0 to direction -3.0 is +0.28 rad.
    v, omega = track(0.0, 0.0, 3.0, math.cos(-3.0), math.sin(-3.0), None)
    assert (v, omega) == pytest.approx((0.0, 2 * math.pi - 6.0))


def test_case_b_drives_with_v_equal_to_the_distance() -> None:
    assert track(0.0, 0.0, 0.0, 0.25, 0.0, None) == (0.25, 0.0)
    v, omega = track(1.0, 1.0, 0.0, 1.3, 1.0 + 0.3 * math.tan(0.2), 0.0)
    assert v == pytest.approx(0.3 / math.cos(0.2))
    assert omega == pytest.approx(0.2)


def test_case_b_bounds_v_and_omega() -> None:
    v, omega = track(0.0, 0.0, 0.0, 2.0, 0.1, None)  # far: V = d_g > V_max
    assert v == 0.4
    assert omega == 0.1  # phi = 0.05 < omega_min
    v, omega = track(0.0, 0.0, 0.0, 0.12, -0.001, None)  # d_g = 0.12 m > V_min, phi tiny
    assert v == pytest.approx(0.12, abs=1e-4)
    assert omega == -0.1


def test_case_c_turns_to_the_goal_orientation() -> None:
    assert track(0.0, 0.0, 0.0, 0.05, 0.0, 1.0) == (0.0, 1.0)
    assert track(0.0, 0.0, 0.0, 0.05, 0.05, -0.05) == (0.0, -0.1)  # bounded up to omega_min
    assert track(0.0, 0.0, 0.0, 0.0, 0.0, 3.0) == (0.0, 1.56)  # bounded down to omega_max
    assert track(0.0, 0.0, 0.3, 0.0, 0.0, 0.3) == (0.0, 0.0)  # aligned: stands still
    assert track(0.0, 0.0, 0.3, 0.0, 0.0, None) == (0.0, 0.0)  # no orientation asked
    # The shortest way round: from 3.0 to -3.0 rad is +0.28 rad, not -6.0.
    assert track(0.0, 0.0, 3.0, 0.0, 0.0, -3.0) == pytest.approx((0.0, 2 * math.pi - 6.0))


def test_thresholds_exactly_on_the_boundary() -> None:
    # d_g == d_max: at the goal (case C), so no driving.
    assert track(0.0, 0.0, 0.0, 0.1, 0.0, 0.5) == (0.0, 0.5)
    # |phi| == phi_max: not aligned (case A), so turn first.
    assert track(0.0, 0.0, -0.25, 1.0, 0.0, None) == (0.0, 0.25)
    assert track(0.0, 0.0, 0.25, 1.0, 0.0, None) == (0.0, -0.25)


def test_params_are_validated() -> None:
    with pytest.raises(SimError, match="d_max"):
        ControllerParams(d_max=0.0)
    with pytest.raises(SimError, match="phi_max"):
        ControllerParams(phi_max=4.0)
    with pytest.raises(SimError, match="omega_min"):
        ControllerParams(omega_min=2.0)
    with pytest.raises(SimError, match="v_min"):
        ControllerParams(v_min=-0.1)


coord = st.floats(-5.0, 5.0)
angle = st.floats(-math.pi, math.pi)


@given(x=coord, y=coord, theta=angle, gx=coord, gy=coord, gtheta=st.none() | angle)
def test_velocities_are_within_bounds_and_zero_only_where_the_report_says(
    x: float, y: float, theta: float, gx: float, gy: float, gtheta: float | None
) -> None:
    d_g = math.hypot(gx - x, gy - y)
    # Oracle for phi by another route than wrap_angle; keep clear of the case boundaries.
    bearing = math.atan2(gy - y, gx - x) - theta
    phi = math.atan2(math.sin(bearing), math.cos(bearing))
    assume(abs(d_g - P.d_max) > 1e-9 and abs(abs(phi) - P.phi_max) > 1e-9)
    v, omega = track(x, y, theta, gx, gy, gtheta)
    assert v == 0.0 or P.v_min <= v <= P.v_max
    assert omega == 0.0 or P.omega_min <= abs(omega) <= P.omega_max
    if d_g < P.d_max:  # C
        assert v == 0.0
        if gtheta is None:
            assert omega == 0.0
        else:
            yaw_error = math.atan2(math.sin(gtheta - theta), math.cos(gtheta - theta))
            # The oracle rounds near 0; any non-zero error, however tiny, gets omega_min.
            assert omega != 0.0 if abs(yaw_error) > 1e-12 else abs(omega) in (0.0, P.omega_min)
            if abs(yaw_error) > 1e-9 and abs(abs(yaw_error) - math.pi) > 1e-9:
                assert math.copysign(1.0, omega) == math.copysign(1.0, yaw_error)
    elif abs(phi) > P.phi_max:  # A
        assert v == 0.0
        assert omega != 0.0
        assert math.copysign(1.0, omega) == math.copysign(1.0, phi) or abs(phi) > math.pi - 1e-9
    else:  # B
        assert v == pytest.approx(min(max(d_g, P.v_min), P.v_max))
        assert omega != 0.0 if abs(phi) > 1e-12 else abs(omega) in (0.0, P.omega_min)


def drive(
    start: BodyState, goal: tuple[float, float, float], ticks: int, noise: NoiseSource | None = None
) -> list[BodyState]:
    """Close the loop: `track` then `step`, dt = 0.1 s."""
    states = [start]
    for tick in range(ticks):
        s = states[-1]
        v, omega = track(s.x, s.y, s.theta, *goal)
        slip = noise.draw(tick) if noise else (0.0, 0.0)
        states.append(step(s, v, omega, 0.1, slip=(slip[0], slip[1])))
    return states


def at_goal(s: BodyState, goal: tuple[float, float, float]) -> bool:
    yaw_error = math.remainder(goal[2] - s.theta, 2 * math.pi)
    return math.hypot(goal[0] - s.x, goal[1] - s.y) < 0.1 and abs(yaw_error) < 0.1


@pytest.mark.parametrize("noisy", [False, True])
def test_closed_loop_reaches_the_goal_and_stays(noisy: bool) -> None:
    goal = (2.0, 1.0, math.pi / 2)
    noise = NoiseSource(5, stream_id("test.slip"), (0.05, 0.02)) if noisy else None
    states = drive(BodyState(0.0, 0.0, 0.0), goal, 400, noise)
    arrival = next(k for k, s in enumerate(states) if at_goal(s, goal))
    # 2.24 m at up to 0.4 m/s is 5.6 s; turning and slowing down add a few seconds.
    assert arrival * 0.1 < 15.0
    assert all(at_goal(s, goal) for s in states[arrival:])


def test_closed_loop_turns_first_when_the_goal_is_behind() -> None:
    goal = (-1.0, 0.0, 0.0)
    states = drive(BodyState(0.0, 0.0, 0.0), goal, 300)
    assert all(math.hypot(s.x, s.y) < 1e-12 for s in states[:10])  # case A: on the spot
    assert at_goal(states[-1], goal)

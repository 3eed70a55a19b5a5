"""Unicycle kinematics: exact integration, speed and acceleration limits, angle wrapping."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from spice.sim import POLYBOT, BodyState, Limits, SimError, step, wrap_angle

DT = 0.1
finite = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)


def at_speed(v: float, omega: float, theta: float = 0.0) -> BodyState:
    return BodyState(0.0, 0.0, theta, v, omega)


def run(state: BodyState, v: float, omega: float, ticks: int) -> list[BodyState]:
    states = [state]
    for _ in range(ticks):
        states.append(step(states[-1], v, omega, DT))
    return states


def test_straight_line_covers_v_times_t_once_at_speed() -> None:
    end = run(at_speed(0.4, 0.0, theta=math.pi / 3), 0.4, 0.0, 50)[-1]
    assert math.hypot(end.x, end.y) == pytest.approx(0.4 * 5.0, abs=1e-12)
    assert math.atan2(end.y, end.x) == pytest.approx(math.pi / 3, abs=1e-12)
    assert end.theta == pytest.approx(math.pi / 3, abs=1e-15)


def test_reversing_moves_backwards() -> None:
    end = run(at_speed(-0.2, 0.0), -0.2, 0.0, 10)[-1]
    assert (end.x, end.y, end.theta) == pytest.approx((-0.2, 0.0, 0.0), abs=1e-12)


@pytest.mark.parametrize(("v", "omega"), [(0.3, 0.6), (0.4, -1.56), (-0.2, 0.5), (0.1, 0.01)])
def test_constant_velocities_follow_an_arc_of_radius_v_over_omega(v: float, omega: float) -> None:
    radius = v / omega  # signed: the centre is to the left of the heading when positive
    for s in run(at_speed(v, omega), v, omega, 200):
        assert math.hypot(s.x, s.y - radius) == pytest.approx(abs(radius), abs=1e-9)
    end = run(at_speed(v, omega), v, omega, 37)[-1]
    assert end.theta == pytest.approx(wrap_angle(omega * 3.7), abs=1e-12)


def test_arc_matches_the_textbook_formula_and_tends_to_the_straight_line() -> None:
    s = BodyState(1.0, -2.0, 0.7, 0.3, 0.9)
    end = step(s, 0.3, 0.9, DT)
    r, turned = 0.3 / 0.9, 0.9 * DT
    assert end.x == pytest.approx(1.0 + r * (math.sin(0.7 + turned) - math.sin(0.7)), abs=1e-14)
    assert end.y == pytest.approx(-2.0 - r * (math.cos(0.7 + turned) - math.cos(0.7)), abs=1e-14)
    tiny = step(BodyState(0.0, 0.0, 0.7, 0.3, 1e-9), 0.3, 1e-9, DT)
    straight = step(BodyState(0.0, 0.0, 0.7, 0.3, 0.0), 0.3, 0.0, DT)
    # They differ by the 1e-10 rad the tiny turn adds to the heading, times the 0.03 m chord.
    assert (tiny.x, tiny.y) == pytest.approx((straight.x, straight.y), abs=1e-11)


def test_acceleration_from_rest_is_limited() -> None:
    states = run(BodyState(0.0, 0.0, 0.0), 0.4, 1.56, 10)
    assert [round(s.v, 12) for s in states[:9]] == [round(0.05 * k, 12) for k in range(9)]
    assert [round(s.omega, 12) for s in states[:7]] == [0.0, 0.3, 0.6, 0.9, 1.2, 1.5, 1.56]
    assert states[-1].v == pytest.approx(0.4)
    # Distance while ramping up: sum of 0.05 k * dt over the ticks held at the new speed.
    ramp = run(BodyState(0.0, 0.0, 0.0), 0.4, 0.0, 8)[-1]
    assert ramp.x == pytest.approx(sum(0.05 * k * DT for k in range(1, 9)), abs=1e-12)


def test_commands_beyond_the_limits_are_clamped() -> None:
    s = step(at_speed(0.4, 1.56), 5.0, -math.inf, DT)
    assert s.v == 0.4
    assert s.omega == pytest.approx(1.56 - 0.3)
    assert step(at_speed(0.4, -1.56), -9.0, -9.0, 1.0).v == pytest.approx(-0.1)


def test_a_state_outside_the_limits_is_brought_back() -> None:
    s = step(at_speed(3.0, -7.0), 3.0, -7.0, DT)
    assert (s.v, s.omega) == (0.4, -1.56)


@given(
    x=finite,
    y=finite,
    theta=st.floats(-math.pi, math.pi),
    v=st.floats(-0.4, 0.4),
    omega=st.floats(-1.56, 1.56),
    v_cmd=st.floats(-1e3, 1e3),
    omega_cmd=st.floats(-1e3, 1e3),
    dt=st.floats(1e-3, 1.0),
    slip=st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2)),
)
def test_limits_are_never_exceeded(
    x: float,
    y: float,
    theta: float,
    v: float,
    omega: float,
    v_cmd: float,
    omega_cmd: float,
    dt: float,
    slip: tuple[float, float],
) -> None:
    before = BodyState(x, y, theta, v, omega)
    after = step(before, v_cmd, omega_cmd, dt, POLYBOT, slip)
    assert abs(after.v) <= POLYBOT.v_max
    assert abs(after.omega) <= POLYBOT.omega_max
    assert abs(after.v - v) <= POLYBOT.a_max * dt * (1 + 1e-12)
    assert abs(after.omega - omega) <= POLYBOT.alpha_max * dt * (1 + 1e-12)
    assert -math.pi < after.theta <= math.pi
    moved = math.hypot(after.x - x, after.y - y)
    assert moved <= abs(after.v) * (1 + abs(slip[0])) * dt + 1e-12  # rounding of x, y up to 10


def test_slip_moves_the_body_but_not_the_drive_state() -> None:
    clean = step(at_speed(0.4, 0.0), 0.4, 0.0, DT)
    slipped = step(at_speed(0.4, 0.0), 0.4, 0.0, DT, slip=(-0.1, 0.2))
    assert (slipped.v, slipped.omega) == (clean.v, clean.omega)
    assert slipped.theta == pytest.approx(0.2 * DT)
    assert math.hypot(slipped.x, slipped.y) == pytest.approx(0.9 * 0.04, rel=1e-3)


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi, math.pi),
        (-3 * math.pi, math.pi),
        (2 * math.pi + 0.5, 0.5),
        (-2 * math.pi - 0.5, -0.5),
        (100.0, math.remainder(100.0, 2 * math.pi)),
    ],
)
def test_wrap_angle_lands_in_minus_pi_exclusive_to_pi_inclusive(
    angle: float, wrapped: float
) -> None:
    assert wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)
    assert -math.pi < wrap_angle(angle) <= math.pi


def test_theta_wraps_when_turning_through_pi() -> None:
    states = run(BodyState(0.0, 0.0, 3.0, 0.0, 1.56), 0.0, 1.56, 3)
    assert states[-1].theta == pytest.approx(3.0 + 3 * 0.156 - 2 * math.pi)
    assert all(-math.pi < s.theta <= math.pi for s in states)


def test_bad_arguments_raise_sim_error() -> None:
    s = BodyState(0.0, 0.0, 0.0)
    for dt in (0.0, -0.1, math.nan):
        with pytest.raises(SimError, match="dt"):
            step(s, 0.1, 0.0, dt)
    with pytest.raises(SimError, match="command"):
        step(s, math.nan, 0.0, DT)
    with pytest.raises(SimError, match="a_max"):
        Limits(a_max=0.0)
    with pytest.raises(ValueError, match="radius"):
        Limits(radius=math.inf)


def test_states_and_limits_are_frozen_and_slotted() -> None:
    s = BodyState(1.0, 2.0, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.x = 3.0  # type: ignore[misc]
    assert not hasattr(s, "__dict__")
    assert not hasattr(POLYBOT, "__dict__")
    assert step(s, 0.4, 0.4, DT) is not s and s == BodyState(1.0, 2.0, 0.0)

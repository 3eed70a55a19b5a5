"""Diff-drive (unicycle) kinematics of a PolyBot carrier, one simulator tick at a time.

The PolyBot (report, section 4.1) is a differential-drive robot: two driven
wheels at the front, a caster at the back, so its body moves like a unicycle
with a linear velocity v along its heading and an angular velocity omega. The
speed limits are the STAP controller's bounds (report, section 4.4.5,
"Robot Controller": V_max = 0.4 m/s, omega_max = 1.56 rad/s); the radius is
the report's 0.22 m from the wheel axle to the back of the robot (sections
4.4.5 and 5.3), so (x, y) is the middle of the wheel axle and the carrier is
a disc of that radius around it.

`step` holds the velocities it settles on for the whole tick (zero-order
hold, as a motor controller receiving one velocity command per tick does) and
integrates the unicycle exactly for constant velocities: along an arc of
radius v / omega, or a straight line when omega is 0. Both are one formula,
the chord of the arc (length v dt sinc(omega dt / 2), direction theta +
omega dt / 2), which stays accurate as omega goes to 0 where the textbook
form (v / omega)(sin(theta + omega dt) - sin(theta)) cancels catastrophically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from spice.floor import CARRIER_RADIUS
from spice.sim.errors import SimError

__all__ = ["POLYBOT", "BodyState", "Limits", "step", "wrap_angle"]

_TAU = 2.0 * math.pi
# Below this half-turn per tick, sin(h)/h = 1 - h^2/6 to double precision (next term h^4/120).
_SMALL_HALF_TURN = 1e-4


@dataclass(frozen=True, slots=True)
class Limits:
    """What a PolyBot's drive can do.

    v_max and omega_max are the STAP controller's bounds (report 4.4.5). The
    report gives no acceleration limits, so these are chosen: a_max = 0.5 m/s^2
    reaches full speed in 0.8 s over 0.16 m, and alpha_max = 3.0 rad/s^2
    reaches omega_max in 0.52 s; both are in the range of small indoor
    diff-drive bases with DC motors (ROS navigation configurations use about
    0.5 to 2.5 m/s^2 and 1 to 3.2 rad/s^2), at the gentle end for linear
    acceleration because a carrier transports an unfixed product on its top
    layer (report 4.1). With the 0.1 s tick they allow 0.05 m/s and 0.3 rad/s
    of change per tick, so the STAP controller's proportional laws (gain 1 per
    second) stay stable. radius is the carrier disc (report 4.4.5, 5.3).
    """

    v_max: float = 0.4
    omega_max: float = 1.56
    a_max: float = 0.5
    alpha_max: float = 3.0
    radius: float = CARRIER_RADIUS

    def __post_init__(self) -> None:
        for name in ("v_max", "omega_max", "a_max", "alpha_max", "radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise SimError(f"Limits.{name} must be a positive finite number, not {value!r}.")


#: The PolyBot's limits (see `Limits`).
POLYBOT = Limits()


@dataclass(frozen=True, slots=True)
class BodyState:
    """A carrier's pose and the velocities its drive applies.

    World frame, metres and radians, theta in (-pi, pi] and 0 along +x; v in
    m/s along the heading (negative when reversing), omega in rad/s
    counter-clockwise. v and omega are the drive's velocities after its
    limits; actuation noise (`step`'s slip) moves the body but is not part of
    them, as wheel slip does not change what the motor controller applies.
    """

    x: float
    y: float
    theta: float
    v: float = 0.0
    omega: float = 0.0


def wrap_angle(angle: float) -> float:
    """`angle` in radians, brought into (-pi, pi]."""
    wrapped = math.remainder(angle, _TAU)  # in [-pi, pi]
    return math.pi if wrapped <= -math.pi else wrapped


def step(
    state: BodyState,
    v_cmd: float,
    omega_cmd: float,
    dt: float,
    limits: Limits = POLYBOT,
    slip: tuple[float, ...] = (0.0, 0.0),
) -> BodyState:
    """The state `dt` seconds after commanding (v_cmd, omega_cmd) in `state`.

    In order: the commands are clamped to +-v_max and +-omega_max; the drive
    moves from the current v and omega towards them by at most a_max dt and
    alpha_max dt (and is brought within the speed limits should `state` lie
    outside them); the body then moves with v (1 + slip[0]) and omega +
    slip[1], held for the tick and integrated exactly. The returned v and
    omega are the drive's, without the slip. dt must be positive, the
    commands must not be NaN.
    """
    if not dt > 0.0:
        raise SimError(f"The time step dt must be a positive number of seconds, not {dt!r}.")
    if v_cmd != v_cmd or omega_cmd != omega_cmd:  # NaN; an infinite command is only clamped
        raise SimError(f"The velocity command must be numbers, not ({v_cmd!r}, {omega_cmd!r}).")
    # Conditional expressions, not min(max(...)): this runs for every carrier and tick, and
    # the builtins' call overhead made `step` twice as slow.
    v_max, omega_max = limits.v_max, limits.omega_max
    v_target = -v_max if v_cmd < -v_max else v_max if v_cmd > v_max else v_cmd
    w_target = (
        -omega_max if omega_cmd < -omega_max else omega_max if omega_cmd > omega_max else omega_cmd
    )
    dv, dw = limits.a_max * dt, limits.alpha_max * dt
    change = v_target - state.v
    v = state.v + (-dv if change < -dv else dv if change > dv else change)
    change = w_target - state.omega
    omega = state.omega + (-dw if change < -dw else dw if change > dw else change)
    # Only a state outside the limits can end up outside them; bring it back at once.
    v = -v_max if v < -v_max else v_max if v > v_max else v
    omega = -omega_max if omega < -omega_max else omega_max if omega > omega_max else omega

    half_turn = 0.5 * (omega + slip[1]) * dt
    if abs(half_turn) < _SMALL_HALF_TURN:
        sinc = 1.0 - half_turn * half_turn / 6.0
    else:
        sinc = math.sin(half_turn) / half_turn
    chord = v * (1.0 + slip[0]) * dt * sinc
    mid = state.theta + half_turn
    return BodyState(
        state.x + chord * math.cos(mid),
        state.y + chord * math.sin(mid),
        wrap_angle(mid + half_turn),
        v,
        omega,
    )

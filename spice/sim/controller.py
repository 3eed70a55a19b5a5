"""The STAP robot controller (report, section 4.4.5, "Robot Controller").

With d_g the distance from the robot to its navigation goal and phi the
heading difference between the robot's heading and the direction towards the
goal, and thresholds d_max = 0.1 m and phi_max = 0.25 rad:

    A: d_g > d_max and |phi| > phi_max: omega = phi, V = 0 (turn towards the goal)
    B: d_g > d_max and |phi| < phi_max: omega = phi, V = d_g (drive to the goal)
    C: d_g < d_max: omega = yaw_error, V = 0 (turn to the goal's orientation)

and, "when the respective velocity is not 0", omega_min < |omega| < omega_max
with omega_min = 0.1 rad/s, omega_max = 1.56 rad/s and V_min < |V| < V_max
with V_min = 0.1 m/s, V_max = 0.4 m/s.

How this reads the report where it is silent:
- the boundaries: |phi| == phi_max is case A (the report's cases leave it
  out; turning first is the cautious choice for a controller whose point is to
  stay on its cell), and d_g == d_max is case C (at the goal, so a robot
  exactly on the threshold does not drive on);
- the strict bounds are closed: a non-zero |omega| is clamped into
  [omega_min, omega_max] and a non-zero |V| into [V_min, V_max], sign kept;
  a velocity that is exactly 0 stays 0 (the bounds apply "when not 0");
- phi and yaw_error are angles wrapped to (-pi, pi], positive
  counter-clockwise, so omega = phi turns the short way round towards the goal
  ("the shortest distance to the correct orientation"); an error of exactly pi
  turns counter-clockwise;
- a goal without an orientation (gtheta None) needs no turning in case C, so
  the robot stops there: (0, 0);
- the report has no yaw tolerance, so in case C the robot keeps correcting by
  at least omega_min until the yaw error is exactly 0; with the 0.1 s tick
  that is a dither of about omega_min * dt = 0.01 rad around the target (and
  likewise around the bearing of the goal in case B).
V is never negative: the controller only drives forwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from spice.sim.errors import SimError
from spice.sim.kinematics import wrap_angle

__all__ = ["STAP_CONTROLLER", "ControllerParams", "track"]


@dataclass(frozen=True, slots=True)
class ControllerParams:
    """Thresholds and velocity bounds of the STAP controller; defaults from report 4.4.5."""

    d_max: float = 0.1
    phi_max: float = 0.25
    omega_min: float = 0.1
    omega_max: float = 1.56
    v_min: float = 0.1
    v_max: float = 0.4

    def __post_init__(self) -> None:
        if not (self.d_max > 0 and 0 < self.phi_max <= math.pi):
            raise SimError(
                f"The controller needs d_max > 0 and 0 < phi_max <= pi, "
                f"not d_max={self.d_max!r}, phi_max={self.phi_max!r}."
            )
        for low, high in (("omega_min", "omega_max"), ("v_min", "v_max")):
            lo, hi = getattr(self, low), getattr(self, high)
            if not (0 <= lo <= hi and math.isfinite(hi)):
                raise SimError(f"The controller needs 0 <= {low} <= {high}, not {lo!r} and {hi!r}.")


#: The report's controller (section 4.4.5).
STAP_CONTROLLER = ControllerParams()


def _bound(value: float, low: float, high: float) -> float:
    """`value` with its magnitude clamped into [low, high] unless it is 0; sign kept."""
    if value == 0.0:
        return 0.0
    return math.copysign(min(max(abs(value), low), high), value)


def track(
    x: float,
    y: float,
    theta: float,
    gx: float,
    gy: float,
    gtheta: float | None,
    params: ControllerParams = STAP_CONTROLLER,
) -> tuple[float, float]:
    """The (V, omega) command of the STAP controller for a robot at (x, y, theta).

    The goal is (gx, gy) with orientation gtheta, or None when any
    orientation will do. Cases A, B and C and the bounds as in the module
    docstring.
    """
    dx, dy = gx - x, gy - y
    d_g = math.hypot(dx, dy)
    if d_g <= params.d_max:  # C: at the goal, turn to its orientation
        if gtheta is None:
            return 0.0, 0.0
        return 0.0, _bound(wrap_angle(gtheta - theta), params.omega_min, params.omega_max)
    phi = wrap_angle(math.atan2(dy, dx) - theta)
    omega = _bound(phi, params.omega_min, params.omega_max)
    if abs(phi) >= params.phi_max:  # A: not aligned, turn on the spot
        return 0.0, omega
    return _bound(d_g, params.v_min, params.v_max), omega  # B: aligned, drive

"""What each carrier's drive does in a period: its controller's command, turned into motion.

A carrier on a stepped plan (STAP) is steered onto its cell by the tracking
controller (`spice.sim.controller.track`); one on a path (FPSP, straight
lines) follows it (`spice.sim.follow`, DWB-like), slowing near a gantry as DWB
slowed near high cost (`spice.profiles.Follower`) and stopping for the
carriers ahead. Both controllers see the pose the localisation reports (the
true pose, the run's drift and jumps, and a period's white noise); the drive
then moves the true body with the robot's own speed and turn gains (the lab
profile's spread between robots) and the period's actuation slip.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from spice.fleets.obstacles import Obstacles
from spice.profiles import Follower, Localisation, Spread
from spice.sim.controller import track
from spice.sim.follow import FOLLOWER, FollowParams, blocked_ahead, follow
from spice.sim.kinematics import BodyState, Limits, step
from spice.sim.localisation import Localiser
from spice.sim.noise import NoiseSource, stream_id

__all__ = ["GRID_FROM", "SLIP_SIGMA", "Drives", "Motion", "Nearby", "motions"]

#: Fleets larger than this find the carriers near each through a grid; a lab's few are
#: quicker looked at all together (the same answers either way).
GRID_FROM = 16

#: Actuation slip per tick: relative error of v, additive error of omega (rad/s).
SLIP_SIGMA = (0.02, 0.01)
#: The bounds of a robot's speed and turn gains, however far the spread's draw goes.
_GAIN_BOUNDS = (0.5, 1.5)


class Drives:
    """The drives of a run's carriers: their controllers, gains and noise."""

    def __init__(
        self,
        carriers: Sequence[str],
        *,
        seed: int,
        dt: float,
        limits: Limits,
        localisation: Localisation,
        localiser: Localiser | None,
        follower: Follower,
        spread: Spread,
        obstacles: Obstacles,
    ) -> None:
        self.dt, self.limits, self.obstacles = dt, limits, obstacles
        self.localiser = localiser
        sigma = (localisation.noise_m, localisation.noise_m, localisation.noise_rad)
        self._loc = {
            c: NoiseSource(seed, (stream_id("sim.localisation"), i), sigma)
            for i, c in enumerate(carriers)
        }
        self._slip = {
            c: NoiseSource(seed, (stream_id("sim.slip"), i), SLIP_SIGMA)
            for i, c in enumerate(carriers)
        }
        self.follow = (
            FOLLOWER
            if follower.lookahead_m == FOLLOWER.lookahead
            else FollowParams(lookahead=follower.lookahead_m)
        )
        self.slow_within = follower.slow_within_m
        self.slow_factor = follower.slow_factor
        self.gains = _gains(seed, carriers, spread)
        """Per carrier: (speed gain, turn gain), drawn once per run (1, 1 without a spread)."""

    def forget(self) -> None:
        """Drop the noise blocks drawn so far (each is drawn again as it was)."""
        for source in (*self._loc.values(), *self._slip.values()):
            source.forget()
        if self.localiser is not None:
            self.localiser.forget()

    def move(
        self,
        cid: str,
        body: BodyState,
        tick: int,
        t_ns: int,
        target: tuple[float, float, float | None] | None,
        path: tuple[tuple[float, float], ...] | None,
        progress: int,
        goal_theta: float | None,
        others: Nearby | None,
        inside: str | None,
    ) -> BodyState:
        """Where the carrier's drive takes it this period, before contacts.

        `target` is where the tracking controller steers (None: stand still);
        `path` the path to follow instead, from point `progress`, to end facing
        `goal_theta` (None: any way); `others` are every carrier's `motions`.
        """
        v_cmd = omega_cmd = 0.0
        if target is not None:
            nx, ny, nt = self._loc[cid].draw(tick)
            x, y, theta = body.x + nx, body.y + ny, body.theta + nt
            if self.localiser is not None:
                x, y = self.localiser.seen(cid, x, y, t_ns)
            v_cmd, omega_cmd = self.command(
                cid, x, y, theta, target, path, progress, goal_theta, others, inside
            )
        sv, sw = self._slip[cid].draw(tick)
        gv, gw = self.gains.get(cid, (1.0, 1.0))
        if gv != 1.0 or gw != 1.0:
            v_cmd, omega_cmd = v_cmd * gv, omega_cmd * gw
        return step(body, v_cmd, omega_cmd, self.dt, self.limits, (sv, sw))

    def command(
        self,
        cid: str,
        x: float,
        y: float,
        theta: float,
        target: tuple[float, float, float | None],
        path: tuple[tuple[float, float], ...] | None,
        progress: int,
        goal_theta: float | None,
        others: Nearby | None,
        inside: str | None,
    ) -> tuple[float, float]:
        """The controller's (v, omega) for a carrier seen at (x, y, theta): the follower's
        along `path` (see `move`), else the tracking controller's towards `target`. A
        real robot is sent this (`spice.robots.plant`); the simulator moves by it."""
        if path is not None:
            v_cmd, omega_cmd = self._follow(cid, x, y, theta, path, progress, goal_theta, others)
            if self.slow_within and self._near_gantry(x, y, inside):
                v_cmd *= self.slow_factor
            return v_cmd, omega_cmd
        return track(x, y, theta, target[0], target[1], target[2])

    def _follow(
        self,
        cid: str,
        x: float,
        y: float,
        theta: float,
        path: tuple[tuple[float, float], ...],
        progress: int,
        goal_theta: float | None,
        others: Nearby | None,
    ) -> tuple[float, float]:
        near = [] if others is None else others.around(cid, x, y)
        v, omega, _ = follow(x, y, theta, path, progress, goal_theta, self.follow)
        if blocked_ahead(x, y, theta, v, omega, near, self.follow):
            v = 0.0  # stop; turning on the spot towards the path cannot touch anyone
        return v, omega

    def _near_gantry(self, x: float, y: float, inside: str | None) -> bool:
        """Whether the carrier is within `slow_within` of a gantry, its own included."""
        obstacles, margin = self.obstacles, self.slow_within
        return (
            obstacles.gantry(x, y, inside, margin) is not None
            or obstacles.gantry(x, y, inside, margin, own=True) is not None
        )


Motion = tuple[str, float, float, float, float]
"""A carrier's id, position and velocity (x, y, vx, vy): what a follower sees of it."""


class Nearby:
    """The carriers' motions on a grid, to hand each follower the others it could meet.

    `blocked_ahead` looks at another carrier only within (its own speed plus the
    other's) x horizon + stop distance; the cells are that wide at the fastest
    follower and the fastest carrier this period, so the others of a carrier's own
    and the eight cells round it hold every one it would look at (its answer does
    not depend on the others' order; they come in id order all the same).
    """

    def __init__(self, moving: Sequence[Motion], params: FollowParams) -> None:
        self.moving = moving
        self.cells: dict[tuple[int, int], list[int]] | None = None
        """None for a fleet of `GRID_FROM` or fewer: every carrier is handed over."""
        fastest = max((math.hypot(vx, vy) for _, _, _, vx, vy in moving), default=0.0)
        self.cell = (params.v_max + fastest) * params.horizon + params.stop_distance + 1e-6
        if len(moving) > GRID_FROM:
            self.cells = {}
            for k, (_, x, y, _, _) in enumerate(moving):
                key = (math.floor(x / self.cell), math.floor(y / self.cell))
                self.cells.setdefault(key, []).append(k)

    def around(self, cid: str, x: float, y: float) -> list[tuple[float, float, float, float]]:
        """(x, y, vx, vy) of every carrier but `cid` in the cells round (x, y), by id."""
        if self.cells is None:
            return [(ox, oy, vx, vy) for c, ox, oy, vx, vy in self.moving if c != cid]
        cx, cy = math.floor(x / self.cell), math.floor(y / self.cell)
        found = sorted(
            k
            for gx in (cx - 1, cx, cx + 1)
            for gy in (cy - 1, cy, cy + 1)
            for k in self.cells.get((gx, gy), ())
        )
        moving = self.moving
        return [moving[k][1:] for k in found if moving[k][0] != cid]


def motions(bodies: Mapping[str, BodyState]) -> list[Motion]:
    """Every carrier's `Motion`, by id: worked out once a period for all the followers."""
    return [
        (c, b.x, b.y, b.v * math.cos(b.theta), b.v * math.sin(b.theta))
        for c, b in sorted(bodies.items())
    ]


def _gains(seed: int, carriers: Sequence[str], spread: Spread) -> dict[str, tuple[float, float]]:
    if not (spread.speed_sd or spread.turn_sd):
        return {}
    low, high = _GAIN_BOUNDS
    source = NoiseSource(seed, stream_id("sim.spread"), (spread.speed_sd, spread.turn_sd))
    out = {}
    for i, c in enumerate(carriers):
        dv, dw = source.draw(i)
        out[c] = (min(max(1.0 + dv, low), high), min(max(1.0 + dw, low), high))
    return out

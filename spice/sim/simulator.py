"""The diff-drive simulator as a component: controllers, kinematics, noise, contacts.

Every control period each carrier's controller steers it towards its target
(the cell of the current STAP step, or its goal once the plan is done) from
its *localised* pose (the true pose plus localisation noise), the drive moves
it with actuation slip, and a move into a wall or into another carrier is
refused as `spice.sim.contacts.resolve` says. The resulting true poses are
the simulator's decisions, logged at the control rate (10 Hz, like the real
`/tf`), and every new contact is an event.

All noise is drawn by (seed, carrier index, tick) from counter-based streams
(`spice.sim.noise`), and every piece of state is set from the events
(`Pose`, `PlanEmitted`, `StepAdvanced`, `GoalSet`), so a run folded up to any
time continues exactly as the original did.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spice.events import (
    CarrierJoined,
    Contact,
    Event,
    FaultInjected,
    GoalReached,
    GoalSet,
    PlanEmitted,
    Pose,
    StepAdvanced,
)
from spice.runtime.component import Component, Emitted, applies
from spice.sim.contacts import (
    can_escape,
    carrier_pairs_in_contact,
    relative_speed,
    resolve,
)
from spice.sim.controller import track
from spice.sim.kinematics import POLYBOT, BodyState, Limits, step
from spice.sim.noise import NoiseSource, stream_id
from spice.sim.world import StaticWorld

__all__ = ["LOCALISATION_SIGMA", "SLIP_SIGMA", "Simulator", "World"]

#: Localisation error of the pose the controller sees: x, y in m, theta in rad.
#: AMCL on a good lab map is typically within a few centimetres.
LOCALISATION_SIGMA = (0.02, 0.02, 0.01)
#: Actuation slip per tick: relative error of v, additive error of omega (rad/s).
SLIP_SIGMA = (0.02, 0.01)
#: A carrier closer than this to a wall or another carrier (beyond touching) touches it.
_WALL_MARGIN = 0.01
_TOUCH_MARGIN = 0.01


@dataclass(frozen=True)
class World:
    """The static world the carriers move in: walls of the fine map."""

    blocked: npt.NDArray[np.bool_]
    resolution: float
    origin: tuple[float, float]


class Simulator(Component):
    """Simulate the carriers' bodies; source id `sim`."""

    name = "sim"

    def __init__(
        self,
        world: World,
        carriers: Sequence[str],
        *,
        seed: int,
        period_ns: int,
        limits: Limits = POLYBOT,
    ) -> None:
        self.world = world
        self.limits = limits
        # Precomputed disc-versus-walls tables: the check runs twice per carrier and tick.
        self._walls = StaticWorld(world.blocked, world.resolution, world.origin, limits.radius)
        self._near = StaticWorld(
            world.blocked, world.resolution, world.origin, limits.radius + _WALL_MARGIN
        )
        self.dt = period_ns / 1e9
        self.period_ns = period_ns
        self.index = {c: i for i, c in enumerate(carriers)}
        self._loc = {
            c: NoiseSource(seed, (stream_id("sim.localisation"), i), LOCALISATION_SIGMA)
            for c, i in self.index.items()
        }
        self._slip = {
            c: NoiseSource(seed, (stream_id("sim.slip"), i), SLIP_SIGMA)
            for c, i in self.index.items()
        }
        self.bodies: dict[str, BodyState] = {}
        self.paths: dict[str, tuple[int, tuple[tuple[float, float], ...]]] = {}
        self.goal_theta: dict[str, float | None] = {}
        self.step = 0
        self.offline: set[str] = set()

    # -- folding -------------------------------------------------------------

    @applies(CarrierJoined)
    def _joined(self, event: Event) -> None:
        assert isinstance(event, CarrierJoined)
        self.bodies[event.carrier] = BodyState(event.x, event.y, event.theta)

    @applies(Pose)
    def _pose(self, event: Event) -> None:
        assert isinstance(event, Pose)
        self.bodies[event.carrier] = BodyState(event.x, event.y, event.theta, event.v, event.omega)

    @applies(PlanEmitted)
    def _plan(self, event: Event) -> None:
        assert isinstance(event, PlanEmitted)
        points = tuple((w.x, w.y) for w in event.waypoints)
        self.paths[event.carrier] = (event.start_step, points)

    @applies(StepAdvanced)
    def _step(self, event: Event) -> None:
        assert isinstance(event, StepAdvanced)
        self.step = event.step

    @applies(GoalSet)
    def _goal(self, event: Event) -> None:
        assert isinstance(event, GoalSet)
        self.goal_theta[event.carrier] = None if event.purpose == "park" else event.theta

    @applies(GoalReached)
    def _reached(self, event: Event) -> None:
        assert isinstance(event, GoalReached)
        start, points = self.paths.pop(event.carrier, (0, ()))
        if points:  # hold the goal: keep steering onto it and its heading
            self.paths[event.carrier] = (start, points[-1:])

    @applies(FaultInjected)
    def _fault(self, event: Event) -> None:
        assert isinstance(event, FaultInjected)
        if event.kind == "disconnect":
            self.offline.add(event.target)
        elif event.kind == "reconnect":
            self.offline.discard(event.target)

    # -- deciding ------------------------------------------------------------

    def tick(self, t_ns: int) -> Emitted:
        """Move every carrier one control period; its new pose and any new contacts."""
        if not self.bodies:
            return ()
        tick = t_ns // self.period_ns
        ids = sorted(self.bodies)
        before = [self.bodies[c] for c in ids]
        proposed = [self._drive(c, b, tick) for c, b in zip(ids, before, strict=True)]
        start_xy = [(b.x, b.y) for b in before]
        out: list[Event] = []
        moved: list[BodyState] = []
        radius = self.limits.radius
        for k, cid in enumerate(ids):
            others = start_xy[:k] + start_xy[k + 1 :]
            slid = self._along_walls(before[k], _slide(before[k], proposed[k], others, radius))
            wall = self._hits_wall(slid)
            outcome = resolve(before[k], slid, others, radius, wall)
            moved.append(outcome.state)
            if wall and not self._near_wall(before[k]):
                out.append(self._wall_contact(t_ns, cid, before[k]))
        out.extend(self._carrier_contacts(t_ns, ids, before, proposed, moved))
        poses = [
            Pose(
                t_ns=t_ns,
                source=self.name,
                carrier=cid,
                x=b.x,
                y=b.y,
                theta=b.theta,
                v=b.v,
                omega=b.omega,
            )
            for cid, b in zip(ids, moved, strict=True)
        ]
        return [*poses, *out]

    def _drive(self, cid: str, body: BodyState, tick: int) -> BodyState:
        """Where the carrier's drive would take it this period, before contacts."""
        v_cmd = omega_cmd = 0.0
        target = None if cid in self.offline else self._target(cid)
        if target is not None:
            gx, gy, gtheta = target
            nx, ny, nt = self._loc[cid].draw(tick)
            v_cmd, omega_cmd = track(body.x + nx, body.y + ny, body.theta + nt, gx, gy, gtheta)
        sv, sw = self._slip[cid].draw(tick)
        return step(body, v_cmd, omega_cmd, self.dt, self.limits, (sv, sw))

    def _target(self, cid: str) -> tuple[float, float, float | None] | None:
        path = self.paths.get(cid)
        if path is None:
            return None
        start, points = path
        i = self.step - start
        if i >= len(points) - 1:
            x, y = points[-1]
            return x, y, self.goal_theta.get(cid)
        x, y = points[max(i, 0)]
        return x, y, None

    def _along_walls(self, prev: BodyState, proposed: BodyState) -> BodyState:
        """A move into a wall keeps its part along the wall (x or y alone), if that is free.

        The maps are ragged: a carrier off its cell centre scrapes a wall and
        slides along it, as a real one would, instead of sticking to it.
        """
        if not self._hits_wall(proposed):
            return proposed
        dx, dy = proposed.x - prev.x, proposed.y - prev.y
        tries = ((dx, 0.0), (0.0, dy)) if abs(dx) >= abs(dy) else ((0.0, dy), (dx, 0.0))
        for mx, my in tries:
            if (mx or my) and not self._walls.hits(prev.x + mx, prev.y + my):
                return BodyState(
                    prev.x + mx, prev.y + my, proposed.theta, proposed.v, proposed.omega
                )
        return proposed

    def _hits_wall(self, body: BodyState) -> bool:
        return self._walls.hits(body.x, body.y)

    def _near_wall(self, body: BodyState) -> bool:
        return self._near.hits(body.x, body.y)

    def _wall_contact(self, t_ns: int, cid: str, body: BodyState) -> Contact:
        return Contact(
            t_ns=t_ns,
            source=self.name,
            a=cid,
            b="wall",
            relative_speed=abs(body.v),
            a_can_escape=True,
            b_can_escape=False,
        )

    def _carrier_contacts(
        self,
        t_ns: int,
        ids: list[str],
        before: list[BodyState],
        proposed: list[BodyState],
        moved: list[BodyState],
    ) -> list[Event]:
        """A Contact for each pair touching after this period that did not before it."""
        radius = self.limits.radius
        # Sliding keeps touching carriers at the contact distance, so touching
        # is "within a centimetre of it".
        reach = radius + _TOUCH_MARGIN / 2
        now = carrier_pairs_in_contact([b.x for b in moved], [b.y for b in moved], reach)
        if not now:
            return []
        was = set(carrier_pairs_in_contact([b.x for b in before], [b.y for b in before], reach))
        out: list[Event] = []
        for i, j in now:
            if (i, j) in was:
                continue
            a, b = moved[i], moved[j]
            out.append(
                Contact(
                    t_ns=t_ns,
                    source=self.name,
                    a=ids[i],
                    b=ids[j],
                    relative_speed=max(relative_speed(before[i], before[j]), 0.0),
                    a_can_escape=can_escape(proposed[i], (b.x, b.y), reach),
                    b_can_escape=can_escape(proposed[j], (a.x, a.y), reach),
                )
            )
        return out


def _slide(
    prev: BodyState, proposed: BodyState, others: list[tuple[float, float]], radius: float
) -> BodyState:
    """The move with its component towards each carrier it would touch taken out.

    Two carriers that scrape slide along each other and go on (the report's
    "small collision"); a move straight at another carrier has nothing left
    and stalls in `resolve` (a "fatal collision": facing each other, both
    driving forwards).
    """
    mx, my = proposed.x - prev.x, proposed.y - prev.y
    limit = 4.0 * radius * radius
    touched = False
    for ox, oy in others:
        dx, dy = ox - prev.x, oy - prev.y
        if (proposed.x - ox) ** 2 + (proposed.y - oy) ** 2 >= limit:
            continue
        norm = math.hypot(dx, dy)
        if norm == 0.0:
            continue
        ux, uy = dx / norm, dy / norm
        towards = mx * ux + my * uy
        if towards > 0.0:
            mx, my = mx - towards * ux, my - towards * uy
            touched = True
    if not touched:
        return proposed
    return BodyState(prev.x + mx, prev.y + my, proposed.theta, proposed.v, proposed.omega)

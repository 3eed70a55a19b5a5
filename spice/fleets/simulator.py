"""The diff-drive simulator as a component: controllers, kinematics, noise, contacts.

Every control period each carrier's controller steers it towards its target
(the cell of the current STAP step, or its goal once the plan is done) from
its *localised* pose (the true pose plus localisation noise), the drive moves
it with actuation slip, and a move into a wall or into another carrier is
refused as `spice.sim.contacts.resolve` says. The resulting true poses are
the simulator's decisions, logged at the control rate (10 Hz, like the real
`/tf`), and every new contact with a wall or another carrier is an event.
Workstation gantries stop every carrier but the one they called in; they
make no contact events, since the report's workstations were virtual.

All noise is drawn by (seed, carrier index, tick) from counter-based streams
(`spice.sim.noise`), and every piece of state is set from the events
(`Pose`, `PlanEmitted`, `StepAdvanced`, `GoalSet`), so a run folded up to any
time continues exactly as the original did.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spice.events import (
    CarrierArrived,
    CarrierCalled,
    CarrierJoined,
    Contact,
    Event,
    FaultInjected,
    GoalReached,
    GoalSet,
    PlanEmitted,
    PlanFailed,
    Pose,
    StateChanged,
    StepAdvanced,
)
from spice.fleets.contact_events import new_contacts
from spice.floor.discs import disc_hits_polygon
from spice.kernel.component import Emitted, applies
from spice.kernel.roles import Plant
from spice.kernel.strategies import PlanKind
from spice.sim.contacts import resolve, slide
from spice.sim.controller import track
from spice.sim.follow import FOLLOWER, blocked_ahead, follow
from spice.sim.kinematics import POLYBOT, BodyState, Limits, step
from spice.sim.noise import NoiseSource, stream_id
from spice.sim.world import StaticWorld

__all__ = ["LOCALISATION_SIGMA", "SLIP_SIGMA", "Simulator", "World"]

#: Localisation error of the pose the controller sees: x, y in m, theta in rad.
#: AMCL on a good lab map is typically within a few centimetres.
LOCALISATION_SIGMA = (0.02, 0.02, 0.01)
#: Actuation slip per tick: relative error of v, additive error of omega (rad/s).
SLIP_SIGMA = (0.02, 0.01)
#: A contact ends when the carrier is this far clear of the wall or other carrier.
_WALL_MARGIN = 0.01


@dataclass(frozen=True)
class World:
    """The static world the carriers move in: walls of the fine map and workstation gantries.

    A gantry's 1 m footprint is solid to every carrier but the one it called
    in, from the call until that carrier is clear of it after its exit.
    """

    blocked: npt.NDArray[np.bool_]
    resolution: float
    origin: tuple[float, float]
    footprints: tuple[tuple[str, npt.NDArray[np.float64]], ...] = ()
    """(workstation id, 4 x 2 corners), sorted by id."""


class Simulator(Plant):
    """Simulate the carriers' bodies; source id `sim`."""

    name = "sim"

    def __init__(
        self,
        world: World,
        carriers: Sequence[str],
        *,
        seed: int,
        period_ns: int,
        plan_kinds: Mapping[str, PlanKind],
        limits: Limits = POLYBOT,
    ) -> None:
        """`plan_kinds` says how each planner's plans are driven: `steps`, cell by cell with
        the tracking controller; `path` (and any planner not named), followed."""
        self.world = world
        self.plan_kinds = dict(plan_kinds)
        self.limits = limits
        self.dt = period_ns / 1e9
        # Precomputed disc-versus-walls tables: the check runs twice per carrier and tick.
        self._walls = StaticWorld(world.blocked, world.resolution, world.origin, limits.radius)
        self._near = StaticWorld(
            world.blocked, world.resolution, world.origin, limits.radius + self._clearance()
        )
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
        self.following: dict[str, bool] = {}
        self.progress: dict[str, int] = {}
        """Index of the path point a path-following carrier has reached (from its poses)."""
        self.step = 0
        self.offline: set[str] = set()
        self.inside: dict[str, str] = {}
        """Carrier -> the workstation whose gantry it may be in (called in, not yet clear)."""
        self._leaving: set[str] = set()
        self.touching: set[tuple[str, str]] = set()
        """Contacts in progress, (carrier, other carrier or `wall` or workstation), from the log."""
        self._gantries = [
            (ws, float(c[:, 0].mean()), float(c[:, 1].mean()), c.tolist())
            for ws, c in world.footprints
        ]

    def forget(self) -> None:
        """Drop the noise blocks drawn so far (each is drawn again as it was)."""
        for source in (*self._loc.values(), *self._slip.values()):
            source.forget()

    # -- folding -------------------------------------------------------------

    @applies
    def _joined(self, event: CarrierJoined) -> None:
        self.bodies[event.carrier] = BodyState(event.x, event.y, event.theta)

    @applies
    def _pose(self, event: Pose) -> None:
        cid = event.carrier
        self.bodies[cid] = BodyState(event.x, event.y, event.theta, event.v, event.omega)
        if cid in self._leaving and self._gantry_hit(cid, event.x, event.y, 0.0, own=True) is None:
            self._leaving.discard(cid)
            del self.inside[cid]
        if self.touching:
            self._separate(cid)
        if self.following.get(cid):
            self.progress[cid] = self._progress(cid, event.x, event.y)

    def _progress(self, cid: str, x: float, y: float) -> int:
        """The follower's progress after a pose: past every point within the look-ahead."""
        points = self.paths[cid][1]
        i, last, reach = self.progress.get(cid, 0), len(points) - 1, FOLLOWER.lookahead
        while i < last and math.hypot(points[i][0] - x, points[i][1] - y) < reach:
            i += 1
        return i

    @applies
    def _touch(self, event: Contact) -> None:
        self.touching.add((event.a, event.b))

    def _clearance(self) -> float:
        return self.limits.v_max * self.dt + _WALL_MARGIN

    def _separate(self, cid: str) -> None:
        """Forget the contacts of a carrier that has moved clear of them.

        Clear means by more than one drive step at full speed: a carrier held
        back short of a wall or another carrier is still in contact with it.
        """
        margin = self._clearance()
        limit = (2 * self.limits.radius + margin) ** 2
        for a, b in sorted(self.touching):
            if cid not in (a, b):
                continue
            body = self.bodies[a]
            if b in self.bodies:
                other = self.bodies[b]
                clear = (body.x - other.x) ** 2 + (body.y - other.y) ** 2 >= limit
            else:
                clear = self._static_hit(a, body.x, body.y, margin) != b
            if clear:
                self.touching.discard((a, b))

    @applies
    def _called(self, event: CarrierCalled) -> None:
        self.inside[event.carrier] = event.workstation
        self._leaving.discard(event.carrier)

    @applies
    def _leave(self, event: CarrierArrived | StateChanged) -> None:
        # Out of the gantry once clear of it: after its exit, or when it erred inside.
        if isinstance(event, CarrierArrived) and event.at == "exit":
            self._leaving.add(event.carrier)
        elif (
            isinstance(event, StateChanged) and event.new == "ERROR" and event.source in self.inside
        ):
            self._leaving.add(event.source)

    @applies
    def _plan(self, event: PlanEmitted) -> None:
        points = tuple((w.x, w.y) for w in event.waypoints)
        self.paths[event.carrier] = (event.start_step, points)
        # Stepped plans (STAP) are tracked cell by cell; any other planner's are followed.
        self.following[event.carrier] = self._follows(event.planner)
        self.progress[event.carrier] = 0

    @applies
    def _wait(self, event: PlanFailed) -> None:
        # The wait condition (report 4.4.4): a spatial planner's "wait" (or "no
        # path") withdraws the carrier's plan, and the robot waits in place until
        # a new plan comes. Following the old path instead drove waiting carriers
        # into the very carrier that blocked it (71 s of such driving in a 5-carrier
        # FPSP run; see bench/RESULTS.md). STAP's failures come between plans.
        if self._follows(event.planner) and self.following.get(event.carrier):
            self.paths.pop(event.carrier, None)
            self.following[event.carrier] = False

    def _follows(self, planner: str) -> bool:
        return self.plan_kinds.get(planner, "path") == "path"

    @applies
    def _step(self, event: StepAdvanced) -> None:
        self.step = event.step

    @applies
    def _goal(self, event: GoalSet) -> None:
        self.goal_theta[event.carrier] = None if event.purpose == "park" else event.theta

    @applies
    def _reached(self, event: GoalReached) -> None:
        start, points = self.paths.pop(event.carrier, (0, ()))
        if points:  # hold the goal: keep steering onto it and its heading
            self.paths[event.carrier] = (start, points[-1:])
            self.progress[event.carrier] = 0

    @applies
    def _fault(self, event: FaultInjected) -> None:
        if event.kind == "disconnect":
            self.offline.add(event.target)
        elif event.kind == "reconnect":
            self.offline.discard(event.target)

    def pose_of(self, carrier: str) -> tuple[float, float, float] | None:
        """The carrier's true pose."""
        body = self.bodies.get(carrier)
        return None if body is None else (body.x, body.y, body.theta)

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
            slid = slide(before[k], proposed[k], others, radius)
            # A contact with the static world is the drive pushing into it, even
            # where the carrier then slides along it.
            hit = self._static_hit(cid, slid.x, slid.y)
            if hit is not None:
                slid = self._along_walls(cid, before[k], slid)
                # Gantries stop carriers but were virtual in the report's tests:
                # only walls (and carriers) make contacts.
                if hit == "wall" and (cid, hit) not in self.touching:
                    out.append(self._static_contact(t_ns, cid, hit, before[k]))
            blocked = hit is not None and self._static_hit(cid, slid.x, slid.y) is not None
            moved.append(resolve(before[k], slid, others, radius, blocked).state)
        out.extend(
            new_contacts(
                t_ns, ids, before, proposed, moved, self.touching, self.limits.radius, self.name
            )
        )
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
        if target is not None and self.following.get(cid):
            nx, ny, nt = self._loc[cid].draw(tick)
            x, y, theta = body.x + nx, body.y + ny, body.theta + nt
            others = [
                (b.x, b.y, b.v * math.cos(b.theta), b.v * math.sin(b.theta))
                for c, b in sorted(self.bodies.items())
                if c != cid
            ]
            path = self.paths[cid][1]
            goal = self.goal_theta.get(cid)
            v_cmd, omega_cmd, _ = follow(x, y, theta, path, self.progress.get(cid, 0), goal)
            if blocked_ahead(x, y, theta, v_cmd, omega_cmd, others):
                v_cmd = 0.0  # stop; turning on the spot towards the path cannot touch anyone
        elif target is not None:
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

    def _along_walls(self, cid: str, prev: BodyState, proposed: BodyState) -> BodyState:
        """A move into a wall keeps its part along the wall (x or y alone), if that is free.

        The maps are ragged: a carrier off its cell centre scrapes a wall and
        slides along it, as a real one would, instead of sticking to it.
        """
        if self._static_hit(cid, proposed.x, proposed.y) is None:
            return proposed
        dx, dy = proposed.x - prev.x, proposed.y - prev.y
        tries = ((dx, 0.0), (0.0, dy)) if abs(dx) >= abs(dy) else ((0.0, dy), (dx, 0.0))
        for mx, my in tries:
            if (mx or my) and self._static_hit(cid, prev.x + mx, prev.y + my) is None:
                return BodyState(
                    prev.x + mx, prev.y + my, proposed.theta, proposed.v, proposed.omega
                )
        return proposed

    def _static_hit(self, cid: str, x: float, y: float, margin: float = 0.0) -> str | None:
        """`wall`, a workstation id whose gantry is solid to this carrier, or None."""
        if (self._near if margin else self._walls).hits(x, y):
            return "wall"
        return self._gantry_hit(cid, x, y, margin)

    def _gantry_hit(
        self, cid: str, x: float, y: float, margin: float, own: bool = False
    ) -> str | None:
        """The gantry a disc at (x, y) touches: others' only, or only its own with `own`."""
        r = self.limits.radius + margin
        reach = (0.5 * math.sqrt(2.0) + r) ** 2  # a gantry's corner radius plus the disc
        mine = self.inside.get(cid)
        for ws, cx, cy, corners in self._gantries:
            if (ws == mine) != own or (x - cx) ** 2 + (y - cy) ** 2 > reach:
                continue
            if disc_hits_polygon(x, y, r, corners):
                return ws
        return None

    def _static_contact(self, t_ns: int, cid: str, what: str, body: BodyState) -> Contact:
        return Contact(
            t_ns=t_ns,
            source=self.name,
            a=cid,
            b=what,
            relative_speed=abs(body.v),
            a_can_escape=True,
            b_can_escape=False,
        )

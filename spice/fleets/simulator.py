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

import dataclasses
import math
from collections.abc import Mapping, Sequence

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
from spice.fleets.drive import GRID_FROM, SLIP_SIGMA, Drives, Nearby, motions
from spice.fleets.obstacles import Obstacles, World
from spice.kernel.component import Emitted, applies
from spice.kernel.roles import Plant
from spice.kernel.strategies import PlanKind
from spice.profiles import Profile
from spice.sim.contacts import neighbours, resolve, slide
from spice.sim.kinematics import POLYBOT, BodyState, Limits
from spice.sim.localisation import Localiser

__all__ = ["LOCALISATION_SIGMA", "SLIP_SIGMA", "Simulator", "World"]

#: Localisation error of the pose the controller sees: x, y in m, theta in rad (the ideal
#: profile's white noise, `spice.profiles.Localisation`). AMCL on a good lab map is
#: typically within a few centimetres.
LOCALISATION_SIGMA = (0.02, 0.02, 0.01)
#: A contact ends when the carrier is this far clear of the wall or other carrier.
_WALL_MARGIN = 0.01
#: Slack on the reach of the neighbour search, far above float rounding (m).
_REACH_MARGIN = 1e-6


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
        profile: Profile | None = None,
        localiser: Localiser | None = None,
    ) -> None:
        """`plan_kinds` says how each planner's plans are driven: `steps`, cell by cell with
        the tracking controller; `path` (and any planner not named), followed. `profile`
        sets the localisation's white noise, the follower, the body and the robots'
        spread (`spice.profiles`, ideal by default); `localiser`, the drift and jumps the
        controllers see (shared with the control system's components)."""
        profile = profile or Profile()
        self.world = world
        self.plan_kinds = dict(plan_kinds)
        self.limits = dataclasses.replace(limits, radius=profile.body.radius_m)
        self.offset = profile.body.offset_m
        """How far behind the wheel axle (the pose) the body's centre is."""
        self.dt = period_ns / 1e9
        self.obstacles = Obstacles(world, self.limits.radius, self._clearance())
        self.period_ns = period_ns
        self.index = {c: i for i, c in enumerate(carriers)}
        self.drives = Drives(
            carriers,
            seed=seed,
            dt=self.dt,
            limits=self.limits,
            localisation=profile.localisation,
            localiser=localiser,
            follower=profile.follower,
            spread=profile.spread,
            obstacles=self.obstacles,
        )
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

    def forget(self) -> None:
        """Drop the noise blocks drawn so far (each is drawn again as it was)."""
        self.drives.forget()

    # -- folding -------------------------------------------------------------

    @applies
    def _joined(self, event: CarrierJoined) -> None:
        self.bodies[event.carrier] = BodyState(event.x, event.y, event.theta)

    @applies
    def _pose(self, event: Pose) -> None:
        cid = event.carrier
        body = self.bodies[cid] = BodyState(event.x, event.y, event.theta, event.v, event.omega)
        if cid in self._leaving and self._clear_of_own_gantry(cid, body):
            self._leaving.discard(cid)
            del self.inside[cid]
        if self.touching:
            self._separate(cid)
        if self.following.get(cid):
            self.progress[cid] = self._progress(cid, event.x, event.y)

    def _progress(self, cid: str, x: float, y: float) -> int:
        """The follower's progress after a pose: past every point within the look-ahead."""
        points = self.paths[cid][1]
        i, last, reach = self.progress.get(cid, 0), len(points) - 1, self.drives.follow.lookahead
        while i < last and math.hypot(points[i][0] - x, points[i][1] - y) < reach:
            i += 1
        return i

    @applies
    def _touch(self, event: Contact) -> None:
        self.touching.add((event.a, event.b))

    def _clearance(self) -> float:
        return self.limits.v_max * self.dt + _WALL_MARGIN

    def _clear_of_own_gantry(self, cid: str, body: BodyState) -> bool:
        bx, by = self._centre(body)
        return self.obstacles.gantry(bx, by, self.inside.get(cid), 0.0, own=True) is None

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
            ax, ay = self._centre(self.bodies[a])
            if b in self.bodies:
                bx, by = self._centre(self.bodies[b])
                clear = (ax - bx) ** 2 + (ay - by) ** 2 >= limit
            else:
                clear = self._static_hit(a, ax, ay, margin) != b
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
        seen = (
            Nearby(motions(self.bodies), self.drives.follow)
            if any(self.following.values())
            else None
        )
        proposed = [self._drive(c, b, tick, t_ns, seen) for c, b in zip(ids, before, strict=True)]
        if self.offset:  # contacts are of the bodies, whose centres are behind the axles
            before, proposed = [self._body(b) for b in before], [self._body(b) for b in proposed]
        start_xy = [(b.x, b.y) for b in before]
        out: list[Event] = []
        moved: list[BodyState] = []
        radius = self.limits.radius
        # Only carriers nearer than two radii plus this tick's longest move can touch a
        # move (`slide` and `resolve` skip the rest, whatever their order): the others
        # of each are found through a grid, in the same order as the whole fleet.
        # A lab's few carriers are quicker taken all together than sorted into cells.
        near = None
        if len(ids) > GRID_FROM:
            step = max(
                math.hypot(p.x - b.x, p.y - b.y) for b, p in zip(before, proposed, strict=True)
            )
            near = neighbours(start_xy, 2.0 * radius + step + _REACH_MARGIN)
        for k, cid in enumerate(ids):
            if near is None:
                others = start_xy[:k] + start_xy[k + 1 :]
            else:
                others = [start_xy[j] for j in near[k]]
            slid = slide(before[k], proposed[k], others, radius)
            # A contact with the static world is the drive pushing into it, even
            # where the carrier then slides along it.
            hit = self._static_hit(cid, slid.x, slid.y)
            if hit is not None:
                slid = self.obstacles.along_walls(self.inside.get(cid), before[k], slid)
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
        if self.offset:
            moved = [self._axle(b) for b in moved]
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

    def _drive(
        self, cid: str, body: BodyState, tick: int, t_ns: int, seen: Nearby | None
    ) -> BodyState:
        """Where the carrier's drive would take it this period, before contacts."""
        target = None if cid in self.offline else self._target(cid)
        following = target is not None and self.following.get(cid)
        return self.drives.move(
            cid,
            body,
            tick,
            t_ns,
            target,
            self.paths[cid][1] if following else None,
            self.progress.get(cid, 0),
            self.goal_theta.get(cid),
            seen,
            self.inside.get(cid),
        )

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

    def _body(self, b: BodyState) -> BodyState:
        """The body's centre for the axle's state `b` (`offset` behind it)."""
        off = self.offset
        return BodyState(
            b.x - off * math.cos(b.theta), b.y - off * math.sin(b.theta), b.theta, b.v, b.omega
        )

    def _axle(self, b: BodyState) -> BodyState:
        """The axle's state for the body's centre `b`."""
        off = self.offset
        return BodyState(
            b.x + off * math.cos(b.theta), b.y + off * math.sin(b.theta), b.theta, b.v, b.omega
        )

    def _centre(self, b: BodyState) -> tuple[float, float]:
        if not self.offset:
            return b.x, b.y
        return b.x - self.offset * math.cos(b.theta), b.y - self.offset * math.sin(b.theta)

    def _static_hit(self, cid: str, x: float, y: float, margin: float = 0.0) -> str | None:
        """`wall`, a workstation id whose gantry is solid to this carrier, or None."""
        return self.obstacles.hit(x, y, self.inside.get(cid), margin)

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

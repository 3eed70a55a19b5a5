"""The carriers' state machine, the robot state manager of report 3.3.1 and 4.3.2.

STARTUP -> READY_FOR_TASK -> FIND_WORKSTATION -> REGISTER_WORK -> ENQUEUED
-> ENTER_WORKSTATION -> PROCESSING -> EXIT_WORKSTATION, then FIND_WORKSTATION
for the next step or READY_FOR_TASK when the product is done. ERROR drops
the task and returns to READY_FOR_TASK.

Choices the report leaves open, made here:

- A carrier with nowhere to go (its task is done, or no workstation has
  room) moves to a parking cell (`park`), so it never blocks the next
  carrier's exit or the start pose: the report's token-passing planner could
  deadlock on an agent resting on another's goal and names a holding area
  as the remedy.
- A goal not reached within `NAVIGATION_TIMEOUT_NS` sends the carrier to
  ERROR, as does the workstation dropping it (its heartbeat was lost).
- A rejected registration is retried after the swarm manager's 10 s timeout.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from spice.events import (
    CarrierArrived,
    CarrierCalled,
    CarrierJoined,
    CarrierReady,
    Event,
    FaultInjected,
    GoalReached,
    GoalSet,
    Heartbeat,
    Pose,
    ProcessingDone,
    QueueAssigned,
    QueueMoved,
    QueueReleased,
    Registered,
    RegistrationRejected,
    RegistrationRequested,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
    WorkstationAssigned,
    WorkstationRequested,
    WorkstationUnavailable,
)
from spice.floor import Pose2D
from spice.production.products import Product
from spice.runtime.component import Component, Emitted, applies, reacts

__all__ = ["NAVIGATION_TIMEOUT_NS", "READY_DISTANCE", "CarrierState", "Carriers", "StationPoses"]

_S = 1_000_000_000
NAVIGATION_TIMEOUT_NS = 120 * _S
REGISTRATION_RETRY_NS = 10 * _S
_NEVER = 1 << 63
#: A queued carrier tells its workstation it is ready within this distance of its point.
READY_DISTANCE = 1.0
#: An enqueued carrier re-targets its moving queue point once it is this far away.
FOLLOW_DISTANCE = 0.15


@dataclass(frozen=True, slots=True)
class StationPoses:
    """The poses a carrier drives to at a workstation."""

    processing: Pose2D
    exit: Pose2D


@dataclass(slots=True)
class CarrierState:
    """The live state of one carrier."""

    state: str = "STARTUP"
    x: float = 0.0
    y: float = 0.0
    online: bool = True
    registered: bool = False
    retry_at_ns: int | None = None
    task_id: int | None = None
    product: Product | None = None
    workstation: str | None = None
    step: str | None = None
    queue: Pose2D | None = None
    slot: int | None = None
    ready_sent: bool = False
    goal: str | None = None
    goal_since_ns: int = 0
    parked: bool = False


class Carriers(Component):
    """All carriers; each is its own agent (`source` = its id)."""

    name = "carriers"

    def __init__(self, stations: Mapping[str, StationPoses]) -> None:
        self.stations = dict(stations)
        self.carriers: dict[str, CarrierState] = {}
        self._by_id: tuple[tuple[str, CarrierState], ...] = ()
        """`carriers` sorted by id, for `tick`: it changes only when one joins."""
        self._due_ns = 0
        """Until then, with nothing folded since the last full tick but poses, a
        tick need only look at `_waiting`: no beat, retry or timeout is due."""
        self._waiting: tuple[tuple[str, CarrierState], ...] = ()
        """The online carriers queued that have not said they are ready, by id."""

    # -- folding -------------------------------------------------------------

    @applies(CarrierJoined)
    def _joined(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, CarrierJoined)
        self.carriers[event.carrier] = CarrierState(x=event.x, y=event.y)
        self._by_id = tuple(sorted(self.carriers.items()))

    @applies(Pose)
    def _pose(self, event: Pose) -> None:
        # Typed as what the loop delivers instead of asserted: the most frequent event.
        # Only an overwrite, read by no applier (see `TracksPositions`).
        c = self.carriers.get(event.carrier)
        if c is not None:
            c.x, c.y = event.x, event.y

    @applies(StateChanged)
    def _state(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, StateChanged)
        c = self.carriers.get(event.source)
        if c is None:
            return
        c.state = event.new
        if event.new == "ERROR":
            c.goal = None  # the navigator's goal is cancelled with the task
        if event.new in ("READY_FOR_TASK", "ERROR"):
            c.workstation = c.step = c.queue = None
            c.ready_sent = False
        if event.new == "READY_FOR_TASK":
            c.task_id = c.product = None

    @applies(Registered)
    def _registered(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, Registered)
        c = self.carriers.get(event.agent)
        if c is not None:
            c.registered, c.retry_at_ns = True, None

    @applies(RegistrationRejected)
    def _rejected(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, RegistrationRejected)
        c = self.carriers.get(event.agent)
        if c is not None:
            c.retry_at_ns = event.t_ns + REGISTRATION_RETRY_NS

    @applies(TaskAssigned)
    def _task(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, TaskAssigned)
        c = self.carriers[event.carrier]
        c.task_id, c.product = event.task_id, Product(event.variant, event.stages)

    @applies(WorkstationRequested)
    def _requested(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, WorkstationRequested)
        self.carriers[event.carrier].retry_at_ns = None

    @applies(WorkstationAssigned)
    def _assigned(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, WorkstationAssigned)
        c = self.carriers[event.carrier]
        c.workstation, c.step = event.workstation, event.step

    @applies(QueueAssigned)
    def _queued(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, QueueAssigned)
        c = self.carriers[event.carrier]
        c.queue, c.ready_sent = Pose2D(event.x, event.y, event.theta), False
        c.slot = event.slot

    @applies(CarrierReady)
    def _ready(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, CarrierReady)
        self.carriers[event.carrier].ready_sent = True

    @applies(ProcessingDone)
    def _processed(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, ProcessingDone)
        c = self.carriers[event.carrier]
        assert c.product is not None
        c.product = c.product.with_done(event.step)

    @applies(GoalSet)
    def _goal(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, GoalSet)
        c = self.carriers[event.carrier]
        c.goal, c.goal_since_ns, c.parked = event.purpose, event.t_ns, False
        if event.purpose == "queue":
            c.queue = Pose2D(event.x, event.y, event.theta)

    @applies(GoalReached)
    def _reached(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, GoalReached)
        c = self.carriers[event.carrier]
        c.goal, c.parked = None, event.purpose == "park"

    @applies(FaultInjected)
    def _fault(self, event: Event) -> None:
        self._due_ns = 0
        assert isinstance(event, FaultInjected)
        c = self.carriers.get(event.target)
        if c is not None and event.kind in ("disconnect", "reconnect"):
            c.online = event.kind == "reconnect"
            if c.online:
                c.registered = False

    # -- reacting ------------------------------------------------------------

    @reacts(CarrierJoined)
    def _register(self, event: Event) -> Emitted:
        assert isinstance(event, CarrierJoined)
        return (self._registration(event.t_ns, event.carrier),)

    @reacts(Registered)
    def _accepted(self, event: Event) -> Emitted:
        assert isinstance(event, Registered)
        c = self.carriers.get(event.agent)
        if c is None or c.state != "STARTUP":
            return ()
        # Off the shared start pose while it waits for a task, so the next
        # carrier can be switched on.
        park = self._goal_set(event.t_ns, event.agent, Pose2D(c.x, c.y, math.nan), "park")
        return (self._to(event.t_ns, event.agent, "READY_FOR_TASK"), park)

    @reacts(TaskAssigned)
    def _start_task(self, event: Event) -> Emitted:
        assert isinstance(event, TaskAssigned)
        return (
            self._to(event.t_ns, event.carrier, "FIND_WORKSTATION"),
            self._request(event.t_ns, event.carrier),
        )

    @reacts(WorkstationUnavailable)
    def _clear_exit(self, event: Event) -> Emitted:
        assert isinstance(event, WorkstationUnavailable)
        c = self.carriers[event.carrier]
        if c.goal is None and not c.parked and c.state == "FIND_WORKSTATION":
            return (self._goal_set(event.t_ns, event.carrier, Pose2D(c.x, c.y, math.nan), "park"),)
        return ()

    @reacts(WorkstationAssigned)
    def _register_work(self, event: Event) -> Emitted:
        assert isinstance(event, WorkstationAssigned)
        return (self._to(event.t_ns, event.carrier, "REGISTER_WORK"),)

    @reacts(QueueAssigned)
    def _enqueue(self, event: Event) -> Emitted:
        assert isinstance(event, QueueAssigned)
        queue = Pose2D(event.x, event.y, event.theta)
        return (
            self._to(event.t_ns, event.carrier, "ENQUEUED"),
            self._goal_set(event.t_ns, event.carrier, queue, "queue"),
        )

    @reacts(QueueMoved)
    def _follow(self, event: Event) -> Emitted:
        """An enqueued carrier follows its moving queue point (report 3.5)."""
        assert isinstance(event, QueueMoved)
        for cid in sorted(self.carriers):
            c = self.carriers[cid]
            if c.state != "ENQUEUED" or c.workstation != event.workstation or c.slot != event.slot:
                continue
            assert c.queue is not None
            if math.hypot(event.x - c.queue.x, event.y - c.queue.y) >= FOLLOW_DISTANCE:
                pose = Pose2D(event.x, event.y, event.theta)
                return (self._goal_set(event.t_ns, cid, pose, "queue"),)
        return ()

    @reacts(CarrierCalled)
    def _enter(self, event: Event) -> Emitted:
        assert isinstance(event, CarrierCalled)
        poses = self.stations[event.workstation]
        return (
            self._to(event.t_ns, event.carrier, "ENTER_WORKSTATION"),
            self._goal_set(event.t_ns, event.carrier, poses.processing, "processing"),
        )

    @reacts(ProcessingDone)
    def _exit(self, event: Event) -> Emitted:
        assert isinstance(event, ProcessingDone)
        poses = self.stations[event.workstation]
        return (
            self._to(event.t_ns, event.carrier, "EXIT_WORKSTATION"),
            self._goal_set(event.t_ns, event.carrier, poses.exit, "exit"),
        )

    @reacts(GoalReached)
    def _arrived(self, event: Event) -> Emitted:
        assert isinstance(event, GoalReached)
        t, cid = event.t_ns, event.carrier
        c = self.carriers[cid]
        if event.purpose == "processing" and c.state == "ENTER_WORKSTATION":
            assert c.workstation is not None
            return (
                CarrierArrived(
                    t_ns=t, source=cid, carrier=cid, workstation=c.workstation, at="processing"
                ),
                self._to(t, cid, "PROCESSING"),
            )
        if event.purpose != "exit" or c.state != "EXIT_WORKSTATION":
            return ()
        assert c.workstation is not None and c.product is not None and c.task_id is not None
        arrived = CarrierArrived(
            t_ns=t, source=cid, carrier=cid, workstation=c.workstation, at="exit"
        )
        if not c.product.finished():
            return (arrived, self._to(t, cid, "FIND_WORKSTATION"), self._request(t, cid))
        done = TaskCompleted(
            t_ns=t,
            source=cid,
            carrier=cid,
            task_id=c.task_id,
            variant=c.product.variant,
            steps=c.product.done,
        )
        park = self._goal_set(t, cid, Pose2D(c.x, c.y, math.nan), "park")
        return (arrived, done, self._to(t, cid, "READY_FOR_TASK"), park)

    @reacts(QueueReleased)
    def _dropped(self, event: Event) -> Emitted:
        assert isinstance(event, QueueReleased)
        # An offline carrier does not hear it; it starts over when it is back.
        if event.reason == "heartbeat lost" and self.carriers[event.carrier].online:
            return self._error(event.t_ns, event.carrier, "dropped by its workstation")
        return ()

    @reacts(FaultInjected)
    def _restart(self, event: Event) -> Emitted:
        assert isinstance(event, FaultInjected)
        c = self.carriers.get(event.target)
        if c is None or event.kind != "reconnect":
            return ()
        # A restarted state manager starts over: its task is gone.
        out: list[Event] = []
        if c.task_id is not None and c.product is not None:
            out.append(self._aborted(event.t_ns, event.target, "restarted"))
        out.append(self._to(event.t_ns, event.target, "STARTUP", "restarted"))
        out.append(self._registration(event.t_ns, event.target))
        return out

    def tick(self, t_ns: int) -> Emitted:
        """Heartbeats, retries, readiness in the queue and navigation timeouts."""
        if t_ns % _S == 0 or t_ns >= self._due_ns:
            return self._tick_all(t_ns)
        # Most periods: only a queued carrier's pose can make anything happen.
        out: list[Event] = []
        for cid, c in self._waiting:
            if self._ready_in_queue(c):
                assert c.workstation is not None
                out.append(
                    CarrierReady(t_ns=t_ns, source=cid, carrier=cid, workstation=c.workstation)
                )
        return out

    def _tick_all(self, t_ns: int) -> list[Event]:
        out: list[Event] = []
        beat = t_ns % _S == 0
        due = _NEVER
        waiting = []
        for cid, c in self._by_id:
            if not c.online:
                continue
            if beat and c.registered:
                out.append(Heartbeat(t_ns=t_ns, source=cid))
            # Once due, a retry or a timeout is looked at every period, until
            # something folded changes it.
            if c.retry_at_ns is not None and c.state == "STARTUP":
                if t_ns >= c.retry_at_ns:
                    out.append(self._registration(t_ns, cid))
                due = min(due, max(c.retry_at_ns, t_ns + 1))
            if c.state == "ENQUEUED" and not c.ready_sent:
                waiting.append((cid, c))
                if self._ready_in_queue(c):
                    assert c.workstation is not None
                    out.append(
                        CarrierReady(t_ns=t_ns, source=cid, carrier=cid, workstation=c.workstation)
                    )
            if c.goal is not None:
                if t_ns - c.goal_since_ns > NAVIGATION_TIMEOUT_NS:
                    out.extend(self._error(t_ns, cid, f"goal {c.goal!r} not reached in time"))
                due = min(due, max(c.goal_since_ns + NAVIGATION_TIMEOUT_NS + 1, t_ns + 1))
        self._due_ns, self._waiting = due, tuple(waiting)
        return out

    # -- helpers -------------------------------------------------------------

    @staticmethod
    def _ready_in_queue(c: CarrierState) -> bool:
        if c.state != "ENQUEUED" or c.ready_sent or c.queue is None or c.workstation is None:
            return False
        return math.hypot(c.x - c.queue.x, c.y - c.queue.y) <= READY_DISTANCE

    def _to(self, t_ns: int, cid: str, new: str, reason: str = "") -> StateChanged:
        return StateChanged(
            t_ns=t_ns, source=cid, old=self.carriers[cid].state, new=new, reason=reason
        )

    def _registration(self, t_ns: int, cid: str) -> RegistrationRequested:
        return RegistrationRequested(t_ns=t_ns, source=cid, agent=cid, kind="carrier")

    def _request(self, t_ns: int, cid: str) -> WorkstationRequested:
        c = self.carriers[cid]
        assert c.product is not None and c.task_id is not None
        return WorkstationRequested(
            t_ns=t_ns,
            source=cid,
            carrier=cid,
            task_id=c.task_id,
            types=c.product.options(),
            x=c.x,
            y=c.y,
        )

    def _goal_set(self, t_ns: int, cid: str, pose: Pose2D, purpose: str) -> GoalSet:
        theta = 0.0 if math.isnan(pose.theta) else pose.theta
        return GoalSet(
            t_ns=t_ns, source=cid, carrier=cid, x=pose.x, y=pose.y, theta=theta, purpose=purpose
        )

    def _aborted(self, t_ns: int, cid: str, reason: str) -> TaskAborted:
        c = self.carriers[cid]
        assert c.task_id is not None and c.product is not None
        return TaskAborted(
            t_ns=t_ns,
            source=cid,
            carrier=cid,
            task_id=c.task_id,
            variant=c.product.variant,
            reason=reason,
        )

    def _error(self, t_ns: int, cid: str, reason: str) -> list[Event]:
        """ERROR, drop the task, back to READY_FOR_TASK (report 3.3.1)."""
        c = self.carriers[cid]
        if c.state in ("STARTUP", "ERROR"):
            return []
        out: list[Event] = [
            StateChanged(t_ns=t_ns, source=cid, old=c.state, new="ERROR", reason=reason)
        ]
        if c.task_id is not None and c.product is not None:
            out.append(self._aborted(t_ns, cid, reason))
        out.append(StateChanged(t_ns=t_ns, source=cid, old="ERROR", new="READY_FOR_TASK"))
        out.append(self._goal_set(t_ns, cid, Pose2D(c.x, c.y, math.nan), "park"))
        return out

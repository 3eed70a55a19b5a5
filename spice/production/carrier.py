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
- A carrier whose link drops and comes back within the swarm manager's 10 s
  carries on with its task (a blip); if its workstation dropped it meanwhile
  (5 s without a heartbeat), that is an error. One away longer is unknown to
  the swarm manager, which writes its task off (`TaskAborted` from the task
  allocator); back, it starts over and registers anew (report 4.4.1).
"""

from __future__ import annotations

import math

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
    ProcessingDone,
    QueueAssigned,
    QueueMoved,
    QueueReleased,
    Registered,
    RegistrationRequested,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
    WorkstationAssigned,
    WorkstationRequested,
    WorkstationUnavailable,
)
from spice.events.kinds import CarrierStateName, GoalPurpose
from spice.floor import Pose2D
from spice.kernel.component import Emitted, reacts
from spice.production.carrier_folds import (
    FOLLOW_DISTANCE,
    NAVIGATION_TIMEOUT_NS,
    READY_DISTANCE,
    CarrierFolds,
    CarrierState,
    StationPoses,
)

__all__ = ["NAVIGATION_TIMEOUT_NS", "READY_DISTANCE", "CarrierState", "Carriers", "StationPoses"]

_S = 1_000_000_000
_NEVER = 1 << 63


class Carriers(CarrierFolds):
    """All carriers; each is its own agent (`source` = its id)."""

    name = "carriers"

    # -- reacting ------------------------------------------------------------

    @reacts
    def _register(self, event: CarrierJoined) -> Emitted:
        return (self._registration(event.t_ns, event.carrier),)

    @reacts
    def _accepted(self, event: Registered) -> Emitted:
        c = self.carriers.get(event.agent)
        if c is None or c.state != "STARTUP":
            return ()
        # Off the shared start pose while it waits for a task, so the next
        # carrier can be switched on.
        park = self._goal_set(event.t_ns, event.agent, Pose2D(c.x, c.y, math.nan), "park")
        return (self._to(event.t_ns, event.agent, "READY_FOR_TASK"), park)

    @reacts
    def _start_task(self, event: TaskAssigned) -> Emitted:
        return (
            self._to(event.t_ns, event.carrier, "FIND_WORKSTATION"),
            self._request(event.t_ns, event.carrier),
        )

    @reacts
    def _clear_exit(self, event: WorkstationUnavailable) -> Emitted:
        c = self.carriers[event.carrier]
        if c.goal is None and not c.parked and c.state == "FIND_WORKSTATION":
            return (self._goal_set(event.t_ns, event.carrier, Pose2D(c.x, c.y, math.nan), "park"),)
        return ()

    @reacts
    def _register_work(self, event: WorkstationAssigned) -> Emitted:
        return (self._to(event.t_ns, event.carrier, "REGISTER_WORK"),)

    @reacts
    def _enqueue(self, event: QueueAssigned) -> Emitted:
        queue = Pose2D(event.x, event.y, event.theta)
        return (
            self._to(event.t_ns, event.carrier, "ENQUEUED"),
            self._goal_set(event.t_ns, event.carrier, queue, "queue"),
        )

    @reacts
    def _follow(self, event: QueueMoved) -> Emitted:
        """An enqueued carrier follows its moving queue point (report 3.5)."""
        for cid in sorted(self.carriers):
            c = self.carriers[cid]
            if c.state != "ENQUEUED" or c.workstation != event.workstation or c.slot != event.slot:
                continue
            assert c.queue is not None
            if math.hypot(event.x - c.queue.x, event.y - c.queue.y) >= FOLLOW_DISTANCE:
                pose = Pose2D(event.x, event.y, event.theta)
                return (self._goal_set(event.t_ns, cid, pose, "queue"),)
        return ()

    @reacts
    def _enter(self, event: CarrierCalled) -> Emitted:
        poses = self.stations[event.workstation]
        return (
            self._to(event.t_ns, event.carrier, "ENTER_WORKSTATION"),
            self._goal_set(event.t_ns, event.carrier, poses.processing, "processing"),
        )

    @reacts
    def _exit(self, event: ProcessingDone) -> Emitted:
        poses = self.stations[event.workstation]
        return (
            self._to(event.t_ns, event.carrier, "EXIT_WORKSTATION"),
            self._goal_set(event.t_ns, event.carrier, poses.exit, "exit"),
        )

    @reacts
    def _arrived(self, event: GoalReached) -> Emitted:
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

    @reacts
    def _dropped(self, event: QueueReleased) -> Emitted:
        # An offline carrier does not hear it; it starts over when it is back.
        if event.reason == "heartbeat lost" and self.carriers[event.carrier].online:
            return self._error(event.t_ns, event.carrier, "dropped by its workstation")
        return ()

    @reacts
    def _restart(self, event: FaultInjected) -> Emitted:
        """Back online. Within the swarm manager's timeout (a link blip) it carries on, unless
        its workstation dropped it meanwhile (an error, report 3.3.1); after it (the swarm
        manager lost it, report 4.4.1) its state manager starts over and registers anew."""
        c = self.carriers.get(event.target)
        if c is None or event.kind != "reconnect":
            return ()
        if c.registered:
            if c.dropped:
                return self._error(event.t_ns, event.target, "dropped by its workstation")
            return ()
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

    def _ready_in_queue(self, c: CarrierState) -> bool:
        if c.state != "ENQUEUED" or c.ready_sent or c.queue is None or c.workstation is None:
            return False
        if self.ready_on_point:  # its navigator's goal, the queue point, reached
            return c.goal is None
        return math.hypot(c.x - c.queue.x, c.y - c.queue.y) <= READY_DISTANCE

    def _to(self, t_ns: int, cid: str, new: CarrierStateName, reason: str = "") -> StateChanged:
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

    def _goal_set(self, t_ns: int, cid: str, pose: Pose2D, purpose: GoalPurpose) -> GoalSet:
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

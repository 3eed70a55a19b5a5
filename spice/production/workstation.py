"""The workstations: state machine, queue manager and heartbeats (report 3.3.2, 4.5.2).

STARTUP -> READY_FOR_ROBOT -> ROBOT_ENTERING -> PROCESSING -> ROBOT_EXITING
-> READY_FOR_ROBOT. A carrier the allocator sends here is registered and
given the lowest free queue point (the queue manager); it holds that point
until it has exited (report 4.5.2). The workstation calls in its queued
carriers first come, first served: the one that first reported it was
within 1 m of its point. Processing takes a fixed time per type (5 s in the
report).

Every registered carrier sends a heartbeat each second; one silent for more
than `HEARTBEAT_TIMEOUT_NS` is dropped and its queue point freed. The
workstation has no error state: losing its carrier sends it back to
READY_FOR_ROBOT (report 3.3.2).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from spice.events import (
    CarrierArrived,
    CarrierCalled,
    CarrierReady,
    Event,
    Heartbeat,
    ProcessingDone,
    ProcessingStarted,
    QueueAssigned,
    QueueMoved,
    QueueReleased,
    Registered,
    RegistrationRequested,
    StateChanged,
    TaskAborted,
    WorkstationAssigned,
)
from spice.events.kinds import StationStateName, station_state
from spice.floor import Pose2D
from spice.kernel.component import Component, Emitted, applies, reacts
from spice.sim.noise import NoiseSource, stream_id

__all__ = ["HEARTBEAT_TIMEOUT_NS", "StationSpec", "StationState", "Workstations"]

#: Silence after which a workstation drops a registered carrier (the report gives no value).
HEARTBEAT_TIMEOUT_NS = 5_000_000_000
_S = 1_000_000_000
#: The unit a processing's draw is keyed by: a start time is on a control period.
_TICK_NS = 1_000_000
_IDLE: tuple[StationStateName, ...] = ("STARTUP", "READY_FOR_ROBOT")


@dataclass(frozen=True, slots=True)
class StationSpec:
    """A workstation as the scenario places it."""

    id: str
    type: str
    processing_ns: int
    queue_points: tuple[Pose2D, ...]


@dataclass(slots=True)
class StationState:
    """The live state of one workstation."""

    state: StationStateName = "STARTUP"
    slots: list[str | None] = field(default_factory=list)
    ready: list[str] = field(default_factory=list)
    """Queued carriers within 1 m of their point, in the order they said so."""
    current: str | None = None
    done_at_ns: int | None = None
    last_seen: dict[str, int] = field(default_factory=dict)


class Workstations(Component):
    """All workstations of the floor; each is its own agent (`source` = its id)."""

    name = "workstations"
    memos = ("_due_ns",)

    def __init__(self, specs: Sequence[StationSpec], *, jitter_ns: int = 0, seed: int = 0) -> None:
        """`jitter_ns`: each processing lasts its time plus a uniform draw within this,
        either way (the lab profile's spread), keyed by the run's seed, the workstation and
        the time it started, so the fold of the log draws what the run drew."""
        self.specs = {s.id: s for s in sorted(specs, key=lambda s: s.id)}
        self.jitter_ns = jitter_ns
        self._jitter = {
            ws: NoiseSource(seed, (stream_id("production.processing"), i), (1.0,))
            for i, ws in enumerate(self.specs)
        }
        self.stations = {
            s.id: StationState(slots=[None] * len(s.queue_points)) for s in self.specs.values()
        }
        self.points = {s.id: list(s.queue_points) for s in self.specs.values()}
        """Where each queue point is now (dynamic queue points move)."""
        self._where: dict[str, str] = {}  # carrier -> workstation it is registered at
        self._allocated: dict[str, str] = {}  # carrier -> workstation it was sent to
        self._started = False
        self._due_ns = 0
        """Before this time, with no event folded since the last tick, the tick has
        nothing to do: it is not worked through (a replay's ticks are most of its
        periods, and few of them find anything due)."""

    def forget(self) -> None:
        """Drop the due time (the next tick looks at every workstation) and noise blocks."""
        self._due_ns = 0
        for source in self._jitter.values():
            source.forget()

    # -- folding -------------------------------------------------------------

    @applies
    def _state(self, event: StateChanged) -> None:
        self._due_ns = 0
        station = self.stations.get(event.source)
        if station is not None:
            station.state = station_state(event.new)

    @applies
    def _asked(self, event: RegistrationRequested) -> None:
        self._due_ns = 0
        if event.source in self.specs:
            self._started = True

    @applies
    def _point_moved(self, event: QueueMoved) -> None:
        self._due_ns = 0
        self.points[event.workstation][event.slot] = Pose2D(event.x, event.y, event.theta)

    @applies
    def _allocate(self, event: WorkstationAssigned) -> None:
        self._due_ns = 0
        self._allocated[event.carrier] = event.workstation

    @applies
    def _queued(self, event: QueueAssigned) -> None:
        self._due_ns = 0
        self._allocated.pop(event.carrier, None)
        station = self.stations[event.workstation]
        station.slots[event.slot] = event.carrier
        station.last_seen[event.carrier] = event.t_ns
        self._where[event.carrier] = event.workstation

    @applies
    def _released(self, event: QueueReleased) -> None:
        self._due_ns = 0
        station = self.stations[event.workstation]
        station.slots[event.slot] = None
        station.last_seen.pop(event.carrier, None)
        if event.carrier in station.ready:
            station.ready.remove(event.carrier)
        if station.current == event.carrier:
            station.current = None
            station.done_at_ns = None
        self._where.pop(event.carrier, None)

    @applies
    def _ready(self, event: CarrierReady) -> None:
        self._due_ns = 0
        station = self.stations[event.workstation]
        if event.carrier not in station.ready:
            station.ready.append(event.carrier)

    @applies
    def _called(self, event: CarrierCalled) -> None:
        self._due_ns = 0
        station = self.stations[event.workstation]
        station.ready.remove(event.carrier)
        station.current = event.carrier

    @applies
    def _processing(self, event: ProcessingStarted) -> None:
        self._due_ns = 0
        spec = self.specs[event.workstation]
        took = spec.processing_ns
        if self.jitter_ns:
            (u,) = self._jitter[event.workstation].uniform(event.t_ns // _TICK_NS)
            took += round((2.0 * u - 1.0) * self.jitter_ns)
        self.stations[event.workstation].done_at_ns = event.t_ns + took

    @applies
    def _done(self, event: ProcessingDone) -> None:
        self._due_ns = 0
        self.stations[event.workstation].done_at_ns = None

    @applies
    def _beat(self, event: Heartbeat) -> None:
        # A later beat only puts the timeout off: the tick's due time stands.
        where = self._where.get(event.source)
        if where is not None:
            self.stations[where].last_seen[event.source] = event.t_ns

    # -- reacting ------------------------------------------------------------

    @reacts
    def _registered(self, event: Registered) -> Emitted:
        station = self.stations.get(event.agent)
        if station is None or station.state != "STARTUP":
            return ()
        return (self._to(event.t_ns, event.agent, "READY_FOR_ROBOT"),)

    @reacts
    def _register_carrier(self, event: StateChanged) -> Emitted:
        """A carrier in REGISTER_WORK gets the lowest free queue point (report 3.3.1)."""
        ws = self._allocated.get(event.source)
        if ws is None or event.new != "REGISTER_WORK":
            return ()
        spec, station = self.specs[ws], self.stations[ws]
        slot = station.slots.index(None)  # the allocator only sends carriers there is room for
        pose = self.points[ws][slot]
        return (
            QueueAssigned(
                t_ns=event.t_ns,
                source=spec.id,
                carrier=event.source,
                workstation=spec.id,
                slot=slot,
                x=pose.x,
                y=pose.y,
                theta=pose.theta,
            ),
        )

    @reacts
    def _arrived(self, event: CarrierArrived) -> Emitted:
        station = self.stations[event.workstation]
        if station.current != event.carrier:
            return ()
        t, ws = event.t_ns, event.workstation
        if event.at == "processing" and station.state == "ROBOT_ENTERING":
            step = self.specs[ws].type
            return (
                self._to(t, ws, "PROCESSING"),
                ProcessingStarted(
                    t_ns=t, source=ws, carrier=event.carrier, workstation=ws, step=step
                ),
            )
        if event.at == "exit" and station.state == "ROBOT_EXITING":
            return (
                *self._release(t, ws, event.carrier, "exited"),
                self._to(t, ws, "READY_FOR_ROBOT"),
            )
        return ()

    @reacts
    def _aborted(self, event: TaskAborted) -> Emitted:
        where = self._where.get(event.carrier)
        if where is None:
            return ()
        return self._drop(event.t_ns, where, event.carrier, "task aborted")

    def tick(self, t_ns: int) -> Emitted:
        """Register, beat each second, call carriers in, finish processing, drop silent carriers."""
        if t_ns < self._due_ns:
            return ()
        out = self._tick(t_ns)
        self._due_ns = self._next_due(t_ns)
        return out

    def _next_due(self, t_ns: int) -> int:
        """The first time after `t_ns` the tick can find something to do, as things stand."""
        if not self._started:
            return t_ns + 1
        due = -(-(t_ns + 1) // _S) * _S  # the next beat
        for station in self.stations.values():
            if station.state == "READY_FOR_ROBOT" and station.ready and station.current is None:
                return t_ns + 1
            if station.last_seen:
                due = min(due, min(station.last_seen.values()) + HEARTBEAT_TIMEOUT_NS + 1)
            if station.state == "PROCESSING" and station.done_at_ns is not None:
                due = min(due, station.done_at_ns)
        return due

    def _tick(self, t_ns: int) -> list[Event]:
        out: list[Event] = []
        if not self._started:
            for spec in self.specs.values():
                out.append(
                    RegistrationRequested(t_ns=t_ns, source=spec.id, agent=spec.id, kind=spec.type)
                )
        beat = t_ns % _S == 0
        for ws, station in self.stations.items():
            if beat and station.state != "STARTUP":
                out.append(Heartbeat(t_ns=t_ns, source=ws))
            last_seen = station.last_seen
            # Looked at one by one only when the oldest beat is too old: once in
            # a long while, instead of every carrier every period.
            if last_seen and t_ns - min(last_seen.values()) > HEARTBEAT_TIMEOUT_NS:
                for carrier in sorted(last_seen):
                    if t_ns - last_seen[carrier] > HEARTBEAT_TIMEOUT_NS:
                        out.extend(self._drop(t_ns, ws, carrier, "heartbeat lost"))
            done_at, current = station.done_at_ns, station.current
            if (
                station.state == "PROCESSING"
                and current
                and done_at is not None
                and t_ns >= done_at
            ):
                step = self.specs[ws].type
                out.append(self._to(t_ns, ws, "ROBOT_EXITING"))
                out.append(
                    ProcessingDone(t_ns=t_ns, source=ws, carrier=current, workstation=ws, step=step)
                )
            if station.state == "READY_FOR_ROBOT" and station.ready and station.current is None:
                carrier = station.ready[0]
                out.append(self._to(t_ns, ws, "ROBOT_ENTERING"))
                out.append(CarrierCalled(t_ns=t_ns, source=ws, carrier=carrier, workstation=ws))
        return out

    # -- helpers -------------------------------------------------------------

    def _to(self, t_ns: int, ws: str, new: StationStateName, reason: str = "") -> StateChanged:
        return StateChanged(
            t_ns=t_ns, source=ws, old=self.stations[ws].state, new=new, reason=reason
        )

    def _release(self, t_ns: int, ws: str, carrier: str, reason: str) -> tuple[Event, ...]:
        slot = self.stations[ws].slots.index(carrier)
        return (
            QueueReleased(
                t_ns=t_ns, source=ws, carrier=carrier, workstation=ws, slot=slot, reason=reason
            ),
        )

    def _drop(self, t_ns: int, ws: str, carrier: str, reason: str) -> tuple[Event, ...]:
        """Free a carrier's point; if it was the one inside, wait for the next."""
        out = self._release(t_ns, ws, carrier, reason)
        if self.stations[ws].current == carrier and self.stations[ws].state not in _IDLE:
            out = (*out, self._to(t_ns, ws, "READY_FOR_ROBOT", reason))
        return out

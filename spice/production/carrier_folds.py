"""What the carriers know: each one's state, folded from the events (report 3.3.1).

`CarrierFolds` holds every carrier's `CarrierState` and keeps it by its
`apply` handlers alone; `spice.production.carrier.Carriers` adds what they
decide. A tick's due time and the carriers waiting in a queue are memos
(`forget` drops them): every handler here puts the due time back to 0.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from spice.events import (
    AgentLost,
    CarrierJoined,
    CarrierReady,
    FaultInjected,
    GoalReached,
    GoalSet,
    Pose,
    ProcessingDone,
    QueueAssigned,
    QueueReleased,
    Registered,
    RegistrationRejected,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    WorkstationAssigned,
    WorkstationRequested,
)
from spice.events.kinds import CarrierStateName, GoalPurpose, carrier_state, goal_purpose
from spice.floor import Pose2D
from spice.kernel.component import Component, applies
from spice.production.products import Product
from spice.sim.localisation import Localiser

__all__ = [
    "FOLLOW_DISTANCE",
    "NAVIGATION_TIMEOUT_NS",
    "READY_DISTANCE",
    "REGISTRATION_RETRY_NS",
    "CarrierFolds",
    "CarrierState",
    "StationPoses",
]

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

    state: CarrierStateName = "STARTUP"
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
    goal: GoalPurpose | None = None
    goal_since_ns: int = 0
    parked: bool = False
    dropped: bool = False
    """Its workstation freed its queue point while it was offline (heartbeat lost)."""


class CarrierFolds(Component):
    """Every carrier's state, from the events; the base of `Carriers`."""

    memos = ("_due_ns", "_waiting")

    def __init__(
        self,
        stations: Mapping[str, StationPoses],
        seen: Localiser | None = None,
        ready_on_point: bool = False,
    ) -> None:
        """`seen`: the localisation error the carriers see in their poses (the lab profile).
        `ready_on_point`: a queued carrier is ready once it has reached its queue point,
        not within `READY_DISTANCE` of it (the lab's STAP robots)."""
        self.stations = dict(stations)
        self.seen = seen
        self.ready_on_point = ready_on_point
        self.carriers: dict[str, CarrierState] = {}
        self._by_id: tuple[tuple[str, CarrierState], ...] = ()
        """`carriers` sorted by id, for `tick`: it changes only when one joins."""
        self._due_ns = 0
        """Until then, with nothing folded since the last full tick but poses, a
        tick need only look at `_waiting`: no beat, retry or timeout is due."""
        self._waiting: tuple[tuple[str, CarrierState], ...] = ()
        """The online carriers queued that have not said they are ready, by id."""

    def forget(self) -> None:
        """Drop the due time and the waiting list: the next tick looks at every carrier."""
        self._due_ns, self._waiting = 0, ()

    # -- folding -------------------------------------------------------------

    @applies
    def _joined(self, event: CarrierJoined) -> None:
        self._due_ns = 0
        self.carriers[event.carrier] = CarrierState(x=event.x, y=event.y)
        self._by_id = tuple(sorted(self.carriers.items()))

    @applies(latest_wins=True)
    def _pose(self, event: Pose) -> None:
        # Only an overwrite, read by no applier (see `TracksPositions`).
        c = self.carriers.get(event.carrier)
        if c is not None:
            if self.seen is None:
                c.x, c.y = event.x, event.y
            else:
                c.x, c.y = self.seen.seen(event.carrier, event.x, event.y, event.t_ns)

    @applies
    def _state(self, event: StateChanged) -> None:
        self._due_ns = 0
        c = self.carriers.get(event.source)
        if c is None:
            return
        c.state = carrier_state(event.new)
        if event.new == "ERROR":
            c.goal = None  # the navigator's goal is cancelled with the task
        if event.new in ("READY_FOR_TASK", "ERROR"):
            c.workstation = c.step = c.queue = None
            c.ready_sent = False
        if event.new in ("READY_FOR_TASK", "ERROR", "STARTUP"):
            c.dropped = False
        if event.new == "READY_FOR_TASK":
            c.task_id = c.product = None

    @applies
    def _registered(self, event: Registered) -> None:
        self._due_ns = 0
        c = self.carriers.get(event.agent)
        if c is not None:
            c.registered, c.retry_at_ns = True, None

    @applies
    def _rejected(self, event: RegistrationRejected) -> None:
        self._due_ns = 0
        c = self.carriers.get(event.agent)
        if c is not None:
            c.retry_at_ns = event.t_ns + REGISTRATION_RETRY_NS

    @applies
    def _task(self, event: TaskAssigned) -> None:
        self._due_ns = 0
        c = self.carriers[event.carrier]
        c.task_id, c.product = event.task_id, Product(event.variant, event.stages)

    @applies
    def _requested(self, event: WorkstationRequested) -> None:
        self._due_ns = 0
        self.carriers[event.carrier].retry_at_ns = None

    @applies
    def _assigned(self, event: WorkstationAssigned) -> None:
        self._due_ns = 0
        c = self.carriers[event.carrier]
        c.workstation, c.step = event.workstation, event.step

    @applies
    def _queued(self, event: QueueAssigned) -> None:
        self._due_ns = 0
        c = self.carriers[event.carrier]
        c.queue, c.ready_sent = Pose2D(event.x, event.y, event.theta), False
        c.slot = event.slot

    @applies
    def _ready(self, event: CarrierReady) -> None:
        self._due_ns = 0
        self.carriers[event.carrier].ready_sent = True

    @applies
    def _processed(self, event: ProcessingDone) -> None:
        self._due_ns = 0
        c = self.carriers[event.carrier]
        assert c.product is not None
        c.product = c.product.with_done(event.step)

    @applies
    def _goal(self, event: GoalSet) -> None:
        self._due_ns = 0
        c = self.carriers[event.carrier]
        c.goal, c.goal_since_ns, c.parked = goal_purpose(event.purpose), event.t_ns, False
        if event.purpose == "queue":
            c.queue = Pose2D(event.x, event.y, event.theta)

    @applies
    def _reached(self, event: GoalReached) -> None:
        self._due_ns = 0
        c = self.carriers[event.carrier]
        c.goal, c.parked = None, event.purpose == "park"

    @applies
    def _fault(self, event: FaultInjected) -> None:
        self._due_ns = 0
        c = self.carriers.get(event.target)
        if c is not None and event.kind in ("disconnect", "reconnect"):
            c.online = event.kind == "reconnect"

    @applies
    def _lost(self, event: AgentLost) -> None:
        # The swarm manager forgot it (10 s without a heartbeat): back, it must register again.
        self._due_ns = 0
        c = self.carriers.get(event.agent)
        if c is not None:
            c.registered = False

    @applies
    def _released(self, event: QueueReleased) -> None:
        self._due_ns = 0
        c = self.carriers.get(event.carrier)
        if c is not None and not c.online and event.reason == "heartbeat lost":
            c.dropped = True

    @applies
    def _task_lost(self, event: TaskAborted) -> None:
        # The task allocator wrote off the task of a carrier it lost: the product is gone.
        self._due_ns = 0
        c = self.carriers.get(event.carrier)
        if c is not None and event.source == "task_allocator":
            c.task_id = c.product = None
            c.workstation = c.step = c.queue = None

"""Events about products, tasks and the workstations that process them (report 3.1, 3.3)."""

from __future__ import annotations

from typing import ClassVar

from spice.events._base import Event, NonNegInt

__all__ = [
    "CarrierArrived",
    "CarrierCalled",
    "CarrierReady",
    "OrderReceived",
    "ProcessingDone",
    "ProcessingStarted",
    "QueueAssigned",
    "QueueMoved",
    "QueueReleased",
    "TaskAborted",
    "TaskAssigned",
    "TaskCompleted",
    "WorkstationAssigned",
    "WorkstationRequested",
    "WorkstationUnavailable",
]


class OrderReceived(Event, frozen=True, kw_only=True):
    """An order of a product arrived (a scenario's `[orders]` stream); its task will have
    `order_id` as its task id."""

    topic: ClassVar[str] = "/production/order_received"

    order_id: NonNegInt
    variant: str


class TaskAssigned(Event, frozen=True, kw_only=True):
    """The task allocator gave a carrier a product to make.

    `stages` is the product tree as a sequence of stages; the steps of one
    stage may be done in any order (report 3.1: fuses and drill).
    """

    topic: ClassVar[str] = "/production/task_assigned"

    carrier: str
    task_id: NonNegInt
    variant: str
    stages: tuple[tuple[str, ...], ...]


class WorkstationRequested(Event, frozen=True, kw_only=True):
    """A carrier asks for a workstation of one of the types it can do next."""

    topic: ClassVar[str] = "/production/workstation_requested"

    carrier: str
    task_id: NonNegInt
    types: tuple[str, ...]
    x: float
    y: float


class WorkstationAssigned(Event, frozen=True, kw_only=True):
    """The workstation allocator chose a workstation for a carrier's next step."""

    topic: ClassVar[str] = "/production/workstation_assigned"

    carrier: str
    workstation: str
    step: str
    strategy: str
    score: float
    """What the strategy minimised: metres for `nearest`, seconds for `shortest-wait`."""


class WorkstationUnavailable(Event, frozen=True, kw_only=True):
    """No workstation of the requested types has room in its queue; the carrier asks again."""

    topic: ClassVar[str] = "/production/workstation_unavailable"

    carrier: str
    types: tuple[str, ...]


class QueueAssigned(Event, frozen=True, kw_only=True):
    """A workstation registered a carrier and gave it a queue point."""

    topic: ClassVar[str] = "/production/queue_assigned"

    carrier: str
    workstation: str
    slot: NonNegInt
    x: float
    y: float
    theta: float


class QueueMoved(Event, frozen=True, kw_only=True):
    """A dynamic queue point moved (report 3.5): its carrier, if any, follows it."""

    topic: ClassVar[str] = "/production/queue_moved"

    workstation: str
    slot: NonNegInt
    x: float
    y: float
    theta: float


class QueueReleased(Event, frozen=True, kw_only=True):
    """A workstation freed a carrier's queue point (it exited, or its heartbeat stopped)."""

    topic: ClassVar[str] = "/production/queue_released"

    carrier: str
    workstation: str
    slot: NonNegInt
    reason: str


class CarrierReady(Event, frozen=True, kw_only=True):
    """A queued carrier is within 1 m of its queue point and can be called in."""

    topic: ClassVar[str] = "/production/carrier_ready"

    carrier: str
    workstation: str


class CarrierCalled(Event, frozen=True, kw_only=True):
    """A workstation called a carrier in: it leaves its queue point for the entry."""

    topic: ClassVar[str] = "/production/carrier_called"

    carrier: str
    workstation: str


class CarrierArrived(Event, frozen=True, kw_only=True):
    """A carrier reached a pose of its workstation: `processing` or `exit`."""

    topic: ClassVar[str] = "/production/carrier_arrived"

    carrier: str
    workstation: str
    at: str


class ProcessingStarted(Event, frozen=True, kw_only=True):
    """A workstation started processing the product on a carrier."""

    topic: ClassVar[str] = "/production/processing_started"

    carrier: str
    workstation: str
    step: str


class ProcessingDone(Event, frozen=True, kw_only=True):
    """A workstation finished its step; the carrier may exit."""

    topic: ClassVar[str] = "/production/processing_done"

    carrier: str
    workstation: str
    step: str


class TaskCompleted(Event, frozen=True, kw_only=True):
    """A carrier finished the last step of its product."""

    topic: ClassVar[str] = "/production/task_completed"

    carrier: str
    task_id: NonNegInt
    variant: str
    steps: tuple[str, ...]
    """The steps in the order they were done."""


class TaskAborted(Event, frozen=True, kw_only=True):
    """A carrier dropped its task (its ERROR state, report 3.3.1)."""

    topic: ClassVar[str] = "/production/task_aborted"

    carrier: str
    task_id: NonNegInt
    variant: str
    reason: str

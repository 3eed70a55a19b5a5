"""The task allocator (report 4.4.2) and the workstation allocator (report 4.4.3).

The task allocator hands the four product variants out in a fixed cycle,
every 10 s, one task to each carrier that is ready for one (sorted by id,
so the order is the same on every run); with a scenario's order stream
(`spice.production.orders`) it hands out the orders that have arrived
instead, oldest first, and logs each arrival.

The workstation allocator answers a carrier's request for a workstation of
some types. Two strategies:

- `nearest` (the report's greedy choice): the workstation whose centre is
  closest to the carrier, straight-line distance;
- `shortest-wait`: the least expected time until the carrier could be
  processed: carriers already registered there times the processing time,
  plus the straight-line travel time at the carriers' top speed.

Either only considers registered, live workstations with a free queue point
(a workstation holds a carrier's point from registration until it exits,
report 4.5.2). With none, the carrier is told so and its request waits: the
allocator answers waiting requests first come, first served as soon as a
queue point frees, instead of being polled. Ties go to the smaller id.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from spice.events import (
    AgentLost,
    OrderReceived,
    QueueReleased,
    Registered,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
    WorkstationAssigned,
    WorkstationRequested,
    WorkstationUnavailable,
)
from spice.kernel.choices import ALLOCATORS
from spice.kernel.component import Component, Emitted, applies, reacts
from spice.production.orders import OrderStream
from spice.production.products import VARIANTS, variant

__all__ = ["ALLOCATORS", "TASK_PERIOD_NS", "Station", "TaskAllocator", "WorkstationAllocator"]

TASK_PERIOD_NS = 10_000_000_000
#: Straight-line speed the `shortest-wait` strategy assumes (the PolyBot's top speed).
TRAVEL_SPEED = 0.4


class TaskAllocator(Component):
    """Every 10 s, give each carrier that is READY_FOR_TASK the next product variant."""

    name = "task_allocator"

    def __init__(
        self,
        *,
        fourth_ends_early: bool = False,
        orders: OrderStream | None = None,
        seed: int = 0,
        period_ns: int = 100_000_000,
        redo_lost: bool = False,
    ) -> None:
        """`fourth_ends_early`: the lab's bug, the fourth variant without its last step.
        `orders`: hand out the orders of this stream (drawn from `seed`, arriving on
        control periods of `period_ns`) instead of cycling the variants. `redo_lost`:
        a lost carrier's task is handed to the next ready carrier, from its first step
        (a live run's robots; the report's system wrote it off)."""
        self.fourth_ends_early = fourth_ends_early
        self.redo_lost = redo_lost
        self.redo: list[tuple[int, str]] = []
        """(task id, variant) of lost carriers' tasks waiting for another carrier."""
        self.orders = orders
        self.period_ns = period_ns
        self._draws = None if orders is None else orders.source(seed)
        self.received = 0
        """How many orders have arrived."""
        self.due_ns = 0
        """When the next order arrives."""
        if orders is not None and self._draws is not None:
            self.due_ns = orders.arrival_gap_ns(self._draws, 0, period_ns)
        self.pending: list[tuple[int, str]] = []
        """(order id, variant) of the orders no carrier has taken yet, oldest first."""
        self.states: dict[str, str] = {}
        self.carriers: set[str] = set()
        self.next_task = 0
        self.tasks: dict[str, tuple[int, str]] = {}
        """Carrier -> (task id, variant) of the task it is making."""

    @applies
    def _registered(self, event: Registered) -> None:
        if event.kind == "carrier":
            self.carriers.add(event.agent)

    @applies
    def _lost(self, event: AgentLost) -> None:
        self.carriers.discard(event.agent)

    @applies
    def _state(self, event: StateChanged) -> None:
        self.states[event.source] = event.new

    @applies
    def _order(self, event: OrderReceived) -> None:
        assert self.orders is not None and self._draws is not None
        self.pending.append((event.order_id, event.variant))
        self.received = event.order_id + 1
        self.due_ns += self.orders.arrival_gap_ns(self._draws, self.received, self.period_ns)

    @applies
    def _assigned(self, event: TaskAssigned) -> None:
        if self.orders is not None:
            self.pending = [o for o in self.pending if o[0] != event.task_id]
        self.next_task = max(self.next_task, event.task_id + 1)
        self.redo = [t for t in self.redo if t[0] != event.task_id]
        # Until the carrier's own state change arrives it is no longer ready.
        self.states[event.carrier] = "TASK_ASSIGNED"
        self.tasks[event.carrier] = (event.task_id, event.variant)

    @applies
    def _ended(self, event: TaskCompleted | TaskAborted) -> None:
        self.tasks.pop(event.carrier, None)
        if self.redo_lost and isinstance(event, TaskAborted) and event.source == self.name:
            if self.orders is None:
                self.redo.append((event.task_id, event.variant))
            else:  # back among the orders waiting, in its place by age
                self.pending = sorted([*self.pending, (event.task_id, event.variant)])

    @reacts
    def _write_off(self, event: AgentLost) -> Emitted:
        """A carrier the swarm manager lost takes its product with it: the task is aborted
        (report 4.4.1), not left assigned to a carrier that may never come back."""
        task = self.tasks.get(event.agent)
        if task is None:
            return ()
        silent = event.silent_ns / 1e9
        return (
            TaskAborted(t_ns=event.t_ns, source=self.name, carrier=event.agent, task_id=task[0],
                        variant=task[1], reason=f"carrier lost: no heartbeat for {silent:.1f} s"),
        )  # fmt: skip

    def tick(self, t_ns: int) -> Emitted:
        """On the 10 s timer, one task per ready carrier (with an order stream: the orders
        that have arrived, oldest first); an order's arrival when it is due."""
        if self.orders is not None:
            return self._orders_tick(t_ns)
        if t_ns % TASK_PERIOD_NS:
            return ()
        out = []
        task_id = self.next_task
        redo = iter(self.redo)
        for carrier in sorted(self.carriers):
            if self.states.get(carrier) == "READY_FOR_TASK":
                again = next(redo, None)  # a lost carrier's task first, oldest first
                this = task_id if again is None else again[0]
                name, stages = variant(this, fourth_ends_early=self.fourth_ends_early)
                out.append(
                    TaskAssigned(
                        t_ns=t_ns,
                        source=self.name,
                        carrier=carrier,
                        task_id=this,
                        variant=name,
                        stages=stages,
                    )
                )
                if again is None:
                    task_id += 1
        return out

    def _orders_tick(self, t_ns: int) -> Emitted:
        out: list[OrderReceived | TaskAssigned] = []
        if t_ns >= self.due_ns:
            assert self.orders is not None and self._draws is not None
            name = self.orders.variant_of(self._draws, self.received)
            out.append(
                OrderReceived(t_ns=t_ns, source=self.name, order_id=self.received, variant=name)
            )
        if t_ns % TASK_PERIOD_NS:
            return out
        ready = [c for c in sorted(self.carriers) if self.states.get(c) == "READY_FOR_TASK"]
        names = list(VARIANTS)
        for carrier, (order_id, name) in zip(ready, self.pending, strict=False):
            _, stages = variant(names.index(name), fourth_ends_early=self.fourth_ends_early)
            out.append(
                TaskAssigned(t_ns=t_ns, source=self.name, carrier=carrier, task_id=order_id,
                             variant=name, stages=stages)
            )  # fmt: skip
        return out


@dataclass(frozen=True, slots=True)
class Station:
    """What the workstation allocator knows of a workstation from the scenario."""

    id: str
    type: str
    x: float
    y: float
    processing_s: float
    capacity: int


class WorkstationAllocator(Component):
    """Choose a workstation for a carrier's next step with the run's strategy."""

    name = "workstation_allocator"

    def __init__(self, stations: Sequence[Station], strategy: str = "nearest") -> None:
        if strategy not in ALLOCATORS:
            raise ValueError(f"allocator {strategy!r} is not one of {', '.join(ALLOCATORS)}")
        self.strategy = strategy
        self.stations = {s.id: s for s in sorted(stations, key=lambda s: s.id)}
        self.live: set[str] = set()
        self.load: dict[str, int] = {s: 0 for s in self.stations}
        self.requests: dict[str, WorkstationRequested] = {}
        self.waiting: list[str] = []
        """Carriers told no workstation had room, in the order they asked."""

    @applies
    def _registered(self, event: Registered) -> None:
        if event.agent in self.stations:
            self.live.add(event.agent)

    @applies
    def _lost(self, event: AgentLost) -> None:
        self.live.discard(event.agent)

    @applies
    def _asked(self, event: WorkstationRequested) -> None:
        self.requests[event.carrier] = event

    @applies
    def _wait(self, event: WorkstationUnavailable) -> None:
        if event.carrier not in self.waiting:
            self.waiting.append(event.carrier)

    @applies
    def _assigned(self, event: WorkstationAssigned) -> None:
        self.load[event.workstation] += 1
        self.requests.pop(event.carrier, None)
        if event.carrier in self.waiting:
            self.waiting.remove(event.carrier)

    @applies
    def _gave_up(self, event: StateChanged) -> None:
        # A waiting carrier that errs or restarts no longer wants its answer.
        if event.source in self.requests and event.new != "FIND_WORKSTATION":
            del self.requests[event.source]
            if event.source in self.waiting:
                self.waiting.remove(event.source)

    @applies
    def _released(self, event: QueueReleased) -> None:
        self.load[event.workstation] -= 1

    @reacts
    def _choose(self, event: WorkstationRequested) -> Emitted:
        assigned = self._assign(event)
        if assigned is not None:
            return (assigned,)
        return (
            WorkstationUnavailable(
                t_ns=event.t_ns, source=self.name, carrier=event.carrier, types=event.types
            ),
        )

    @reacts
    def _serve_waiting(self, event: QueueReleased | Registered | WorkstationAssigned) -> Emitted:
        """Room may have freed: answer the first waiting request that now fits.

        One answer per reaction, so the next is chosen with this one's load
        counted; the `WorkstationAssigned` it causes serves the next.
        """
        for carrier in self.waiting:
            request = self.requests[carrier]
            assigned = self._assign(request, event.t_ns)
            if assigned is not None:
                return (assigned,)
        return ()

    def _assign(
        self, event: WorkstationRequested, t_ns: int | None = None
    ) -> WorkstationAssigned | None:
        best: tuple[float, str] | None = None
        for station in self.stations.values():
            if (
                station.type in event.types
                and station.id in self.live
                and self.load[station.id] < station.capacity
            ):
                score = self._score(station, event.x, event.y)
                if best is None or score < best[0]:
                    best = (score, station.id)
        if best is None:
            return None
        score, chosen = best
        return WorkstationAssigned(
            t_ns=event.t_ns if t_ns is None else t_ns,
            source=self.name,
            carrier=event.carrier,
            workstation=chosen,
            step=self.stations[chosen].type,
            strategy=self.strategy,
            score=score,
        )

    def _score(self, station: Station, x: float, y: float) -> float:
        distance = math.hypot(station.x - x, station.y - y)
        if self.strategy == "nearest":
            return distance
        return self.load[station.id] * station.processing_s + distance / TRAVEL_SPEED

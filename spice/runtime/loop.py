"""The run loop: owns the run clock, the order of delivery and the log.

Each control period the loop delivers the inputs due, then calls every
component's `tick` in the fixed component order. Every event emitted is
logged and folded into every component that applies its type at once, then
offered to every component that reacts to it, breadth first. Nothing else
orders events, so a run is a function of its components, inputs and seed,
and the state behind every decision is the fold of the log up to it.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from spice.errors import SpiceError
from spice.events import Event
from spice.runtime.component import Component, Emitted

__all__ = ["CascadeError", "Loop", "Pace"]

_CASCADE_LIMIT = 100_000

_Reactors = tuple[Callable[[Event], Emitted], ...]
_Handlers = tuple[tuple[Callable[[Event], None], ...], _Reactors]
"""An event type's `apply` handlers and its `react` handlers, in component order."""


class CascadeError(SpiceError):
    """Components kept emitting events in reply to each other within one period."""


@dataclass(frozen=True)
class Pace:
    """How run time relates to wall time: `fast` (as fast as possible) or `realtime`."""

    realtime: bool = False
    sleep: Callable[[float], None] = time.sleep
    clock: Callable[[], float] = time.monotonic


class Loop:
    """Run components over time, sending every event to `sink` (the log writer)."""

    def __init__(
        self,
        components: Sequence[Component],
        sink: Callable[[Event], None],
        *,
        period_ns: int,
        pace: Pace | None = None,
    ) -> None:
        self.components = tuple(components)
        self.period_ns = period_ns
        self.now_ns = 0
        self._sink = sink
        self._pace = pace or Pace()
        self._appliers: dict[type[Event], list[Callable[[Event], None]]] = {}
        self._reactors: dict[type[Event], list[Callable[[Event], Emitted]]] = {}
        for component in self.components:
            for t, handlers in component.appliers().items():
                self._appliers.setdefault(t, []).extend(handlers)
            for t, reactors in component.reactors().items():
                self._reactors.setdefault(t, []).extend(reactors)
        # Built once, because a run delivers hundreds of thousands of events and
        # ticks every component thousands of times: one dict lookup per event
        # gives both its appliers and its reactors, and components that keep
        # the default (empty) `tick` are not called each period at all.
        self._dispatch: dict[type[Event], _Handlers] = {
            t: (tuple(self._appliers.get(t, ())), tuple(self._reactors.get(t, ())))
            for t in (*self._appliers, *self._reactors)
        }
        self._ticks: tuple[Callable[[int], Emitted], ...] = tuple(
            c.tick for c in self.components if type(c).tick is not Component.tick
        )
        self.stopped = False

    @property
    def appliers(self) -> dict[type[Event], list[Callable[[Event], None]]]:
        """Every component's `apply` handlers by event type, in component order."""
        return self._appliers

    def emit(self, events: Iterable[Event]) -> None:
        """Log and fold events at once, then let components react, breadth first.

        Every event is logged and folded into every component the moment it
        is emitted, so the state any decision sees is exactly the fold of the
        log written so far (what a replay rebuilds); reactions run afterwards
        in emission order, and their events are treated the same way.
        """
        pending: deque[tuple[Event, _Reactors]] = deque()
        self._record(events, pending)
        handled = 0
        while pending:
            event, reactors = pending.popleft()
            for react in reactors:
                emitted = react(event)
                if emitted:
                    self._record(emitted, pending)
            handled += 1  # a runaway cascade is of events something reacts to
            if handled > _CASCADE_LIMIT:
                raise CascadeError(
                    f"more than {_CASCADE_LIMIT} events in one period at t_ns={self.now_ns}, "
                    f"last {type(event).__name__}; components are answering each other without end"
                )

    def _record(
        self,
        events: Iterable[Event],
        pending: deque[tuple[Event, _Reactors]],
    ) -> None:
        """Log and fold `events`; queue those some component reacts to."""
        dispatch, sink = self._dispatch, self._sink
        for event in events:
            sink(event)
            handlers = dispatch.get(type(event))
            if handlers is None:
                continue
            appliers, reactors = handlers
            for apply in appliers:
                apply(event)
            # Most events (every Pose) have no reactor: not queueing them keeps
            # the reaction order of the others and saves a queue round trip.
            if reactors:
                pending.append((event, reactors))

    def step(self, inputs: Iterable[Event] = ()) -> None:
        """One control period at `now_ns`: inputs first, then each component's tick."""
        if inputs:
            self.emit(inputs)
        now_ns = self.now_ns
        for tick in self._ticks:
            emitted = tick(now_ns)
            if emitted:
                self.emit(emitted)

    def run(
        self,
        until_ns: Callable[[], int],
        inputs: Callable[[int], Sequence[Event]] = lambda t: (),
        progress: Callable[[int], None] | None = None,
    ) -> None:
        """Step from the current time while `now_ns < until_ns()`.

        `until_ns` is re-read every period, so a component may set the end
        (the protocol's 10 minutes start once every carrier has joined).
        """
        started = self._pace.clock()
        while not self.stopped and self.now_ns < until_ns():
            if self._pace.realtime:
                ahead = self.now_ns / 1e9 - (self._pace.clock() - started)
                if ahead > 0:
                    self._pace.sleep(ahead)
            self.step(inputs(self.now_ns))
            if progress is not None:
                progress(self.now_ns)
            self.now_ns += self.period_ns

"""The run loop: owns the run clock, the order of delivery and the log.

Each control period the loop delivers the inputs due, then calls every
component's `tick` in the fixed component order; every event emitted is
logged, folded into every component that applies its type, then offered to
every component that reacts to it, breadth first. Nothing else orders events,
so a run is a function of its components, inputs and seed.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

from spice.errors import SpiceError
from spice.events import Event
from spice.runtime.component import Component, Emitted

__all__ = ["CascadeError", "Loop", "Pace"]

_CASCADE_LIMIT = 100_000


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
        self.stopped = False

    def emit(self, events: Iterable[Event]) -> None:
        """Log, fold and react to events, and to everything they cause, breadth first."""
        queue: deque[Event] = deque(events)
        appliers, reactors, sink = self._appliers, self._reactors, self._sink
        handled = 0
        while queue:
            event = queue.popleft()
            sink(event)
            kind = type(event)
            for apply in appliers.get(kind, ()):
                apply(event)
            for react in reactors.get(kind, ()):
                queue.extend(react(event))
            handled += 1
            if handled > _CASCADE_LIMIT:
                raise CascadeError(
                    f"more than {_CASCADE_LIMIT} events in one period at t_ns={self.now_ns}, "
                    f"last {kind.__name__}; components are answering each other without end"
                )

    def step(self, inputs: Iterable[Event] = ()) -> None:
        """One control period at `now_ns`: inputs first, then each component's tick."""
        self.emit(inputs)
        for component in self.components:
            emitted = component.tick(self.now_ns)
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

    def times(self, until_ns: int) -> Iterator[int]:
        """The period start times from now until `until_ns` (exclusive)."""
        return iter(range(self.now_ns, until_ns, self.period_ns))

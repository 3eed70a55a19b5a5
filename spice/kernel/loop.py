"""The run loop: owns the run clock, the order of delivery and the sink.

Each control period the loop delivers the inputs due, then calls every
component's `tick` in the fixed component order. Every event emitted is
sent to the sink (the log writer, or a replay's checker) and folded into
every component that applies its type at once (`Projection.fold`), then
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
from spice.kernel.component import Component, Emitted
from spice.kernel.fold import Pending, Projection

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
    """Run components over time, sending every event to `sink`."""

    def __init__(
        self,
        components: Sequence[Component],
        sink: Callable[[Event], None],
        *,
        period_ns: int,
        pace: Pace | None = None,
        now_ns: int = 0,
    ) -> None:
        self.components = tuple(components)
        self.projection = Projection(self.components)
        self.period_ns = period_ns
        self.now_ns = now_ns
        self._sink = sink
        self._pace = pace or Pace()
        # Components that keep the default (empty) `tick` are not called each period.
        self._ticks: tuple[Callable[[int], Emitted], ...] = tuple(
            c.tick for c in self.components if type(c).tick is not Component.tick
        )
        self.stopped = False

    def emit(self, events: Iterable[Event]) -> None:
        """Log and fold events at once, then let components react, breadth first.

        Every event is logged and folded into every component the moment it
        is emitted, so the state any decision sees is exactly the fold of the
        log written so far (what a replay rebuilds); reactions run afterwards
        in emission order, and their events are treated the same way.
        """
        pending: Pending = deque()
        fold, sink = self.projection.fold, self._sink
        fold(events, sink, pending)
        handled = 0
        while pending:
            event, reactors = pending.popleft()
            for react in reactors:
                emitted = react(event)
                if emitted:
                    fold(emitted, sink, pending)
            handled += 1  # a runaway cascade is of events something reacts to
            if handled > _CASCADE_LIMIT:
                raise CascadeError(
                    f"more than {_CASCADE_LIMIT} events in one period at t_ns={self.now_ns}, "
                    f"last {type(event).__name__}; components are answering each other without end"
                )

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

    def resume_after(self, t_ns: int) -> None:
        """Position the clock at the first period after `t_ns` (a fold up to it is done)."""
        self.now_ns = (t_ns // self.period_ns + 1) * self.period_ns

    def resume_at(self, t_ns: int) -> None:
        """Position the clock at the first period at or after `t_ns`."""
        self.now_ns = -(-t_ns // self.period_ns) * self.period_ns

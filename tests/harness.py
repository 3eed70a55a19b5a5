"""Drive a few components through the real run loop and collect what they emit."""

from __future__ import annotations

from collections.abc import Sequence

from spice.events import Event
from spice.kernel.component import Component
from spice.kernel.loop import Loop


class Harness:
    """A loop over `components` whose log is a list."""

    def __init__(self, components: Sequence[Component], period_ns: int = 100_000_000) -> None:
        self.log: list[Event] = []
        self.loop = Loop(components, self.log.append, period_ns=period_ns)

    def emit(self, *events: Event) -> list[Event]:
        """Deliver events now; what they caused."""
        start = len(self.log)
        self.loop.emit(events)
        return self.log[start + len(events) :]

    def run_until(self, t_ns: int) -> list[Event]:
        """Tick until `t_ns` (exclusive); everything logged meanwhile."""
        start = len(self.log)
        self.loop.run(lambda: t_ns)
        return self.log[start:]

    def of(self, kind: type[Event]) -> list[Event]:
        """Every logged event of one type."""
        return [e for e in self.log if isinstance(e, kind)]

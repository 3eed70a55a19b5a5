"""The one fold: events applied to components, the same way everywhere.

A live run, a replay, a fork, a snapshot and `spice state` all rebuild state
by this projection: every event is given to the `apply` handlers of its type,
in component order. The loop uses it with a sink (the log, or a replay's
checker) and a queue of reactions; a replay or a seek uses it bare. There is
no other copy of the fold, so what a replay rebuilds is what the run had.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Sequence

from spice.events import Event
from spice.kernel.component import Component, Emitted

__all__ = ["Pending", "Projection", "project"]

Reactors = tuple[Callable[[Event], Emitted], ...]
Pending = deque[tuple[Event, Reactors]]
"""Events some component reacts to, with those reactors, in the order they were folded."""
_Handlers = tuple[tuple[Callable[[Event], None], ...], Reactors]


class Projection:
    """The fold of events into `components`, and who reacts to each event type."""

    def __init__(self, components: Sequence[Component]) -> None:
        self.components = tuple(components)
        appliers: dict[type[Event], list[Callable[[Event], None]]] = {}
        reactors: dict[type[Event], list[Callable[[Event], Emitted]]] = {}
        for component in self.components:
            for t, handlers in component.appliers().items():
                appliers.setdefault(t, []).extend(handlers)
            for t, reacting in component.reactors().items():
                reactors.setdefault(t, []).extend(reacting)
        # One dict lookup per event gives both its appliers and its reactors:
        # a run folds hundreds of thousands of events.
        self._dispatch: dict[type[Event], _Handlers] = {
            t: (tuple(appliers.get(t, ())), tuple(reactors.get(t, ())))
            for t in (*appliers, *reactors)
        }

    def fold(
        self,
        events: Iterable[Event],
        sink: Callable[[Event], None] | None = None,
        pending: Pending | None = None,
    ) -> None:
        """Apply `events` in order; each goes to `sink` first, if given.

        With `pending`, every event some component reacts to is queued there
        with its reactors (the loop's breadth-first reactions); events nobody
        reacts to (every Pose) are not queued at all.
        """
        dispatch = self._dispatch
        for event in events:
            if sink is not None:
                sink(event)
            handlers = dispatch.get(type(event))
            if handlers is None:
                continue
            appliers, reactors = handlers
            for apply in appliers:
                apply(event)
            if reactors and pending is not None:
                pending.append((event, reactors))

    def latest_wins(self, kind: type[Event]) -> bool:
        """Whether folding only the last event of `kind` per carrier gives the same state.

        True when every component's `apply` handlers of `kind` are declared
        `latest_wins` (they only overwrite, and no applier reads what they set).
        """
        return all(c.latest_wins(kind) for c in self.components)


def project(components: Sequence[Component], events: Iterable[Event]) -> Sequence[Component]:
    """Fold `events` into `components` (in place) and return them."""
    Projection(components).fold(events)
    return components

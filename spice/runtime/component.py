"""The shape every part of the live system has: a deterministic reducer over events.

A component folds events into its own state (`apply`) and reacts to events
and to the clock with the events it emits (`react`, `tick`). It does no I/O,
reads no wall clock and draws no global randomness, so the same events in the
same order give the same state and the same decisions.

Handlers are declared per event type with the `applies` and `reacts`
decorators; the loop delivers each event only to the components that declared
a handler for its type, in the order the components were given.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar, TypeVar

from spice.events import Event

__all__ = ["Component", "applies", "reacts"]

_F = TypeVar("_F", bound=Callable[..., Any])

Emitted = Sequence[Event]


def applies(*types: type[Event]) -> Callable[[_F], _F]:
    """Mark a method `(self, event) -> None` as folding these event types into state."""

    def mark(method: _F) -> _F:
        method._spice_applies = types  # type: ignore[attr-defined]
        return method

    return mark


def reacts(*types: type[Event]) -> Callable[[_F], _F]:
    """Mark a method `(self, event) -> Sequence[Event]` as reacting to these event types."""

    def mark(method: _F) -> _F:
        method._spice_reacts = types  # type: ignore[attr-defined]
        return method

    return mark


class Component:
    """Base of the live system's components.

    `apply` handlers run for every event of their types before any `react`
    handler sees it, so every component reacts to a state that already
    includes the event. `tick(t_ns)` is called once per control period.
    """

    name: ClassVar[str] = "component"
    _appliers: ClassVar[dict[type[Event], tuple[str, ...]]]
    _reactors: ClassVar[dict[type[Event], tuple[str, ...]]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        appliers: dict[type[Event], list[str]] = {}
        reactors: dict[type[Event], list[str]] = {}
        for klass in reversed(cls.__mro__):
            for attr, value in vars(klass).items():
                for t in getattr(value, "_spice_applies", ()):
                    appliers.setdefault(t, []).append(attr)
                for t in getattr(value, "_spice_reacts", ()):
                    reactors.setdefault(t, []).append(attr)
        cls._appliers = {t: tuple(dict.fromkeys(m)) for t, m in appliers.items()}
        cls._reactors = {t: tuple(dict.fromkeys(m)) for t, m in reactors.items()}

    def tick(self, t_ns: int) -> Emitted:
        """React to the clock; the default does nothing."""
        return ()

    def appliers(self) -> dict[type[Event], list[Callable[[Event], None]]]:
        """Bound `apply` handlers by event type."""
        return {t: [getattr(self, m) for m in ms] for t, ms in self._appliers.items()}

    def reactors(self) -> dict[type[Event], list[Callable[[Event], Emitted]]]:
        """Bound `react` handlers by event type."""
        return {t: [getattr(self, m) for m in ms] for t, ms in self._reactors.items()}

    def apply(self, event: Event) -> None:
        """Fold one event into this component's state (all its handlers for the type)."""
        for method in self._appliers.get(type(event), ()):
            getattr(self, method)(event)

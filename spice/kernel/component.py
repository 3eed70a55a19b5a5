"""The shape every part of the live system has: a deterministic reducer over events.

A component folds events into its own state (`apply` handlers) and reacts to
events and to the clock with the events it emits (`react` handlers, `tick`).
It does no I/O, reads no wall clock and draws no global randomness, so the
same events in the same order give the same state and the same decisions.

Only `apply` handlers change state. A `react` handler or `tick` may update a
*memo*: an attribute named in `memos` that caches what could be worked out
again from the state (a due time, a watch list, a noise block), and that
`forget()` can drop without changing any decision. `tests/kernel` checks
both rules on whole runs of every strategy.

Handlers are declared by their event parameter's annotation:

    @applies
    def _pose(self, event: Pose) -> None: ...

    @reacts
    def _enter(self, event: CarrierCalled | QueueReleased) -> Emitted: ...

The decorator reads the annotation (a union declares several types), so the
handler is typed by what it receives and the loop delivers each event only to
the components that declared a handler for its type, in the order the
components were given.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, TypeVar, overload

from spice.events import Event

__all__ = ["Component", "Emitted", "applies", "event_types", "reacts"]

_F = TypeVar("_F", bound=Callable[..., Any])

Emitted = Sequence[Event]
"""What a `react` handler or `tick` returns: the events it emits, in order."""

_APPLIES = "_spice_applies"
_REACTS = "_spice_reacts"
_LATEST = "_spice_latest_wins"


def event_types(method: Callable[..., Any]) -> tuple[type[Event], ...]:
    """The event types a handler's event parameter (its second) is annotated with.

    TypeError naming the method when it has no such annotation, or one that
    is not an event type or a union of event types.
    """
    where = getattr(method, "__qualname__", repr(method))
    code = method.__code__
    names = [n for n in code.co_varnames[: code.co_argcount] if n != "self"]
    raw = method.__annotations__.get(names[0]) if names else None
    if raw is None:
        raise TypeError(f"{where}: annotate the event parameter with the event type it handles")
    try:
        # Only this one annotation: the others (the return type) may name what
        # the module imports for type checking alone.
        hint = eval(raw, method.__globals__) if isinstance(raw, str) else raw
    except NameError as err:
        raise TypeError(f"{where}: cannot resolve the event annotation {raw!r} ({err})") from None
    union = isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union
    members = typing.get_args(hint) if union else (hint,)
    for member in members:
        if not (isinstance(member, type) and issubclass(member, Event) and member is not Event):
            raise TypeError(
                f"{where}: its event parameter is annotated {hint!r}; "
                "expected an event type or a union of event types"
            )
    return tuple(members)


@overload
def applies(method: _F, /) -> _F: ...
@overload
def applies(*, latest_wins: bool = False) -> Callable[[_F], _F]: ...


def applies(method: Any = None, /, *, latest_wins: bool = False) -> Any:
    """Mark a method `(self, event: T) -> None` as folding events of type T into state.

    `latest_wins=True` promises that a later event of the same type for the
    same carrier overwrites whatever this one set, and that no handler reads
    it (a `Pose` applier that only stores the position): a fold may then skip
    every such event but the last (`Projection.latest_wins`).
    """

    def mark(m: _F) -> _F:
        setattr(m, _APPLIES, event_types(m))
        setattr(m, _LATEST, latest_wins)
        return m

    return mark if method is None else mark(method)


def reacts(method: _F, /) -> _F:
    """Mark a method `(self, event: T) -> Emitted` as reacting to events of type T."""
    setattr(method, _REACTS, event_types(method))
    return method


class Component:
    """Base of the live system's components.

    `apply` handlers run for every event of their types before any `react`
    handler sees it, so every component reacts to a state that already
    includes the event. `tick(t_ns)` is called once per control period.
    """

    name: ClassVar[str] = "component"
    memos: ClassVar[tuple[str, ...]] = ()
    """Attributes that cache what the state determines; `forget` drops them."""
    _appliers: ClassVar[dict[type[Event], tuple[str, ...]]]
    _reactors: ClassVar[dict[type[Event], tuple[str, ...]]]
    _latest: ClassVar[frozenset[str]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        appliers: dict[type[Event], list[str]] = {}
        reactors: dict[type[Event], list[str]] = {}
        latest: set[str] = set()
        for klass in reversed(cls.__mro__):
            for attr, value in vars(klass).items():
                for t in getattr(value, _APPLIES, ()):
                    appliers.setdefault(t, []).append(attr)
                for t in getattr(value, _REACTS, ()):
                    reactors.setdefault(t, []).append(attr)
                if getattr(value, _LATEST, False):
                    latest.add(attr)
        cls._appliers = {t: tuple(dict.fromkeys(m)) for t, m in appliers.items()}
        cls._reactors = {t: tuple(dict.fromkeys(m)) for t, m in reactors.items()}
        cls._latest = frozenset(latest)

    def tick(self, t_ns: int) -> Emitted:
        """React to the clock; the default does nothing."""
        return ()

    def forget(self) -> None:
        """Drop the memos, as if they had never been worked out; the default has none."""

    def appliers(self) -> dict[type[Event], list[Callable[[Event], None]]]:
        """Bound `apply` handlers by event type."""
        return {t: [getattr(self, m) for m in ms] for t, ms in self._appliers.items()}

    def reactors(self) -> dict[type[Event], list[Callable[[Event], Emitted]]]:
        """Bound `react` handlers by event type."""
        return {t: [getattr(self, m) for m in ms] for t, ms in self._reactors.items()}

    def latest_wins(self, kind: type[Event]) -> bool:
        """Whether every `apply` handler of this component for `kind` is `latest_wins`."""
        return all(m in self._latest for m in self._appliers.get(kind, ()))

    def state(self) -> dict[str, Any]:
        """The component's state: its attributes but the memos (what snapshots compare)."""
        return {k: v for k, v in vars(self).items() if k not in self.memos}

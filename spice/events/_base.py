"""The event base class and the catalog every event type registers in."""

from __future__ import annotations

import re
from typing import Annotated, Any, ClassVar

import msgspec

__all__ = ["CATALOG", "MAX_SECONDS", "Event", "EventType", "NonNegInt", "event_type"]

#: Integer nanoseconds of the run clock; MCAP log times are unsigned.
NonNegInt = Annotated[int, msgspec.Meta(ge=0)]
#: The longest time, s, that a run, an option or a scenario may name: about 31 years, so
#: that every time is an integer count of nanoseconds well inside 64 bits.
MAX_SECONDS = 1e9

_TOPIC = re.compile(r"^/(?P<area>[a-z][a-z0-9_]*)/[a-z][a-z0-9_/]*$")


class Event(msgspec.Struct, frozen=True, kw_only=True, gc=False):
    """A frozen, typed record of something that happened in a run.

    Subclasses name their MCAP topic in the class variable `topic`
    (``/area/name``) and declare their fields keyword-only
    (``class Pose(Event, frozen=True, kw_only=True)``), so the two common fields come first.
    The JSON Schema of each type is derived from its annotations
    (`spice.events.json_schema`), never written by hand.

    Events are not tracked by the garbage collector (`gc=False`): they are
    frozen and hold only scalars, strings and tuples of such, so they can
    form no reference cycle, and a run's log is hundreds of thousands of
    them, which every collection of the oldest generation would walk.
    """

    topic: ClassVar[str]
    schema_name: ClassVar[str]

    t_ns: NonNegInt
    """Time of the event on the run clock, integer nanoseconds."""
    source: str
    """Id of the component that emitted the event."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "topic" not in cls.__dict__:
            return
        match = _TOPIC.match(cls.topic)
        if match is None:
            raise TypeError(f"{cls.__qualname__}.topic {cls.topic!r} is not of the form /area/name")
        if cls.topic in CATALOG:
            other = CATALOG[cls.topic]
            raise TypeError(f"topic {cls.topic!r} of {cls.__qualname__} is taken by {other}")
        cls.schema_name = f"spice.{match['area']}.{cls.__name__}"
        CATALOG[cls.topic] = cls


EventType = type[Event]

#: Every registered event type by its topic, in registration order.
CATALOG: dict[str, EventType] = {}


def event_type(topic: str) -> EventType | None:
    """The event type registered for `topic`, or None."""
    return CATALOG.get(topic)

"""Hypothesis strategies for any event type of the catalog, derived from its annotations."""

from __future__ import annotations

from typing import Any

import msgspec
from hypothesis import strategies as st

from spice.events import CATALOG, Event, EventType

_TEXT = st.text(max_size=20)
_FLOAT = st.floats(allow_nan=False, allow_infinity=False, width=64)


def _for(info: msgspec.inspect.Type) -> st.SearchStrategy[Any]:
    if isinstance(info, msgspec.inspect.IntType):
        low = info.ge if info.ge is not None else -(1 << 62)
        return st.integers(min_value=low, max_value=(1 << 62))
    if isinstance(info, msgspec.inspect.FloatType):
        return _FLOAT
    if isinstance(info, msgspec.inspect.StrType):
        return _TEXT
    if isinstance(info, msgspec.inspect.BoolType):
        return st.booleans()
    if isinstance(info, msgspec.inspect.BytesType):
        return st.binary(max_size=64)
    if isinstance(info, msgspec.inspect.VarTupleType):
        return st.lists(_for(info.item_type), max_size=4).map(tuple)
    if isinstance(info, msgspec.inspect.StructType):
        return _struct(info)
    raise NotImplementedError(f"no strategy for {info!r}; extend tests/strategies.py")


def _struct(info: msgspec.inspect.StructType) -> st.SearchStrategy[Any]:
    return st.builds(info.cls, **{f.name: _for(f.type) for f in info.fields})


def events_of(cls: EventType) -> st.SearchStrategy[Event]:
    """Any instance of one event type."""
    info = msgspec.inspect.type_info(cls)
    assert isinstance(info, msgspec.inspect.StructType)
    return _struct(info)


any_event: st.SearchStrategy[Event] = st.one_of([events_of(cls) for cls in CATALOG.values()])


def event_sequences(max_size: int = 60) -> st.SearchStrategy[list[Event]]:
    """Lists of catalog events in log-time order (what a writer accepts)."""
    return st.lists(any_event, max_size=max_size).map(lambda es: sorted(es, key=lambda e: e.t_ns))

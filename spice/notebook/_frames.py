"""Events of one type as a pandas DataFrame: `t_s` first, then one column per field.

The columns follow the event's annotations (`msgspec.inspect`), as the DuckDB
tables of `spice.analysis.schema` do, so a new event type needs nothing here:

- `t_s`: run time in float seconds, `t_ns / 1e9`; then every field in
  declaration order, `t_ns` and `source` included.
- `int`, `float`, `bool` fields are numpy columns (int64, float64, bool); strings,
  `Literal`s and optional fields are object columns (None where absent).
- A field that is a struct is flattened into one column per field of it, named with a dot
  (`pose.x`), the way SQL names a STRUCT's field; nested ones nest (`a.b.c`).
- Tuples stay Python tuples, and a struct inside one becomes a dict (`msgspec.to_builtins`:
  a plan's `waypoints` is `({"x": ..., "y": ...}, ...)`, the objects `spice events` prints),
  so a frame goes to Parquet or JSON as it is; `bytes` stay bytes.

Columns are built one field at a time over the whole list (`attrgetter` mapped in C, one
`numpy.array` per column): a 10-minute run's poses take milliseconds, not a Python loop
per event and field.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from operator import attrgetter
from typing import Any

import msgspec
import numpy as np
import pandas as pd  # type: ignore[import-untyped]  # no stubs installed
from msgspec import inspect as mi

from spice.events import Event, EventType

__all__ = ["frame_columns", "frame_of"]

_NS = 1e9
_DTYPES: dict[type[mi.Type], Any] = {
    mi.IntType: np.int64,
    mi.FloatType: np.float64,
    mi.BoolType: np.bool_,
}


@dataclass(frozen=True, slots=True)
class _Column:
    """One column of a frame: its name, how to read it off an event, how to store it."""

    name: str
    get: Callable[[Event], Any]
    convert: Callable[[list[Any]], Any]


def frame_columns(cls: EventType) -> list[str]:
    """The column names of `cls`'s frames, in order: `t_s`, then the (flattened) fields."""
    return ["t_s", *(c.name for c in _columns(cls))]


def frame_of(cls: EventType, events: Sequence[Event]) -> pd.DataFrame:
    """The events (all of type `cls`, in log order) as one DataFrame; see the module docstring."""
    data: dict[str, Any] = {}
    columns = _columns(cls)
    for column in columns:
        data[column.name] = column.convert(list(map(column.get, events)))
    data = {"t_s": data["t_ns"] / _NS, **data}
    return pd.DataFrame(data, columns=["t_s", *(c.name for c in columns)], copy=False)


@cache
def _columns(cls: EventType) -> tuple[_Column, ...]:
    info = mi.type_info(cls)
    assert isinstance(info, mi.StructType)
    return tuple(_flatten(info, ""))


def _flatten(info: mi.StructType, prefix: str) -> list[_Column]:
    out: list[_Column] = []
    for field in info.fields:
        name = prefix + field.name
        if isinstance(field.type, mi.StructType):
            out += _flatten(field.type, name + ".")
        else:
            out.append(_Column(name, attrgetter(name), _converter(field.type)))
    return out


def _converter(t: mi.Type) -> Callable[[list[Any]], Any]:
    """How a field's values become a column: numpy for numbers, Python objects for the rest."""
    dtype = _DTYPES.get(type(t))
    if dtype is not None:
        return lambda values: _numbers(values, dtype)
    if isinstance(t, mi.UnionType) and _is_plain(t):
        # Optional values stay objects with None: pandas would make a column of optional
        # strings its string dtype, with NaN for None.
        return lambda values: pd.Series(_objects(values), dtype=object, copy=False)
    if _is_plain(t):
        return _objects
    # Tuples, structs inside unions, dicts: plain lists and dicts, bytes kept as bytes.
    return lambda values: _objects(msgspec.to_builtins(values, builtin_types=(bytes,)))


_PLAIN = (mi.IntType, mi.FloatType, mi.BoolType, mi.StrType, mi.LiteralType, mi.BytesType,
          mi.NoneType)  # fmt: skip


def _is_plain(t: mi.Type) -> bool:
    """Values that are Python scalars as they are: strings, bytes, optional numbers."""
    if isinstance(t, mi.UnionType):
        return all(isinstance(u, _PLAIN) for u in t.types)
    return isinstance(t, _PLAIN)


def _numbers(values: list[Any], dtype: Any) -> Any:
    try:
        return np.array(values, dtype=dtype)
    except OverflowError:  # an int past 64 bits: keep it whole as a Python int
        return _objects(values)


def _objects(values: list[Any]) -> Any:
    # fromiter, not array(): a column of equal-length lists must stay a column of lists.
    return np.fromiter(values, dtype=object, count=len(values))

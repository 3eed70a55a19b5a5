"""The columns of a frame follow the event's annotations: structs flattened with dots,
tuples kept, optional values None, big integers whole."""

from __future__ import annotations

import msgspec
import numpy as np

from spice.events import Event
from spice.notebook import frame_columns, frame_of


class Inner(msgspec.Struct, frozen=True, kw_only=True):
    y: float
    tag: str


class Outer(msgspec.Struct, frozen=True, kw_only=True):
    x: int
    inner: Inner


class Sample(Event, frozen=True, kw_only=True):
    """No topic: a test-only type, not registered in the catalog."""

    where: Outer
    names: tuple[str, ...]
    note: str | None
    count: int
    ok: bool
    data: bytes
    extra: dict[str, int]


def _sample(t_ns: int, note: str | None, count: int) -> Sample:
    return Sample(
        t_ns=t_ns, source="test", where=Outer(x=t_ns, inner=Inner(y=0.5 * t_ns, tag=f"t{t_ns}")),
        names=("a", "b"), note=note, count=count, ok=t_ns % 2 == 0, data=b"\x00\x01",
        extra={"k": t_ns},
    )  # fmt: skip


COLUMNS = [
    "t_s", "t_ns", "source", "where.x", "where.inner.y", "where.inner.tag", "names", "note",
    "count", "ok", "data", "extra",
]  # fmt: skip


def test_nested_structs_are_flattened_with_dotted_names() -> None:
    assert frame_columns(Sample) == COLUMNS
    frame = frame_of(Sample, [_sample(1, "one", 3), _sample(2, None, 4)])
    assert frame.columns.tolist() == COLUMNS
    assert frame["where.x"].tolist() == [1, 2] and frame["where.x"].dtype == np.int64
    assert frame["where.inner.y"].tolist() == [0.5, 1.0]
    assert frame["where.inner.tag"].tolist() == ["t1", "t2"]


def test_other_fields_keep_their_python_values() -> None:
    frame = frame_of(Sample, [_sample(1, "one", 3), _sample(2, None, 4)])
    assert frame.names.tolist() == [("a", "b"), ("a", "b")]  # equal lengths, still tuples
    assert frame.note.tolist() == ["one", None]
    assert frame.ok.tolist() == [False, True] and frame.ok.dtype == np.bool_
    assert frame.data.tolist() == [b"\x00\x01", b"\x00\x01"]
    assert frame.extra.tolist() == [{"k": 1}, {"k": 2}]
    assert frame.t_s.tolist() == [1e-9, 2e-9]


def test_an_integer_past_64_bits_is_kept_whole() -> None:
    frame = frame_of(Sample, [_sample(1, None, 2**70), _sample(2, None, 1)])
    assert frame["count"].tolist() == [2**70, 1]


def test_no_events_give_the_columns_and_no_rows() -> None:
    frame = frame_of(Sample, [])
    assert frame.columns.tolist() == COLUMNS and len(frame) == 0
    assert frame.t_s.dtype == np.float64

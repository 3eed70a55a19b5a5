"""Splitting chunks through their message indexes gives exactly the sequential split.

The indexes are untrusted: whatever is wrong with them, a chunk's batch is the
one `split_chunk` gives (the damaged chunk is then walked record by record).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import msgspec
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.records import ChunkIndex
from mcap.writer import CompressionType, IndexType, Writer

import spice.log._file as file_module
import spice.log._indexed as indexed_module
import spice.log._stream as stream_module
from spice.events import Event, Pose, schema_bytes
from spice.log import LogReader, LogWriter
from spice.log._chunks import MessageBatch, split_chunk
from spice.log._index import IndexedChunk, split_indexed
from spice.log._records import MESSAGE_HEADER, RECORD_HEADER, Opcode, encode_message_index
from tests.strategies import event_sequences

from .test_roundtrip import poses

_NO_END = 1 << 64
_FILE_OFFSET = 4096  # where the synthetic chunks' index records pretend to be

# -- synthetic chunks: any records, their correct indexes ----------------------

_message = st.tuples(
    st.just(Opcode.MESSAGE),
    st.integers(0, 4),
    st.integers(0, 50) | st.integers(0, _NO_END - 1),
    st.binary(max_size=24),
)
_other = st.tuples(
    st.sampled_from([Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA, 0x80]),
    st.just(0),
    st.just(0),
    st.binary(max_size=12),
)
_records = st.lists(st.one_of(_message, _message, _other), max_size=25)


def build_chunk(records: list[tuple[int, int, int, bytes]]) -> tuple[bytes, list[list[int]]]:
    """A chunk's data and its index entries as [channel, log time, offset]."""
    parts, entries, at = [], [], 0
    for opcode, channel, t, payload in records:
        if opcode == Opcode.MESSAGE:
            head = MESSAGE_HEADER.pack(opcode, 22 + len(payload), channel, 0, t, t)
            entries.append([channel, t, at])
        else:
            head = RECORD_HEADER.pack(opcode, len(payload))
        parts.append(head + payload)
        at += len(head) + len(payload)
    return b"".join(parts), entries


def indexed(raw: bytes, entries: list[list[int]]) -> IndexedChunk:
    """The chunk with MessageIndex records as SPICE's writer lays them out."""
    by_channel: dict[int, list[tuple[int, int]]] = {}
    for channel, t, offset in entries:
        by_channel.setdefault(channel, []).append((t, offset))
    span, offsets = b"", {}
    for channel in sorted(by_channel):
        offsets[channel] = _FILE_OFFSET + len(span)
        span += encode_message_index(channel, by_channel[channel])
    return IndexedChunk(raw, span, _FILE_OFFSET, offsets)


def fields(batch: MessageBatch | None) -> tuple[Any, ...] | None:
    if batch is None:
        return None
    return batch.channels, batch.times, batch.payloads, batch.records


_filters = st.tuples(
    st.none() | st.sets(st.integers(0, 5)),
    st.integers(-5, 60),
    st.integers(-5, 60) | st.just(_NO_END),
)


@settings(max_examples=300)
@given(chunks=st.lists(_records, min_size=1, max_size=6), filters=_filters)
def test_correct_indexes_split_as_the_sequential_walk(
    chunks: list[list[tuple[int, int, int, bytes]]],
    filters: tuple[set[int] | None, int, int],
) -> None:
    wanted, start, end = filters
    built = [build_chunk(records) for records in chunks]
    group = [indexed(raw, entries) for raw, entries in built]
    got = list(split_indexed(group, wanted, start, end))
    for (raw, _), batch in zip(built, got, strict=True):
        expected = split_chunk(raw, wanted, start, end, "test")
        assert batch is not None  # correct indexes are always used
        assert fields(batch) == fields(expected)


def _drop(entries: list[list[int]], i: int, j: int) -> None:
    del entries[i]


def _duplicate(entries: list[list[int]], i: int, j: int) -> None:
    entries[i] = list(entries[j])
    assume(i != j)


def _swap_offsets(entries: list[list[int]], i: int, j: int) -> None:
    entries[i][2], entries[j][2] = entries[j][2], entries[i][2]
    assume(entries[i][2] != entries[j][2])


def _retime(entries: list[list[int]], i: int, j: int) -> None:
    entries[i][1] ^= 1 + j


def _rechannel(entries: list[list[int]], i: int, j: int) -> None:
    entries[i][0] = (entries[i][0] + 1 + j % 4) % 5


def _shift(entries: list[list[int]], i: int, j: int) -> None:
    entries[i][2] += j - 40  # into a header, a payload, or past the chunk
    assume(j != 40 and entries[i][2] >= 0)


def _repeat(entries: list[list[int]], i: int, j: int) -> None:
    entries.insert(j % len(entries), list(entries[i]))


def _extra(entries: list[list[int]], i: int, j: int) -> None:
    entries.append([entries[i][0], entries[i][1], entries[i][2] + j + 1])


_DAMAGE: list[Callable[[list[list[int]], int, int], None]] = [
    _drop,
    _duplicate,
    _swap_offsets,
    _retime,
    _rechannel,
    _shift,
    _repeat,
    _extra,
]


@settings(max_examples=400)
@given(
    records=_records,
    damage=st.sampled_from(_DAMAGE),
    i=st.integers(0, 100),
    j=st.integers(0, 100),
    filters=_filters,
)
def test_wrong_index_entries_never_change_the_batch(
    records: list[tuple[int, int, int, bytes]],
    damage: Callable[[list[list[int]], int, int], None],
    i: int,
    j: int,
    filters: tuple[set[int] | None, int, int],
) -> None:
    wanted, start, end = filters
    raw, entries = build_chunk(records)
    assume(entries)
    wrong = [list(e) for e in entries]
    damage(wrong, i % len(wrong), j % len(wrong) if damage is not _shift else j)
    good_raw, good_entries = build_chunk([(Opcode.MESSAGE, 1, 7, b"{}")])
    group = [indexed(raw, wrong), indexed(good_raw, good_entries)]
    got = list(split_indexed(group, wanted, start, end))
    expected = split_chunk(raw, wanted, start, end, "test")
    assert got[0] is None or fields(got[0]) == fields(expected)
    if sorted(map(tuple, wrong)) != sorted(map(tuple, entries)):
        assert got[0] is None  # a different set of entries never describes the chunk
    # A damaged chunk does not spoil the others of its group.
    assert fields(got[1]) == fields(split_chunk(good_raw, wanted, start, end, "test"))


@settings(max_examples=400)
@given(records=_records, at=st.integers(0, 10_000), value=st.integers(1, 255))
def test_damaged_index_bytes_never_change_the_batch(
    records: list[tuple[int, int, int, bytes]], at: int, value: int
) -> None:
    raw, entries = build_chunk(records)
    assume(entries)
    chunk = indexed(raw, entries)
    span = bytearray(chunk.span)
    span[at % len(span)] ^= value
    damaged = IndexedChunk(raw, bytes(span), chunk.base, chunk.offsets)
    (got,) = split_indexed([damaged], None, 0, _NO_END)
    assert got is None or fields(got) == fields(split_chunk(raw, None, 0, _NO_END, "test"))


def test_a_fake_record_inside_a_payload_is_not_taken_for_a_message() -> None:
    fake = MESSAGE_HEADER.pack(Opcode.MESSAGE, 24, 1, 0, 5, 5) + b"{}"
    raw, entries = build_chunk([(Opcode.MESSAGE, 1, 3, b"ab" + fake + b"cd")])
    inner = [1, 5, entries[0][2] + MESSAGE_HEADER.size + 2]
    (both,) = split_indexed([indexed(raw, [*entries, inner])], None, 0, _NO_END)
    (only_fake,) = split_indexed([indexed(raw, [inner])], None, 0, _NO_END)
    assert both is None and only_fake is None
    (real,) = split_indexed([indexed(raw, entries)], None, 0, _NO_END)
    assert real is not None and real.payloads == [b"ab" + fake + b"cd"]


def test_an_entry_on_a_record_that_is_not_a_message_is_refused() -> None:
    # Its bytes at the channel and time fields match the entry; only the opcode differs.
    body = struct.pack("<HIQQ", 1, 0, 5, 5) + b"{}"
    raw, entries = build_chunk([(0x80, 0, 0, body), (Opcode.MESSAGE, 1, 6, b"[]")])
    (got,) = split_indexed([indexed(raw, [[1, 5, 0], *entries])], None, 0, _NO_END)
    assert got is None
    (walked,) = split_indexed([indexed(raw, entries)], None, 0, _NO_END)
    assert fields(walked) == fields(split_chunk(raw, None, 0, _NO_END, "test"))


def test_an_index_record_claiming_more_entries_than_its_span_is_refused() -> None:
    raw, entries = build_chunk([(Opcode.MESSAGE, 1, 5, b"{}"), (Opcode.MESSAGE, 2, 6, b"{}")])
    chunk = indexed(raw, entries)
    span = bytearray(chunk.span)
    struct.pack_into("<QHI", span, 1, 6 + 16 * 1000, 1, 16 * 1000)  # the first record (channel 1)
    damaged = IndexedChunk(raw, bytes(span), chunk.base, chunk.offsets)
    other = indexed(*build_chunk([(Opcode.MESSAGE, 1, 7, b"{}")]))
    first, second = split_indexed([damaged, other], None, 0, _NO_END)
    assert first is None
    assert second is not None and second.times == [7]


# -- whole files -----------------------------------------------------------------


def read(path: Path, use_index: bool, **filters: Any) -> tuple[list[Any], list[Event]]:
    with LogReader(path) as log:
        log.use_message_index = use_index
        raw = [(c.id, t, p) for c, t, p in log.raw(**filters)]
        return raw, list(log.events(**filters))


@pytest.fixture
def fallbacks(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts the chunks the reader walks record by record (the real walk still runs)."""
    calls: list[int] = []

    def counted(raw: bytes, *args: Any) -> MessageBatch:
        calls.append(len(raw))
        return split_chunk(raw, *args)

    # The reader's walk is called from its indexed and streaming parts too.
    for module in (file_module, indexed_module, stream_module):
        monkeypatch.setattr(module, "split_chunk", counted)
    return calls


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    events=event_sequences(),
    chunk_bytes=st.sampled_from([64, 512, 4096, 1 << 20]),
    topics=st.none() | st.lists(st.sampled_from(["/fleet/pose", "/run/ended", "/nope"])),
    window=st.none() | st.tuples(st.integers(-(1 << 62), 1 << 62), st.integers(0, 1 << 62)),
)
def test_any_log_reads_the_same_through_its_indexes(
    tmp_path: Path,
    fallbacks: list[int],
    events: list[Event],
    chunk_bytes: int,
    topics: list[str] | None,
    window: tuple[int, int] | None,
) -> None:
    path = tmp_path / "run.mcap"
    with LogWriter(path, overwrite=True, chunk_bytes=chunk_bytes, flush_wall_s=None) as log:
        log.write_all(events)
    filters: dict[str, Any] = {"topics": topics}
    if window is not None:
        filters.update(start_ns=window[0], end_ns=window[0] + window[1])
    sequential = read(path, False, **filters)
    fallbacks.clear()
    assert read(path, True, **filters) == sequential
    assert fallbacks == []  # the indexes of SPICE's own files are all used
    if topics is None and window is None:
        assert sequential[1] == events


def chunk_indexes(path: Path) -> list[ChunkIndex]:
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)


def _flip(data: bytearray, at: int, n: int, value: int) -> None:
    data[at + value % (15 + 16 * n)] ^= 1 + value % 255


def _cut_entries(data: bytearray, at: int, n: int, value: int) -> None:
    struct.pack_into("<I", data, at + 11, 16 * (value % n))


def _drop_entry(data: bytearray, at: int, n: int, value: int) -> None:
    a, b = at + 15 + 16 * (value % n), at + 15 + 16 * ((value // n) % n)
    data[a : a + 16] = data[b : b + 16]


def _swap_entry_offsets(data: bytearray, at: int, n: int, value: int) -> None:
    a, b = at + 15 + 16 * (value % n) + 8, at + 15 + 16 * ((value // n) % n) + 8
    data[a : a + 8], data[b : b + 8] = data[b : b + 8], data[a : a + 8]


def _point_elsewhere(data: bytearray, at: int, n: int, value: int) -> None:
    struct.pack_into("<Q", data, at + 15 + 16 * (value % n) + 8, value)


_FILE_DAMAGE = [_flip, _cut_entries, _drop_entry, _swap_entry_offsets, _point_elsewhere]


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    damage=st.lists(
        st.tuples(st.sampled_from(_FILE_DAMAGE), st.integers(0, 1 << 20)), min_size=1, max_size=4
    ),
    chunk_bytes=st.sampled_from([300, 2048]),
    topics=st.none() | st.just(["/fleet/pose"]),
)
def test_damaged_message_indexes_in_a_file_cost_speed_never_events(
    tmp_path: Path,
    damage: list[tuple[Callable[[bytearray, int, int, int], None], int]],
    chunk_bytes: int,
    topics: list[str] | None,
) -> None:
    path = tmp_path / "run.mcap"
    events = poses(120)
    with LogWriter(path, overwrite=True, chunk_bytes=chunk_bytes, flush_wall_s=None) as log:
        log.write_all(events)
    original = path.read_bytes()
    data = bytearray(original)
    indexes = chunk_indexes(path)
    for how, value in damage:
        chunk = indexes[value % len(indexes)]
        places = sorted(chunk.message_index_offsets.values())
        at = places[value % len(places)]
        (size,) = struct.unpack_from("<I", original, at + 11)  # not as an earlier damage left it
        how(data, at, max(size // 16, 1), value)
    assert len(data) == len(original)  # only index records were touched
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    sequential = read(damaged, False, topics=topics)
    assert sequential[1] == events  # the walk does not look at message indexes
    with LogReader(damaged) as log:
        assert log.clean  # the summary is intact: the indexed path is the one taken
    assert read(damaged, True, topics=topics) == sequential


@pytest.mark.parametrize("compression", list(CompressionType))
@pytest.mark.parametrize(
    "index_types", [IndexType.ALL, IndexType.CHUNK, IndexType.NONE], ids=["all", "chunk", "none"]
)
def test_files_of_the_mcap_writer_read_as_before(
    tmp_path: Path, fallbacks: list[int], compression: CompressionType, index_types: IndexType
) -> None:
    path = tmp_path / "foreign.mcap"
    events = poses(400)
    with path.open("wb") as f:
        writer = Writer(f, chunk_size=1500, compression=compression, index_types=index_types)
        writer.start()
        schema = writer.register_schema(Pose.schema_name, "jsonschema", schema_bytes(Pose))
        pose = writer.register_channel(Pose.topic, "json", schema)
        other = writer.register_channel("/other", "json", schema)
        for n, e in enumerate(events):
            writer.add_message(pose, e.t_ns, msgspec.json.encode(e), e.t_ns, sequence=n)
            if n % 50 == 0:
                writer.add_message(other, e.t_ns, b"{}", e.t_ns)
        writer.finish()
    for topics in (None, ["/fleet/pose"]):
        sequential = read(path, False, topics=topics)
        assert sequential[1] == events
        fallbacks.clear()
        assert read(path, True, topics=topics) == sequential
        if index_types == IndexType.ALL:
            assert fallbacks == []
        elif index_types == IndexType.CHUNK:  # no message indexes: each read walks each chunk
            assert len(fallbacks) == 2 * len(chunk_indexes(path))


def test_a_damaged_chunk_ends_the_read_after_the_events_before_it(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    events = poses(200)
    with LogWriter(path, chunk_bytes=400, flush_wall_s=None) as log:
        log.write_all(events)
    data = bytearray(path.read_bytes())
    chunk = chunk_indexes(path)[5]
    data[chunk.chunk_start_offset + chunk.chunk_length - 3] ^= 0xFF  # in its compressed data
    path.write_bytes(bytes(data))
    seen: dict[bool, list[Event]] = {}
    for use_index in (False, True):
        with LogReader(path) as log:
            log.use_message_index = use_index
            seen[use_index] = list(log.events())
            report = log.report
        # The readable prefix, and where and why it ends, as for a file cut short.
        assert not report.clean and report.corrupt_at == chunk.chunk_start_offset
        assert report.end_reason.startswith(
            f"the chunk at byte {chunk.chunk_start_offset} cannot be read"
        )
    assert seen[True] == seen[False] == events[: len(seen[False])]
    assert 0 < len(seen[False]) < len(events)

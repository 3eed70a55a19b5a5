"""Reading a closed file through its chunk index: only the chunks wanted, split ahead.

Chunks are read ahead up to `_AHEAD_BYTES` of data and split together
through their message indexes (`_index.split_indexed`), where those check
out against the data. These are the reader's own parts, kept apart from the
streaming path for crashed files; they use its low-level reads.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from mcap.records import ChunkIndex

from spice.errors import LogError
from spice.log._chunks import MessageBatch, merged, parse_chunk_header, split_chunk
from spice.log._guard import BAD_BYTES
from spice.log._index import IndexedChunk, split_indexed
from spice.log._records import RECORD_HEADER, Opcode
from spice.log._stream import corrupt_chunk

if TYPE_CHECKING:
    from spice.log._file import McapFile

__all__ = ["indexed_batches"]

_AHEAD_BYTES = 1 << 20  # uncompressed chunk data split through the indexes at once


def indexed_batches(
    reader: McapFile, topics: set[str] | None, start: int, end: int
) -> Iterator[MessageBatch]:
    wanted = reader._wanted(topics)
    chosen = [
        index
        for index in sorted(
            reader._chunk_indexes, key=lambda i: (i.message_start_time, i.chunk_start_offset)
        )
        if index.message_start_time < end
        and index.message_end_time >= start
        # Without message indexes (allowed by MCAP) the chunk's channels are unknown.
        and (
            wanted is None
            or not index.message_index_offsets
            or not wanted.isdisjoint(index.message_index_offsets)
        )
    ]
    group: list[MessageBatch] = []
    group_end = -1
    batches = _chunk_batches(reader, chosen, wanted, start, end)
    # Fewer batches than chunks where one cannot be read: the read ends there.
    for index, batch in zip(chosen, batches, strict=False):
        if group and index.message_start_time < group_end:
            group.append(batch)  # chunks overlap in time: merge them
        else:
            yield from merged(group)
            group = [batch]
        group_end = max(group_end, index.message_end_time)
    yield from merged(group)


def _chunk_batches(
    reader: McapFile, chosen: list[ChunkIndex], wanted: set[int] | None, start: int, end: int
) -> Iterator[MessageBatch]:
    """One batch per chunk of `chosen`, in order.

    Chunks are read ahead up to `_AHEAD_BYTES` of data and split together
    through their message indexes. A chunk that cannot be read ends the
    read-ahead: the chunks before it are yielded first, then it is read on its
    own, and if it cannot be, reading ends there (`corrupt_chunk`): the events
    before it are the file's readable prefix.
    """
    if not reader.use_message_index:
        for index in chosen:
            batch = _readable(reader, index.chunk_start_offset, wanted, start, end)
            if batch is None:
                return
            yield batch
        return
    ahead: list[tuple[int, bytes, IndexedChunk | None]] = []
    size = 0
    for index in chosen:
        try:
            item = _unpack(reader, index)
        except (LogError, *BAD_BYTES):
            yield from _split_ahead(reader, ahead, wanted, start, end)
            ahead, size = [], 0
            batch = _readable(reader, index.chunk_start_offset, wanted, start, end)
            if batch is None:
                return
            yield batch
            continue
        ahead.append(item)
        size += len(item[1])
        if size >= _AHEAD_BYTES:
            yield from _split_ahead(reader, ahead, wanted, start, end)
            ahead, size = [], 0
    yield from _split_ahead(reader, ahead, wanted, start, end)


def _unpack(reader: McapFile, index: ChunkIndex) -> tuple[int, bytes, IndexedChunk | None]:
    """(offset, uncompressed data, message indexes or None) of an indexed chunk."""
    offset = index.chunk_start_offset
    body = chunk_body(reader, offset)
    where = reader._where(offset)
    raw = reader._inflate(body, parse_chunk_header(body, where), where)
    offsets = index.message_index_offsets
    length = index.message_index_length
    if not offsets or length > reader._max_record:
        return offset, raw, None
    base = min(offsets.values())  # all of a chunk's indexes, in one read
    return offset, raw, IndexedChunk(raw, reader._read(base, length), base, offsets)


def _split_ahead(
    reader: McapFile,
    ahead: list[tuple[int, bytes, IndexedChunk | None]],
    wanted: set[int] | None,
    start: int,
    end: int,
) -> Iterator[MessageBatch]:
    indexed = [chunk for _, _, chunk in ahead if chunk is not None]
    split = split_indexed(indexed, wanted, start, end) if indexed else iter([])
    for offset, raw, chunk in ahead:
        reader._at = offset
        batch = None if chunk is None else next(split)
        if batch is None:  # no index, or one that does not match the data
            batch = split_chunk(raw, wanted, start, end, reader._where(offset))
        for opcode, record_body in batch.records:
            reader._on_record(opcode, record_body, offset)
        yield batch


def chunk_body(reader: McapFile, offset: int) -> bytes:
    """The body of the chunk record at `offset`, which the chunk index points at."""
    reader._at = offset
    head = reader._read(offset, RECORD_HEADER.size)
    if len(head) < RECORD_HEADER.size:
        raise LogError(f"{reader._where(offset)}: the chunk index points past the end of the file")
    opcode, length = RECORD_HEADER.unpack(head)
    if opcode != Opcode.CHUNK or length > reader.report.file_size - offset:
        raise LogError(f"{reader._where(offset)}: the chunk index points at no chunk")
    reader._check_record_size(opcode, length, offset)
    return reader._read(offset + RECORD_HEADER.size, length)


def _readable(
    reader: McapFile, offset: int, wanted: set[int] | None, start: int, end: int
) -> MessageBatch | None:
    """The chunk at `offset` as a batch, or None (the read ends there) if it cannot be read."""
    try:
        return _chunk_batch(reader, offset, wanted, start, end)
    except LogError as err:
        corrupt_chunk(reader, offset, err)
        return None


def _chunk_batch(
    reader: McapFile, offset: int, wanted: set[int] | None, start: int, end: int
) -> MessageBatch:
    return reader._split(chunk_body(reader, offset), offset, wanted, start, end)

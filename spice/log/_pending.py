"""A chunk being filled, and its encoding into a Chunk record with its message indexes.

A writer fills two at a time: one for the events, one for the channels that hold
no event (the viewer's scene). Kept apart, each compresses like with like (the
scene's transforms are a third of a run's bytes before compression, and
interleaved with the events they compress half as well); their chunks overlap
in time, which MCAP allows and every indexed reader merges.
"""

from __future__ import annotations

import zlib

from mcap.records import Chunk, ChunkIndex

from spice.log._records import MESSAGE_HEADER, Opcode, encode_message_index, encode_record

__all__ = ["Packed", "Pending", "chunk_record", "pack_chunk"]


class Pending:
    """The messages (channel, log time, payload) and definition records of an open chunk."""

    __slots__ = ("channels", "data", "max_bytes", "opened", "records", "size", "span_ns", "times")

    def __init__(self, span_ns: int, max_bytes: int) -> None:
        self.span_ns = span_ns
        """Run time a chunk may span before it is finished."""
        self.max_bytes = max_bytes
        """Bytes a chunk may hold before it is finished."""
        self.clear()

    def clear(self) -> None:
        """Empty it for the next chunk (in place: the writer holds it)."""
        self.records: list[bytes] = []
        self.channels: list[int] = []
        self.times: list[int] = []
        self.data: list[bytes] = []
        self.size = 0
        self.opened = 0.0


class Packed:
    """A finished chunk's uncompressed data and message indexes, before compression."""

    __slots__ = ("end", "index", "raw", "start")

    def __init__(
        self, raw: bytes, index: dict[int, list[tuple[int, int]]], start: int, end: int
    ) -> None:
        self.raw, self.index, self.start, self.end = raw, index, start, end


def pack_chunk(pending: Pending, sequence: list[int], counts: list[int]) -> Packed:
    """The records of `pending` as a chunk's uncompressed data, with where each message is
    in it (per channel: log time, offset); `sequence` and `counts` per channel move on."""
    head = b"".join(pending.records)
    parts = [head]
    at = len(head)
    index: dict[int, list[tuple[int, int]]] = {}
    pack = MESSAGE_HEADER.pack
    for channel, t, data in zip(pending.channels, pending.times, pending.data, strict=True):
        seq = sequence[channel]
        sequence[channel] = seq + 1
        counts[channel] += 1
        parts.append(pack(Opcode.MESSAGE, 22 + len(data), channel, seq & 0xFFFFFFFF, t, t))
        parts.append(data)
        entries = index.get(channel)
        if entries is None:
            entries = index[channel] = []
        entries.append((t, at))
        at += MESSAGE_HEADER.size + len(data)
    return Packed(b"".join(parts), index, pending.times[0], pending.times[-1])


def chunk_record(
    packed: Packed, compressed: bytes, compression: str, offset: int
) -> tuple[bytes, ChunkIndex]:
    """The chunk record of `packed` (its data `compressed`) followed by its message
    indexes, for byte `offset` of the file, and its chunk index."""
    raw = packed.raw
    chunk = encode_record(
        Chunk(
            compression=compression,
            data=compressed,
            message_start_time=packed.start,
            message_end_time=packed.end,
            uncompressed_crc=zlib.crc32(raw),
            uncompressed_size=len(raw),
        )
    )
    index_offsets: dict[int, int] = {}
    index_records = []
    position = offset + len(chunk)
    for channel in sorted(packed.index):
        record = encode_message_index(channel, packed.index[channel])
        index_offsets[channel] = position
        position += len(record)
        index_records.append(record)
    indexes = b"".join(index_records)
    chunk_index = ChunkIndex(
        message_start_time=packed.start,
        message_end_time=packed.end,
        chunk_start_offset=offset,
        chunk_length=len(chunk),
        message_index_offsets=index_offsets,
        message_index_length=len(indexes),
        compression=compression,
        compressed_size=len(compressed),
        uncompressed_size=len(raw),
    )
    return chunk + indexes, chunk_index

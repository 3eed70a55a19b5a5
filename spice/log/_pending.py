"""A chunk being filled, and its encoding into a Chunk record with its message indexes.

A writer fills two at a time: one for the events, one for the channels that hold
no event (the viewer's scene). Kept apart, each compresses like with like (the
scene's transforms are a third of a run's bytes before compression, and
interleaved with the events they compress half as well); their chunks overlap
in time, which MCAP allows and every indexed reader merges.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

from mcap.records import Chunk, ChunkIndex

from spice.log._records import MESSAGE_HEADER, Opcode, encode_message_index, encode_record

__all__ = ["Pending", "encode_chunk"]


class Pending:
    """The messages (channel, log time, payload) and definition records of an open chunk."""

    __slots__ = ("channels", "data", "opened", "records", "size", "times")

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        """Empty it for the next chunk (in place: the writer holds it)."""
        self.records: list[bytes] = []
        self.channels: list[int] = []
        self.times: list[int] = []
        self.data: list[bytes] = []
        self.size = 0
        self.opened = 0.0


def encode_chunk(
    pending: Pending,
    sequence: list[int],
    counts: list[int],
    compress: Callable[[bytes], bytes],
    compression: str,
    offset: int,
) -> tuple[bytes, ChunkIndex]:
    """The chunk record of `pending` followed by its message indexes, for byte `offset` of
    the file, and its chunk index; `sequence` and `counts` per channel move on."""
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
    raw = b"".join(parts)
    start, end = pending.times[0], pending.times[-1]
    compressed = compress(raw)
    chunk = encode_record(
        Chunk(
            compression=compression,
            data=compressed,
            message_start_time=start,
            message_end_time=end,
            uncompressed_crc=zlib.crc32(raw),
            uncompressed_size=len(raw),
        )
    )
    index_offsets: dict[int, int] = {}
    index_records = []
    position = offset + len(chunk)
    for channel in sorted(index):
        record = encode_message_index(channel, index[channel])
        index_offsets[channel] = position
        position += len(record)
        index_records.append(record)
    indexes = b"".join(index_records)
    chunk_index = ChunkIndex(
        message_start_time=start,
        message_end_time=end,
        chunk_start_offset=offset,
        chunk_length=len(chunk),
        message_index_offsets=index_offsets,
        message_index_length=len(indexes),
        compression=compression,
        compressed_size=len(compressed),
        uncompressed_size=len(raw),
    )
    return chunk + indexes, chunk_index

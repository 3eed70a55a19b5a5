"""Split chunks through their message indexes: numpy finds the messages, Python only slices.

A chunk's MessageIndex records list, per channel, the log time and the offset
of each of its messages in the chunk's uncompressed data. They come from the
file and are not trusted: a chunk is split through them only when the records
they point at, with the records in the gaps between them, tile the chunk
exactly as a walk from its first byte finds them, so that the batch is always
the one `split_chunk` gives. Otherwise its slot in the result is None and the
caller walks that chunk record by record.

Chunks are checked a group at a time (their data joined into one buffer),
since a SPICE chunk holds a second of a run and numpy's cost per call would
otherwise be most of the work.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spice.log._chunks import MessageBatch
from spice.log._records import MESSAGE_HEADER, RECORD_HEADER, Opcode

__all__ = ["IndexedChunk", "split_indexed"]

_INDEX_HEAD = RECORD_HEADER.size + 6  # then channel id u16, entries' byte length u32
_MESSAGE_HEAD = MESSAGE_HEADER.size  # then the payload
_U64_MAX = (1 << 64) - 1
_SANE = np.uint64(1 << 62)  # beyond any buffer here: such a value is rejected before int64

Ints = npt.NDArray[np.int64]
Flags = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class IndexedChunk:
    """A chunk's uncompressed data and the file bytes holding its message indexes."""

    raw: bytes
    span: bytes
    base: int
    """File offset of `span`: every offset in `offsets` is at least this."""
    offsets: Mapping[int, int]
    """File offset of the MessageIndex record of each channel, from the chunk index."""


class _Bytes:
    """A buffer seen as an unsigned little-endian field starting at every byte."""

    def __init__(self, data: bytes) -> None:
        size = len(data)
        self.u8 = np.frombuffer(data, dtype=np.uint8)
        self.u16 = np.ndarray((max(size - 1, 0),), dtype="<u2", buffer=data, strides=(1,))
        self.u32 = np.ndarray((max(size - 3, 0),), dtype="<u4", buffer=data, strides=(1,))
        self.u64 = np.ndarray((max(size - 7, 0),), dtype="<u8", buffer=data, strides=(1,))


def _starts(sizes: Sequence[int]) -> Ints:
    starts = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=starts[1:])
    return starts


def _any_per(chunk: Ints, flags: Flags, n: int) -> Flags:
    """Per chunk, whether any of its rows is flagged."""
    return np.bincount(chunk[flags], minlength=n) > 0


def split_indexed(
    chunks: Sequence[IndexedChunk], wanted: set[int] | None, start_ns: int, end_ns: int
) -> Iterator[MessageBatch | None]:
    """Per chunk, what `split_chunk(chunk.raw, wanted, start_ns, end_ns, ...)` returns, or None.

    None for a chunk whose indexes do not describe its data exactly: an entry
    that is not a message record of its channel and time, records that overlap
    or leave a gap that is not whole non-message records, a message the index
    misses, an index record that is malformed or not where the chunk index says.
    Every chunk is checked before the first is yielded; a chunk's payloads are
    cut when it is, so that they are still in the cache when it is decoded.
    """
    n = len(chunks)
    starts = _starts([len(c.raw) for c in chunks])
    data = b"".join(c.raw for c in chunks)
    bad, chunk, channel, time, offset = _entries(chunks)
    limit = (starts[1:] - starts[:-1] - _MESSAGE_HEAD)[chunk]
    wrong = (offset >= _SANE) | (offset.astype(np.int64) > limit)
    bad |= _any_per(chunk, wrong, n)
    if bad.any():  # the entries of refused chunks are not looked at again
        ok = ~bad[chunk]
        chunk, channel, time, offset = chunk[ok], channel[ok], time[ok], offset[ok]
    at = offset.astype(np.int64) + starts[chunk]
    order = np.argsort(at, kind="stable")
    at, chunk, channel, time = at[order], chunk[order], channel[order], time[order]
    ends = _check_messages(data, at, chunk, channel, time, bad, n)
    records = _gap_records(data, starts, at, ends, chunk, bad)
    keep = _selected(channel, time, wanted, start_ns, end_ns)
    if bad.any():
        keep &= ~bad[chunk]
    if not keep.all():
        chosen = np.flatnonzero(keep)
        at, ends, chunk, channel, time = (
            at[chosen],
            ends[chosen],
            chunk[chosen],
            channel[chosen],
            time[chosen],
        )
    firsts, lasts = (at + _MESSAGE_HEAD).tolist(), ends.tolist()
    channels, times = channel.tolist(), time.tolist()
    bounds = np.searchsorted(chunk, np.arange(n + 1)).tolist()
    for k in range(n):
        if bad[k]:
            yield None
            continue
        a, b = bounds[k], bounds[k + 1]
        payloads = [data[x:y] for x, y in zip(firsts[a:b], lasts[a:b], strict=True)]
        yield MessageBatch(channels[a:b], times[a:b], payloads, records[k])


def _entries(
    chunks: Sequence[IndexedChunk],
) -> tuple[Flags, Ints, Ints, npt.NDArray[np.uint64], npt.NDArray[np.uint64]]:
    """(bad chunk, then per entry: chunk, channel, log time, offset) of every index entry."""
    n = len(chunks)
    keys: list[int] = []
    places: list[int] = []
    for c in chunks:
        keys += c.offsets.keys()
        places += c.offsets.values()
    counts = [len(c.offsets) for c in chunks]
    rec_chunk = np.repeat(np.arange(n, dtype=np.int64), counts)
    span_starts = _starts([len(c.span) for c in chunks])
    bases = np.array([c.base for c in chunks], dtype=np.uint64)[rec_chunk]
    relative = np.array(places, dtype=np.uint64) - bases  # offsets are at least `base`
    span_ends = span_starts[1:][rec_chunk]
    sane = relative < _SANE
    at = np.where(sane, relative, 0).astype(np.int64) + span_starts[:-1][rec_chunk]
    bad = _any_per(rec_chunk, ~sane | (at + _INDEX_HEAD > span_ends), n)
    spans = b"".join(c.span for c in chunks)
    view = _Bytes(spans)
    size = np.zeros(len(at), dtype=np.int64)
    fits = ~bad[rec_chunk]  # records of chunks already refused are not read at all
    fit = at[fits]
    size[fits] = view.u32[fit + RECORD_HEADER.size + 2]
    wrong = np.zeros(len(at), dtype=bool)
    wrong[fits] = (
        (view.u8[fit] != Opcode.MESSAGE_INDEX)
        | (view.u16[fit + RECORD_HEADER.size] != np.array(keys, dtype=np.int64)[fits])
        # a later version of the format may append fields after the entries
        | (view.u64[fit + 1] < (size[fits] + 6).astype(np.uint64))
        | (size[fits] % 16 != 0)
        | (fit + _INDEX_HEAD + size[fits] > span_ends[fits])
    )
    bad |= _any_per(rec_chunk, wrong, n)
    each = np.where(bad[rec_chunk], 0, size // 16)
    rec_of = np.repeat(np.arange(len(at)), each)
    within = np.arange(len(rec_of)) - (np.cumsum(each) - each)[rec_of]
    entry = at[rec_of] + _INDEX_HEAD + 16 * within
    channel = np.array(keys, dtype=np.int64)[rec_of]
    return bad, rec_chunk[rec_of], channel, view.u64[entry], view.u64[entry + 8]


def _check_messages(
    data: bytes,
    at: Ints,
    chunk: Ints,
    channel: Ints,
    time: npt.NDArray[np.uint64],
    bad: Flags,
    n: int,
) -> Ints:
    """Where each indexed message record ends; flags the chunks where one is not as indexed."""
    view = _Bytes(data)
    length = view.u64[at + 1]
    wrong = (
        (view.u8[at] != Opcode.MESSAGE)
        | (view.u16[at + RECORD_HEADER.size] != channel)
        | (view.u64[at + RECORD_HEADER.size + 6] != time)
        | (length < _MESSAGE_HEAD - RECORD_HEADER.size)
        | (length >= _SANE)
    )
    bad |= _any_per(chunk, wrong, n)
    return at + RECORD_HEADER.size + np.where(wrong, 0, length).astype(np.int64)


def _gap_records(
    data: bytes, starts: Ints, at: Ints, ends: Ints, chunk: Ints, bad: Flags
) -> list[list[tuple[int, bytes]]]:
    """Per chunk, the schema and channel records between its messages, walked one by one.

    A chunk is flagged unless its messages and these records tile it exactly:
    each message ends where the next record starts, and the records of a gap
    end where the next message starts (or where the chunk ends).
    """
    n = len(starts) - 1
    first = np.ones(len(at), dtype=bool)
    first[1:] = chunk[1:] != chunk[:-1]
    before = np.where(first, starts[chunk], np.roll(ends, 1))
    last = np.ones(len(at), dtype=bool)
    last[:-1] = first[1:]
    tail = starts[:-1].copy()  # a chunk without entries is one gap
    tail[chunk[last]] = ends[last]
    gap_from = np.concatenate((before, tail))
    gap_to = np.concatenate((at, starts[1:]))
    gap_chunk = np.concatenate((chunk, np.arange(n)))
    bad |= _any_per(gap_chunk, gap_from > gap_to, n)
    records: list[list[tuple[int, bytes]]] = [[] for _ in range(n)]
    gaps = np.flatnonzero((gap_from < gap_to) & ~bad[gap_chunk])
    gaps = gaps[np.argsort(gap_from[gaps], kind="stable")]
    for k, begin, stop in zip(
        gap_chunk[gaps].tolist(), gap_from[gaps].tolist(), gap_to[gaps].tolist(), strict=True
    ):
        if not bad[k] and not _walk(data, begin, stop, records[k]):
            bad[k] = True
    return records


def _walk(data: bytes, at: int, stop: int, records: list[tuple[int, bytes]]) -> bool:
    """Add the schema and channel records in data[at:stop]; False unless they are whole and
    none of them is a message."""
    while at < stop:
        if at + RECORD_HEADER.size > stop:
            return False
        opcode, length = RECORD_HEADER.unpack_from(data, at)
        body = at + RECORD_HEADER.size
        at = body + length
        if at > stop or opcode == Opcode.MESSAGE:
            return False  # a record cut off, or a message the index does not list
        if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            records.append((opcode, data[body:at]))
    return True


def _selected(
    channel: Ints, time: npt.NDArray[np.uint64], wanted: set[int] | None, start: int, end: int
) -> Flags:
    """The messages on a wanted channel with start <= log time < end."""
    keep = np.ones(len(time), dtype=bool)
    if start > _U64_MAX or end <= 0:
        keep[:] = False
    else:
        if start > 0:
            keep &= time >= np.uint64(start)
        if end <= _U64_MAX:
            keep &= time < np.uint64(end)
    if wanted is not None:
        keep &= np.isin(channel, np.fromiter(wanted, dtype=np.int64, count=len(wanted)))
    return keep

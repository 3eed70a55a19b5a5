"""Reading a file without a valid summary (a run that crashed): record by record.

Every complete record from the start of the file is read; where and why the
readable part ends goes into the reader's `report`. A chunk that cannot be
read (corrupt, or a decompression bomb) ends the readable part too: what
comes before it is read, the file is reported as not clean. These are the reader's
own parts, kept apart from its indexed path; they use its low-level reads.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from typing import TYPE_CHECKING

from spice.errors import LogError
from spice.log._chunks import MessageBatch, parse_chunk_header, split_chunk
from spice.log._records import MAGIC, RECORD_HEADER, Opcode

if TYPE_CHECKING:
    from spice.log._file import McapFile

__all__ = ["corrupt_chunk", "leading_metadata", "records", "scan", "streamed_batches"]

_NO_END = 1 << 64


def records(reader: McapFile) -> Iterator[tuple[int, int, int]]:
    """(offset, opcode, length) of each complete record, from the start of the file.

    Stops at the footer or at the first record that does not fit in the
    file, recording where and why in `report`.
    """
    size = reader.report.file_size
    offset = len(MAGIC)
    while True:
        reader._at = offset
        head = reader._read(offset, RECORD_HEADER.size)
        if len(head) < RECORD_HEADER.size:
            _stop(reader, offset, "the file ends without a summary (it was not closed)")
            return
        opcode, length = RECORD_HEADER.unpack(head)
        if length > size - offset - RECORD_HEADER.size:
            _stop(reader, offset, f"the record at byte {offset} is cut off (truncated file)")
            return
        reader._check_record_size(opcode, length, offset)
        yield offset, opcode, length
        offset += RECORD_HEADER.size + length
        reader.report.end_offset = offset
        if opcode in (Opcode.DATA_END, Opcode.FOOTER):
            if not reader.report.clean and not reader.report.end_reason:
                reader.report.end_reason = "the file has no valid summary"
            return


def _stop(reader: McapFile, offset: int, reason: str) -> None:
    reader.report.end_offset = offset
    reader.report.end_reason = reason


def corrupt_chunk(reader: McapFile, offset: int, err: LogError) -> None:
    """Reading ends before the chunk at `offset`, which could not be read: the file's
    readable prefix is what comes before it, as for a file cut short."""
    reader.report.clean = False
    reader.report.corrupt_at = offset
    why = str(err).removeprefix(f"{reader._where(offset)}: ")
    _stop(reader, offset, f"the chunk at byte {offset} cannot be read ({why}); read up to it")


def streamed_batches(
    reader: McapFile, topics: set[str] | None, start: int, end: int
) -> Iterator[MessageBatch]:
    wanted = reader._wanted(topics)
    for offset, opcode, length in records(reader):
        if opcode == Opcode.CHUNK:
            body = reader._read(offset + RECORD_HEADER.size, length)
            try:
                header = parse_chunk_header(body, reader._where(offset))
                if header.start_ns >= end or header.end_ns < start:
                    # Outside the window, but its channels' definitions may be in it (they
                    # travel in the chunk of a channel's first message): read those.
                    reader._split(body, offset, set(), start, end)
                    continue
                batch = reader._split(body, offset, None, start, end)
            except LogError as err:
                corrupt_chunk(reader, offset, err)
                return
            yield _keep(reader, batch, topics, wanted)
        elif opcode == Opcode.MESSAGE:
            body = reader._read(offset, RECORD_HEADER.size + length)
            batch = split_chunk(body, None, start, end, reader._where(offset))
            yield _keep(reader, batch, topics, wanted)
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            reader._on_record(opcode, reader._read(offset + RECORD_HEADER.size, length), offset)


def _keep(
    reader: McapFile, batch: MessageBatch, topics: set[str] | None, wanted: set[int] | None
) -> MessageBatch:
    """Filter a batch by topic, with channels that may have appeared in it."""
    if topics is None:
        return batch
    assert wanted is not None
    wanted |= {c.id for c in reader.channels.values() if c.topic in topics}
    keep = [i for i, channel in enumerate(batch.channels) if channel in wanted]
    return MessageBatch(
        [batch.channels[i] for i in keep],
        [batch.times[i] for i in keep],
        [batch.payloads[i] for i in keep],
        [],
    )


def scan(
    reader: McapFile,
) -> tuple[Counter[int], dict[str, dict[str, str]], tuple[int, int] | None]:
    """One pass over every record: message counts per channel, metadata and the time range."""
    counts: Counter[int] = Counter()
    metadata: dict[str, dict[str, str]] = {}
    first, last = _NO_END, -1
    for offset, opcode, length in records(reader):
        if opcode == Opcode.METADATA:
            record = reader._parse(
                opcode, reader._read(offset + RECORD_HEADER.size, length), offset
            )
            metadata[record.name] = dict(record.metadata)
            continue
        if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            reader._on_record(opcode, reader._read(offset + RECORD_HEADER.size, length), offset)
            continue
        if opcode == Opcode.CHUNK:
            try:
                batch = reader._split(
                    reader._read(offset + RECORD_HEADER.size, length), offset, None, 0, _NO_END
                )
            except LogError as err:
                corrupt_chunk(reader, offset, err)
                break
        elif opcode == Opcode.MESSAGE:
            body = reader._read(offset, RECORD_HEADER.size + length)
            batch = split_chunk(body, None, 0, _NO_END, reader._where(offset))
        else:
            continue
        counts.update(batch.channels)
        if batch.times:
            first, last = min(first, batch.times[0]), max(last, max(batch.times))
    return counts, metadata, (None if last < 0 else (first, last))


def leading_metadata(reader: McapFile) -> dict[str, dict[str, str]]:
    """The metadata records before the first message or chunk, by name.

    A SPICE log writes its run's metadata first, so a crashed file names its clock
    origin here without being read through; the reader's report is left as it was.
    """
    size = reader.report.file_size
    found: dict[str, dict[str, str]] = {}
    offset = len(MAGIC)
    while offset + RECORD_HEADER.size <= size:
        opcode, length = RECORD_HEADER.unpack(reader._read(offset, RECORD_HEADER.size))
        if opcode in (Opcode.CHUNK, Opcode.MESSAGE, Opcode.DATA_END, Opcode.FOOTER):
            break
        if length > min(size - offset - RECORD_HEADER.size, reader._max_record):
            break
        if opcode == Opcode.METADATA:
            body = reader._read(offset + RECORD_HEADER.size, length)
            record = reader._parse(opcode, body, offset)
            found[record.name] = dict(record.metadata)
        offset += RECORD_HEADER.size + length
    return found

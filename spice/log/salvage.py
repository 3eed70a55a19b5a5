"""What is left of an MCAP file cut short: its complete records, in file order.

For MCAP files of other writers that stopped mid-recording (a rosbag2 bag,
`spice.ros2.salvage`): no summary, no footer, and no SPICE event types
expected. (`LogReader` streams a crashed SPICE log itself.) Records are read
from the start until the first incomplete one. A whole chunk is decompressed
and CRC-checked as the reader does (`decompress`); the chunk cut short gives
the records of the part of it that decompresses (`decompress_prefix`).
Schema and channel records are parsed with the `mcap` library's classes
(`parse_record`), messages with `struct`, as everywhere in this package.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Schema

from spice.errors import LogError
from spice.log._chunks import decompress, decompress_prefix, parse_chunk_header
from spice.log._file import DEFAULT_LIMIT
from spice.log._guard import BAD_BYTES
from spice.log._records import MAGIC, MESSAGE_HEADER, RECORD_HEADER, Opcode, parse_record

__all__ = [
    "SalvagedChannel",
    "SalvagedMessage",
    "SalvagedRecords",
    "mcap_is_cut",
    "salvage_records",
]

_HEAD = RECORD_HEADER.size


@dataclass(frozen=True, slots=True)
class SalvagedChannel:
    """A channel record, with the schema record its `schema_id` named when it was read."""

    id: int
    topic: str
    schema_name: str
    """Empty when no schema of that id came before the channel."""
    schema_encoding: str
    schema_data: bytes


@dataclass(frozen=True, slots=True)
class SalvagedMessage:
    """A complete message record: its channel id, log time and payload."""

    channel: int
    log_time: int
    data: bytes


@dataclass
class SalvagedRecords:
    """The channels and messages of an MCAP file, in file order, up to the first cut record.

    Each iteration reads the file; after one, `why` says where and why
    reading stopped (empty at a footer or where the file ends between
    records), and `unreadable` has a line per chunk whose data could not be
    read (corrupt, or declaring more than `max_chunk_bytes`): its messages
    are lost.
    """

    path: Path
    max_chunk_bytes: int = DEFAULT_LIMIT
    why: str = field(default="", init=False)
    unreadable: list[str] = field(default_factory=list, init=False)
    _schemas: dict[int, Schema] = field(default_factory=dict, init=False, repr=False)

    def __iter__(self) -> Iterator[SalvagedChannel | SalvagedMessage]:
        self.why, self.unreadable, self._schemas = "", [], {}
        data = self.path.read_bytes()
        at = len(MAGIC) if data.startswith(MAGIC) else len(data)
        while at < len(data):
            if at + _HEAD > len(data):
                self.why = f"a record header is cut at byte {at}"
                return
            opcode, size = RECORD_HEADER.unpack_from(data, at)
            body = data[at + _HEAD : at + _HEAD + size]
            complete = len(body) == size
            if opcode == Opcode.CHUNK:  # a cut chunk still gives what decompresses
                yield from self._chunk(body, at, complete)
            elif not complete:
                self.why = f"a record is cut at byte {at} ({len(body)} of {size} bytes)"
                return
            else:
                yield from self._record(opcode, data, at, at + _HEAD + size)
            if not complete:
                self.why = f"a chunk is cut at byte {at} ({len(body)} of {size} bytes)"
                return
            if opcode == Opcode.FOOTER:
                return
            at += _HEAD + size

    def _chunk(
        self, body: bytes, at: int, complete: bool
    ) -> Iterator[SalvagedChannel | SalvagedMessage]:
        where = f"{self.path}: at byte {at}"
        try:
            header = parse_chunk_header(body, where, whole=complete)
        except LogError as err:
            if complete:
                self.unreadable.append(str(err))
            return  # a chunk cut inside its header: nothing of it is readable
        try:
            if complete:
                raw = decompress(body, header, self.max_chunk_bytes, where)
            else:
                raw = decompress_prefix(body, header, self.max_chunk_bytes, where)
        except LogError as err:
            self.unreadable.append(str(err))
            return
        inner = 0
        while inner + _HEAD <= len(raw):
            opcode, size = RECORD_HEADER.unpack_from(raw, inner)
            end = inner + _HEAD + size
            if end > len(raw):
                return  # the end of a cut chunk's prefix
            yield from self._record(opcode, raw, inner, end)
            inner = end

    def _record(
        self, opcode: int, data: bytes, start: int, end: int
    ) -> Iterator[SalvagedChannel | SalvagedMessage]:
        """The complete record at data[start:end], opcode and length included: a schema
        (kept for the channels after it), a channel or a message; others are skipped."""
        if opcode == Opcode.MESSAGE:
            if end - start >= MESSAGE_HEADER.size:  # else too short to be one: skipped
                _, _, channel, _, log_time, _ = MESSAGE_HEADER.unpack_from(data, start)
                yield SalvagedMessage(channel, log_time, data[start + MESSAGE_HEADER.size : end])
            return
        if opcode not in (Opcode.SCHEMA, Opcode.CHANNEL):
            return
        try:
            record = parse_record(opcode, data[start + _HEAD : end])
        except BAD_BYTES:
            return  # a malformed record: the messages of its channel are not kept
        if isinstance(record, Schema):
            self._schemas[record.id] = record
        elif isinstance(record, Channel):
            schema = self._schemas.get(record.schema_id)
            if schema is None:
                yield SalvagedChannel(record.id, record.topic, "", "", b"")
            else:
                yield SalvagedChannel(
                    record.id, record.topic, schema.name, schema.encoding, schema.data
                )


def salvage_records(
    path: str | os.PathLike[str], *, max_chunk_bytes: int = DEFAULT_LIMIT
) -> SalvagedRecords:
    """The complete records of the MCAP file at `path`, cut short or not (iterate the result)."""
    return SalvagedRecords(Path(path), max_chunk_bytes)


def mcap_is_cut(path: str | os.PathLike[str]) -> bool:
    """Whether an MCAP file lacks its closing magic (a recording cut short)."""
    with open(path, "rb") as f:
        f.seek(0, 2)
        if f.tell() < 2 * len(MAGIC):
            return True
        f.seek(-len(MAGIC), 2)
        return f.read() != MAGIC

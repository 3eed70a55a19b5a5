"""The log reader: typed events in log-time order, from clean or crashed files.

A file closed by `LogWriter` has a summary; the reader uses its chunk indexes
to read only the chunks that hold the wanted topics and times. A file without
a valid summary (a run that crashed) is streamed from the start: every
complete record is read and the damaged tail is reported in `report`.

Decoding is batched per chunk and channel: the JSON payloads of one channel
are joined into one JSON array and decoded by msgspec in a single call.
"""

from __future__ import annotations

import os
import zlib
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from mcap.records import Channel, ChunkIndex, Footer, Metadata, MetadataIndex, Schema, Statistics

from spice.errors import LogError
from spice.events import CATALOG, Event
from spice.log._chunks import MessageBatch, decompress, parse_chunk_header, split_chunk
from spice.log._decode import BatchDecoder
from spice.log._guard import guarded
from spice.log._indexed import indexed_batches
from spice.log._records import MAGIC, RECORD_HEADER, Opcode, parse_record
from spice.log._stream import scan, streamed_batches
from spice.log._types import ChannelInfo, ReadReport

__all__ = ["DEFAULT_LIMIT", "ChannelInfo", "LogReader", "ReadReport", "read_events"]

DEFAULT_LIMIT = 64 << 20
_FOOTER_SIZE = RECORD_HEADER.size + 20
_NO_END = 1 << 64


class LogReader:
    """Read an MCAP log written by SPICE (or any JSON-encoded MCAP file).

    Every exception a malformed file can raise is turned into a `LogError`
    naming the file and the byte offset. `max_chunk_bytes` caps a chunk's
    decompressed size and `max_record_bytes` any other record.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        max_chunk_bytes: int = DEFAULT_LIMIT,
        max_record_bytes: int = DEFAULT_LIMIT,
    ) -> None:
        self.path = Path(path)
        try:
            self._file: IO[bytes] = open(self.path, "rb")  # noqa: SIM115
        except FileNotFoundError:
            raise LogError(f"{self.path}: no such file") from None
        except IsADirectoryError:
            raise LogError(f"{self.path}: is a folder, not an MCAP file") from None
        except OSError as err:
            raise LogError(f"{self.path}: cannot open: {err.strerror}") from err
        self._max_chunk = max_chunk_bytes
        self._max_record = max_record_bytes
        self.report = ReadReport(self.path, os.fstat(self._file.fileno()).st_size)
        self.channels: dict[int, ChannelInfo] = {}
        self._schemas: dict[int, Schema] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._statistics: Statistics | None = None
        self._metadata_indexes: list[MetadataIndex] = []
        self._metadata: dict[str, dict[str, str]] | None = None
        self._counts: Counter[int] | None = None
        self._decoder = BatchDecoder(self.channels, self.report)
        self._at = 0  # offset of the record being read, for error messages
        if self._read(0, len(MAGIC)) != MAGIC:
            self.close()
            raise LogError(f"{self.path}: not an MCAP file (its first bytes are not MCAP magic)")
        try:
            self._read_summary()
        except BaseException:
            self.close()
            raise

    # -- what the file holds -------------------------------------------------

    @property
    def clean(self) -> bool:
        """Whether the file was closed cleanly (valid footer and summary)."""
        return self.report.clean

    @guarded
    def topics(self) -> dict[str, int]:
        """Message count per topic, in channel order."""
        counts = self._message_counts()
        totals: dict[str, int] = {}
        for channel in self.channels.values():
            totals[channel.topic] = totals.get(channel.topic, 0) + counts.get(channel.id, 0)
        return totals

    @guarded
    def time_range(self) -> tuple[int, int] | None:
        """(first, last) log time in ns, or None for a file without messages."""
        if self._statistics is not None and self._statistics.message_count:
            return self._statistics.message_start_time, self._statistics.message_end_time
        starts_ends = self._scan_times()
        return starts_ends

    def chunk_spans(self) -> list[tuple[int, int, int]]:
        """(first log time, last log time, uncompressed bytes) of each chunk, in time order.

        From the summary's chunk index: empty for a file without one (a crashed run).
        """
        if not self.report.clean:
            return []
        return sorted(
            (i.message_start_time, i.message_end_time, i.uncompressed_size)
            for i in self._chunk_indexes
        )

    @guarded
    def metadata(self) -> dict[str, dict[str, str]]:
        """Every metadata record by name (a later record of a name wins)."""
        if self._metadata is None:
            self._metadata = {}
            if self.report.clean:
                for index in self._metadata_indexes:
                    record = self._record_at(index.offset, Opcode.METADATA)
                    assert isinstance(record, Metadata)
                    self._metadata[record.name] = dict(record.metadata)
            else:
                self._scan()
        return self._metadata

    # -- messages ------------------------------------------------------------

    @guarded
    def events(
        self,
        topics: list[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[Event]:
        """Typed events in log-time order, optionally for some topics within [start, end).

        Messages on topics without an event type are counted in
        `report.unknown`, payloads that fail to decode in `report.unreadable`.
        """
        for batch in self._batches(topics, start_ns, end_ns):
            yield from self._decoder.decode(batch)[0]

    @guarded
    def event_batches(
        self,
        topics: list[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[tuple[list[Event], list[bytes]]]:
        """What `events` yields, a chunk at a time, with the JSON payload of each event.

        The payloads are the bytes as recorded, for checks that must be byte
        for byte (a replay's digest) without encoding every event again.
        """
        for batch in self._batches(topics, start_ns, end_ns):
            yield self._decoder.decode(batch)

    @guarded
    def raw(
        self,
        topics: list[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[tuple[ChannelInfo, int, bytes]]:
        """(channel, log time, payload bytes) in log-time order, nothing decoded."""
        for batch in self._batches(topics, start_ns, end_ns):
            channels = self.channels
            for channel, t, payload in zip(
                batch.channels, batch.times, batch.payloads, strict=True
            ):
                yield channels[channel], t, payload

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- reading records -----------------------------------------------------

    def _where(self, offset: int) -> str:
        return f"{self.path}: at byte {offset}"

    def _read(self, offset: int, length: int) -> bytes:
        if not 0 <= offset <= self.report.file_size:
            return b""  # an offset from a damaged index: nothing is there
        self._file.seek(offset)
        return self._file.read(length)

    def _record_at(self, offset: int, opcode: int) -> Any:
        self._at = offset
        head = self._read(offset, RECORD_HEADER.size)
        if len(head) < RECORD_HEADER.size:
            raise LogError(f"{self._where(offset)}: the summary points past the end of the file")
        found, length = RECORD_HEADER.unpack(head)
        if found != opcode or length > min(self._max_record, self.report.file_size):
            raise LogError(f"{self._where(offset)}: expected record {opcode:#x}, found {found:#x}")
        return self._parse(found, self._read(offset + RECORD_HEADER.size, length), offset)

    def _parse(self, opcode: int, body: bytes, offset: int) -> Any:
        try:
            return parse_record(opcode, body)
        except Exception as err:  # the mcap parsers raise anything on bad bytes
            raise LogError(f"{self._where(offset)}: malformed record {opcode:#x}: {err}") from err

    @guarded
    def _read_summary(self) -> None:
        size = self.report.file_size
        if size < len(MAGIC) * 2 + _FOOTER_SIZE:
            return
        tail = self._read(size - len(MAGIC) - _FOOTER_SIZE, _FOOTER_SIZE + len(MAGIC))
        opcode, length = RECORD_HEADER.unpack_from(tail, 0)
        if tail[-len(MAGIC) :] != MAGIC or opcode != Opcode.FOOTER or length != 20:
            return
        footer_at = size - len(MAGIC) - _FOOTER_SIZE
        self._at = footer_at
        footer = self._parse(opcode, tail[RECORD_HEADER.size : _FOOTER_SIZE], footer_at)
        assert isinstance(footer, Footer)
        start = footer.summary_start
        if start == 0 or not len(MAGIC) <= start <= footer_at:
            return
        if footer_at - start > self._max_record:
            raise LogError(f"{self._where(start)}: summary larger than {self._max_record} bytes")
        summary = self._read(start, footer_at - start)
        if footer.summary_crc:
            crc = zlib.crc32(tail[: _FOOTER_SIZE - 4], zlib.crc32(summary))
            if crc != footer.summary_crc:
                self.report.end_reason = "summary CRC mismatch; read by streaming"
                return
        self._load_summary(summary, start)

    def _load_summary(self, summary: bytes, base: int) -> None:
        at = 0
        while at < len(summary):
            self._at = base + at
            opcode, length = RECORD_HEADER.unpack_from(summary, at)
            body = summary[at + RECORD_HEADER.size : at + RECORD_HEADER.size + length]
            record = self._parse(opcode, body, base + at)
            if isinstance(record, Schema):
                self._schemas[record.id] = record
            elif isinstance(record, Channel):
                self._add_channel(record)
            elif isinstance(record, ChunkIndex):
                self._chunk_indexes.append(record)
            elif isinstance(record, Statistics):
                self._statistics = record
            elif isinstance(record, MetadataIndex):
                self._metadata_indexes.append(record)
            at += RECORD_HEADER.size + length
        stats = self._statistics
        if stats is None or stats.chunk_count != len(self._chunk_indexes):
            # Unchunked or partly indexed files are streamed; the summary's
            # channels still tell which topics exist.
            return
        self.report.clean = True
        self.report.end_offset = self.report.file_size

    def _add_channel(self, channel: Channel) -> None:
        schema = self._schemas.get(channel.schema_id)
        schema_name = schema.name if schema is not None else ""
        cls = CATALOG.get(channel.topic)
        if cls is not None and (
            cls.schema_name != schema_name or channel.message_encoding != "json"
        ):
            cls = None
        self.channels[channel.id] = ChannelInfo(
            channel.id, channel.topic, schema_name, channel.message_encoding, cls
        )

    def _on_record(self, opcode: int, body: bytes, offset: int) -> None:
        record = self._parse(opcode, body, offset)
        if isinstance(record, Schema):
            self._schemas[record.id] = record
        elif isinstance(record, Channel) and record.id not in self.channels:
            self._add_channel(record)

    # -- batches of messages -------------------------------------------------

    def _batches(
        self, topics: list[str] | None, start_ns: int | None, end_ns: int | None
    ) -> Iterator[MessageBatch]:
        start = 0 if start_ns is None else start_ns
        end = _NO_END if end_ns is None else end_ns
        wanted_topics = None if topics is None else set(topics)
        if self.report.clean:
            yield from indexed_batches(self, wanted_topics, start, end)
        else:
            yield from streamed_batches(self, wanted_topics, start, end)

    def _wanted(self, topics: set[str] | None) -> set[int] | None:
        if topics is None:
            return None
        return {c.id for c in self.channels.values() if c.topic in topics}

    #: Split chunks through their message indexes where they check out (False:
    #: walk every record of every chunk; the batches are the same, only slower).
    use_message_index = True

    def _split(
        self, body: bytes, offset: int, wanted: set[int] | None, start: int, end: int
    ) -> MessageBatch:
        where = self._where(offset)
        header = parse_chunk_header(body, where)
        raw = decompress(body, header, self._max_chunk, where)
        batch = split_chunk(raw, wanted, start, end, where)
        for opcode, record_body in batch.records:
            self._on_record(opcode, record_body, offset)
        return batch

    def _check_record_size(self, opcode: int, length: int, offset: int) -> None:
        limit = self._max_chunk + (1 << 20) if opcode == Opcode.CHUNK else self._max_record
        if length > limit:
            raise LogError(
                f"{self._where(offset)}: record {opcode:#x} declares {length} bytes, more than "
                f"the limit of {limit}; raise the limit only for a file you trust"
            )

    # -- full scans for files without summary -------------------------------

    def _message_counts(self) -> Counter[int]:
        if self._counts is None:
            if self.report.clean and self._statistics is not None:
                self._counts = Counter(self._statistics.channel_message_counts)
            else:
                self._scan()
        assert self._counts is not None
        return self._counts

    def _scan_times(self) -> tuple[int, int] | None:
        self._message_counts()
        return self._scan_range

    def _scan(self) -> None:
        counts, metadata, self._scan_range = scan(self)
        self._counts = counts
        if self._metadata is None:
            self._metadata = metadata

    _scan_range: tuple[int, int] | None = None


def read_events(path: str | os.PathLike[str], topics: list[str] | None = None) -> list[Event]:
    """All typed events of a log (or of some topics), in log-time order."""
    with LogReader(path) as reader:
        return list(reader.events(topics))

"""An MCAP file opened for reading: bounded record access, its summary and its channels.

The layer under `LogReader` that the two ways of reading messages share: a
clean file's chunk index (`_indexed`) and a crashed file's records in order
(`_stream`). Every record is read through `_read` within the file's size and
the reader's limits, and every parse error becomes a `LogError` naming the
file and the byte offset.
"""

from __future__ import annotations

import os
import zlib
from collections import Counter
from pathlib import Path
from typing import IO, Any

from mcap.records import Channel, ChunkIndex, Footer, MetadataIndex, Schema, Statistics

from spice.errors import LogError
from spice.events import CATALOG
from spice.log._chunks import (
    MAX_INFLATION,
    ChunkHeader,
    MessageBatch,
    decompress,
    parse_chunk_header,
    split_chunk,
)
from spice.log._decode import BatchDecoder
from spice.log._guard import guarded
from spice.log._records import MAGIC, RECORD_HEADER, Opcode, parse_record
from spice.log._types import ChannelInfo, ReadReport

__all__ = ["DEFAULT_LIMIT", "McapFile"]

DEFAULT_LIMIT = 64 << 20
_FOOTER_SIZE = RECORD_HEADER.size + 20


class McapFile:
    """An MCAP file, its summary (when it has a valid one) and the channels seen so far."""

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
        self._inflated = 0
        """Bytes decompressed from this file's chunks so far (`_inflate`)."""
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

    def close(self) -> None:
        """Close the file."""
        self._file.close()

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

    # -- splitting chunks --------------------------------------------------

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
        raw = self._inflate(body, parse_chunk_header(body, where), where)
        batch = split_chunk(raw, wanted, start, end, where)
        for opcode, record_body in batch.records:
            self._on_record(opcode, record_body, offset)
        return batch

    def _inflate(self, body: bytes, header: ChunkHeader, where: str) -> bytes:
        """A chunk's data decompressed, within the per-chunk bounds of `decompress` and, over
        the whole read, `MAX_INFLATION` times the file's size (and at least 256 MiB)."""
        budget = max(256 << 20, MAX_INFLATION * self.report.file_size)
        size = header.uncompressed_size
        # A chunk over the per-chunk limit is refused by `decompress`, naming that limit.
        if size <= self._max_chunk and self._inflated + size > budget:
            raise LogError(
                f"{where}: the chunks read so far decompress to more than {budget} bytes, "
                f"{MAX_INFLATION} times the file's size: refused as a decompression bomb"
            )
        raw = decompress(body, header, self._max_chunk, where)
        self._inflated += len(raw)
        return raw

    def _check_record_size(self, opcode: int, length: int, offset: int) -> None:
        limit = self._max_chunk + (1 << 20) if opcode == Opcode.CHUNK else self._max_record
        if length > limit:
            raise LogError(
                f"{self._where(offset)}: record {opcode:#x} declares {length} bytes, more than "
                f"the limit of {limit}; raise the limit only for a file you trust"
            )

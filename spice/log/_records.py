"""The MCAP record layer shared by the writer and the reader.

Records other than messages are built and parsed with the `mcap` library's
record classes; messages inside chunks are packed and unpacked here with
`struct`, since at a million events per run the per-record objects of the
library would dominate the cost.
"""

from __future__ import annotations

import io
import struct
from typing import Any

from mcap.data_stream import ReadDataStream, RecordBuilder
from mcap.opcode import Opcode
from mcap.records import ChunkIndex, McapRecord

__all__ = [
    "MAGIC",
    "MESSAGE_HEADER",
    "RECORD_HEADER",
    "Opcode",
    "encode_message_index",
    "encode_record",
    "parse_chunk_index",
    "parse_record",
]

MAGIC = b"\x89MCAP0\r\n"

#: opcode, record length
RECORD_HEADER = struct.Struct("<BQ")
#: opcode, record length, channel id, sequence, log time, publish time
MESSAGE_HEADER = struct.Struct("<BQHIQQ")

_PARSERS: dict[int, Any] = {}


def _parsers() -> dict[int, Any]:
    if not _PARSERS:
        from mcap import records

        for opcode, cls in (
            (Opcode.HEADER, records.Header),
            (Opcode.FOOTER, records.Footer),
            (Opcode.SCHEMA, records.Schema),
            (Opcode.CHANNEL, records.Channel),
            (Opcode.MESSAGE_INDEX, records.MessageIndex),
            (Opcode.METADATA, records.Metadata),
            (Opcode.METADATA_INDEX, records.MetadataIndex),
            (Opcode.STATISTICS, records.Statistics),
            (Opcode.SUMMARY_OFFSET, records.SummaryOffset),
            (Opcode.DATA_END, records.DataEnd),
        ):
            _PARSERS[opcode] = cls.read
    return _PARSERS


def encode_record(record: McapRecord) -> bytes:
    """The bytes of one record, opcode and length included."""
    builder = RecordBuilder()
    record.write(builder)
    data: bytes = builder.end()  # type: ignore[no-untyped-call]
    return data


def encode_message_index(channel: int, entries: list[tuple[int, int]]) -> bytes:
    """The bytes of a MessageIndex record: what `encode_record` gives, packed in one call.

    A chunk has an index entry per message; mcap's record builder writes them one
    field at a time, which was a tenth of a log's writing time.
    """
    flat = [v for entry in entries for v in entry]
    body = struct.pack(f"<HI{len(flat)}Q", channel, 8 * len(flat), *flat)
    return struct.pack("<BQ", Opcode.MESSAGE_INDEX, len(body)) + body


def parse_record(opcode: int, body: bytes) -> McapRecord | None:
    """Parse the body of a non-message record; None for opcodes we do not read.

    Raises whatever the `mcap` parser raises on a malformed body; callers turn
    that into a `LogError` with the file and offset.
    """
    if opcode == Opcode.CHUNK_INDEX:
        return parse_chunk_index(body)
    read = _parsers().get(opcode)
    if read is None:
        return None
    record: McapRecord = read(ReadDataStream(io.BytesIO(body)))
    return record


_CHUNK_INDEX_HEAD = struct.Struct("<QQQQI")  # start, end, chunk offset, chunk length, map bytes
_U64 = struct.Struct("<Q")
_U32 = struct.Struct("<I")
_SIZES = struct.Struct("<QQ")  # compressed, uncompressed


def parse_chunk_index(body: bytes) -> ChunkIndex:
    """A ChunkIndex record's body, as `mcap`'s parser reads it, in a few `struct` calls.

    A summary holds one per chunk, and field by field through a stream they
    were a tenth of opening a 10-minute log. Raises ValueError (or
    `struct.error`) on a body that is cut short or whose offsets map is not
    whole entries; bytes after the last field (a later format's) are ignored.
    """
    start, end, offset, length, map_bytes = _CHUNK_INDEX_HEAD.unpack_from(body, 0)
    at = _CHUNK_INDEX_HEAD.size
    if map_bytes % 10 or at + map_bytes > len(body):
        raise ValueError(f"chunk index offsets map of {map_bytes} bytes is not whole entries")
    flat = struct.unpack_from("<" + "HQ" * (map_bytes // 10), body, at)
    at += map_bytes
    (index_length,) = _U64.unpack_from(body, at)
    (name_length,) = _U32.unpack_from(body, at + 8)
    at += 12
    if at + name_length > len(body):
        raise ValueError("chunk index compression name runs past the record")
    compression = str(body[at : at + name_length], "utf-8")
    compressed, uncompressed = _SIZES.unpack_from(body, at + name_length)
    return ChunkIndex(
        message_start_time=start,
        message_end_time=end,
        chunk_start_offset=offset,
        chunk_length=length,
        message_index_offsets=dict(zip(flat[::2], flat[1::2], strict=True)),
        message_index_length=index_length,
        compression=compression,
        compressed_size=compressed,
        uncompressed_size=uncompressed,
    )

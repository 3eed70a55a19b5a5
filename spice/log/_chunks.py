"""Decompress and split chunks, treating every file as untrusted.

Sizes are checked before anything is allocated: a chunk that declares more
decompressed bytes than the limit is refused, and zstd frames are checked for
the content size they declare (the zstd library would otherwise allocate it).
"""

from __future__ import annotations

import struct
import threading
import zlib
from collections.abc import Iterator
from dataclasses import dataclass

import lz4.frame
import zstandard

from spice.errors import LogError
from spice.log._records import MESSAGE_HEADER, RECORD_HEADER, Opcode

__all__ = [
    "INFLATE_FLOOR",
    "MAX_INFLATION",
    "ChunkHeader",
    "MessageBatch",
    "decompress",
    "decompress_prefix",
    "merged",
    "parse_chunk_header",
    "split_chunk",
]

_CHUNK_FIXED = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length
_U64 = struct.Struct("<Q")
_MESSAGE_FIELDS = struct.Struct("<HIQQ")  # channel, sequence, log time, publish time
assert MESSAGE_HEADER.size == RECORD_HEADER.size + _MESSAGE_FIELDS.size
_ZSTD_HEADER_MAX = 18  # bytes of the longest zstd frame header
# One zstd context per thread (a context is not safe to share between threads):
# making a new one for each chunk was a quarter of the decompression time.
_LOCAL = threading.local()


def _zstd() -> zstandard.ZstdDecompressor:
    zstd: zstandard.ZstdDecompressor | None = getattr(_LOCAL, "zstd", None)
    if zstd is None:
        zstd = _LOCAL.zstd = zstandard.ZstdDecompressor()
    return zstd


@dataclass(frozen=True, slots=True)
class ChunkHeader:
    """The fields of a chunk record before its data."""

    start_ns: int
    end_ns: int
    uncompressed_size: int
    crc: int
    compression: str
    data_offset: int
    data_length: int


@dataclass(slots=True)
class MessageBatch:
    """The messages of one chunk that passed the filters, in file order."""

    channels: list[int]
    times: list[int]
    payloads: list[bytes]
    records: list[tuple[int, bytes]]
    """Schema and channel records found in the chunk: (opcode, body)."""


def parse_chunk_header(body: bytes, where: str, *, whole: bool = True) -> ChunkHeader:
    """Parse the fixed part of a chunk record body.

    With `whole=False` the body may stop inside the data (a file cut short
    there): the header must be complete, the data may run past the body, and
    `decompress_prefix` reads what is left of it.
    """
    if len(body) < _CHUNK_FIXED.size:
        raise LogError(f"{where}: chunk record is too short ({len(body)} bytes)")
    start, end, size, crc, name_length = _CHUNK_FIXED.unpack_from(body, 0)
    at = _CHUNK_FIXED.size
    if at + name_length + 8 > len(body):
        raise LogError(f"{where}: chunk compression name runs past the record")
    compression = body[at : at + name_length].decode("utf-8", errors="replace")
    at += name_length
    (data_length,) = _U64.unpack_from(body, at)
    at += 8
    if whole and at + data_length > len(body):
        raise LogError(
            f"{where}: chunk declares {data_length} bytes of data, "
            f"the record holds {len(body) - at}"
        )
    return ChunkHeader(start, end, size, crc, compression, at, data_length)


#: A chunk may inflate to at most this many times its compressed data (and any chunk to
#: `INFLATE_FLOOR`): SPICE's JSON chunks inflate about 5 to 20 times; a few kilobytes
#: declaring 60 MiB are a bomb, not a log.
MAX_INFLATION = 1000
INFLATE_FLOOR = 1 << 20


def _bounded_size(header: ChunkHeader, limit: int, where: str) -> int:
    size = header.uncompressed_size
    if size > limit:
        raise LogError(
            f"{where}: chunk declares {size} bytes uncompressed, more than the limit of "
            f"{limit}; raise max_chunk_bytes only for a file you trust"
        )
    if size > INFLATE_FLOOR and size > MAX_INFLATION * header.data_length:
        raise LogError(
            f"{where}: a chunk of {header.data_length} compressed bytes declares {size} "
            f"uncompressed, more than {MAX_INFLATION} times its size: refused as a "
            "decompression bomb"
        )
    return size


def decompress(body: bytes, header: ChunkHeader, limit: int, where: str) -> bytes:
    """The uncompressed, CRC-checked data of a chunk."""
    size = _bounded_size(header, limit, where)
    data = body[header.data_offset : header.data_offset + header.data_length]
    try:
        if header.compression == "zstd":
            declared = zstandard.frame_content_size(data)
            if declared > size:
                raise LogError(f"{where}: zstd frame declares {declared} bytes, chunk says {size}")
            raw = _zstd().decompress(data, max_output_size=max(size, 1))
        elif header.compression == "lz4":
            raw = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size + 1)
        elif header.compression == "":
            raw = data
        else:
            raise LogError(f"{where}: chunk compression {header.compression!r} is not supported")
    except (zstandard.ZstdError, RuntimeError, ValueError) as err:
        raise LogError(f"{where}: chunk data does not decompress: {err}") from err
    if len(raw) != size:
        raise LogError(f"{where}: chunk decompressed to {len(raw)} bytes, it declares {size}")
    if header.crc and zlib.crc32(raw) != header.crc:
        raise LogError(f"{where}: chunk CRC mismatch, the data is corrupt")
    return bytes(raw)


def decompress_prefix(body: bytes, header: ChunkHeader, limit: int, where: str) -> bytes:
    """What the data of a chunk cut short decompresses to: a prefix of its uncompressed data.

    For a chunk whose record stops inside its data (`parse_chunk_header` with
    `whole=False`). zstd and lz4 are stream formats, so the compressed bytes
    that are there give the first part of the records, the last one usually
    incomplete. No CRC check (the CRC covers the whole data). The bounds of
    `decompress`: a chunk declaring more than `limit` bytes is refused, a zstd
    frame declaring more than the chunk is refused, and zstd and lz4 stop at
    the size the chunk declares. Data cut inside the zstd frame header gives
    nothing; data that does not decompress raises `LogError`.
    """
    size = _bounded_size(header, limit, where)
    data = body[header.data_offset : header.data_offset + header.data_length]
    try:
        if header.compression == "zstd":
            try:
                declared = zstandard.frame_content_size(data)
            except zstandard.ZstdError:
                if len(data) < _ZSTD_HEADER_MAX:  # cut inside the frame header
                    return b""
                raise
            if declared > size:
                raise LogError(f"{where}: zstd frame declares {declared} bytes, chunk says {size}")
            with _zstd().stream_reader(data, read_across_frames=False) as reader:
                raw = reader.read(size)
        elif header.compression == "lz4":
            raw = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size)
        elif header.compression == "":
            raw = data
        else:
            raise LogError(f"{where}: chunk compression {header.compression!r} is not supported")
    except (zstandard.ZstdError, RuntimeError, ValueError) as err:
        raise LogError(f"{where}: chunk data does not decompress: {err}") from err
    return bytes(raw)


def split_chunk(
    raw: bytes,
    wanted: set[int] | None,
    start_ns: int,
    end_ns: int,
    where: str,
) -> MessageBatch:
    """Split uncompressed chunk data into messages within [start_ns, end_ns).

    `wanted` is the set of channel ids to keep, or None for all. Schema and
    channel records are returned too, for the caller to register.
    """
    channels: list[int] = []
    times: list[int] = []
    payloads: list[bytes] = []
    records: list[tuple[int, bytes]] = []
    at, end = 0, len(raw)
    unpack_record, unpack_message = RECORD_HEADER.unpack_from, _MESSAGE_FIELDS.unpack_from
    message, fields = Opcode.MESSAGE, _MESSAGE_FIELDS.size
    try:
        while at < end:
            opcode, length = unpack_record(raw, at)
            body = at + RECORD_HEADER.size
            at = body + length
            if at > end:
                raise LogError(f"{where}: a record inside the chunk runs past its end")
            if opcode == message:
                channel, _, t, _ = unpack_message(raw, body)
                if start_ns <= t < end_ns and (wanted is None or channel in wanted):
                    channels.append(channel)
                    times.append(t)
                    payloads.append(raw[body + fields : at])
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                records.append((opcode, raw[body:at]))
    except struct.error as err:
        raise LogError(f"{where}: chunk data is malformed: {err}") from err
    return MessageBatch(channels, times, payloads, records)


def merged(group: list[MessageBatch]) -> Iterator[MessageBatch]:
    """One batch per group of chunks that overlap in time, its messages sorted by time."""
    if len(group) <= 1:
        yield from group
        return
    rows = sorted((t, n, i) for n, batch in enumerate(group) for i, t in enumerate(batch.times))
    yield MessageBatch(
        [group[n].channels[i] for _, n, i in rows],
        [t for t, _, _ in rows],
        [group[n].payloads[i] for _, n, i in rows],
        [],
    )

"""Salvaging a cut MCAP file of another writer: complete records up to the cut, within bounds."""

from __future__ import annotations

import time
from pathlib import Path

import lz4.frame
import pytest
import zstandard
from mcap.records import Chunk
from mcap.writer import CompressionType, Writer

from spice.errors import LogError
from spice.log import SalvagedChannel, SalvagedMessage, mcap_is_cut, salvage_records
from spice.log._chunks import decompress_prefix, parse_chunk_header
from spice.log._records import MAGIC, encode_record


def foreign_file(path: Path, compression: CompressionType) -> list[tuple[int, int, bytes]]:
    """A two-topic file in small chunks, as a rosbag2 MCAP bag is; its (channel, time, data)."""
    messages = []
    with path.open("wb") as f:
        writer = Writer(f, chunk_size=2000, compression=compression)
        writer.start("ros2", "test")
        schema = writer.register_schema("pkg/msg/A", "ros2msg", b"int32 a\n")
        channels = [writer.register_channel(f"/t{i}", "cdr", schema) for i in range(2)]
        for i in range(400):
            data = bytes([i % 256]) * (5 + i % 40)
            writer.add_message(channels[i % 2], 1000 + i, data, 1000 + i)
            messages.append((channels[i % 2], 1000 + i, data))
        writer.finish()
    return messages


def salvaged(path: Path) -> tuple[list[SalvagedChannel], list[tuple[int, int, bytes]], str]:
    records = salvage_records(path)
    items = list(records)
    channels = [r for r in items if isinstance(r, SalvagedChannel)]
    found = [(r.channel, r.log_time, r.data) for r in items if isinstance(r, SalvagedMessage)]
    assert not records.unreadable
    return channels, found, records.why


@pytest.mark.parametrize("compression", list(CompressionType))
def test_a_cut_file_gives_its_messages_up_to_the_cut(
    compression: CompressionType, tmp_path: Path
) -> None:
    whole = tmp_path / "whole.mcap"
    messages = foreign_file(whole, compression)
    data = whole.read_bytes()
    channels, found, why = salvaged(whole)
    assert found == messages and why == "" and not mcap_is_cut(whole)
    # the summary repeats the channels: records are given as the file holds them
    assert {(c.topic, c.schema_name, c.schema_encoding, c.schema_data) for c in channels} == {
        ("/t0", "pkg/msg/A", "ros2msg", b"int32 a\n"),
        ("/t1", "pkg/msg/A", "ros2msg", b"int32 a\n"),
    }
    cut = tmp_path / "cut.mcap"
    counts, reasons = [0], set()
    for size in range(len(MAGIC), len(data) - 1, len(data) // 23):
        cut.write_bytes(data[:size])
        _, found, why = salvaged(cut)
        assert mcap_is_cut(cut)
        assert found == messages[: len(found)]  # a prefix, nothing invented
        assert len(found) >= counts[-1]
        counts.append(len(found))
        reasons.add(why.split(" at byte")[0])
    assert len({n for n in counts if 0 < n < len(messages)}) >= 5
    assert "a chunk is cut" in reasons


def test_a_chunk_cut_short_gives_the_records_that_decompress(tmp_path: Path) -> None:
    # 360 kB: several zstd blocks and lz4 blocks, each decoded only when whole
    raw = b"".join(
        b"\x05" + (72).to_bytes(8, "little") + i.to_bytes(22, "little") + bytes([i % 251]) * 50
        for i in range(5000)
    )
    for compression, packed in (
        ("zstd", zstandard.ZstdCompressor().compress(raw)),
        ("lz4", lz4.frame.compress(raw)),
        ("", raw),
    ):
        body = encode_record(Chunk(compression, packed, 1, 0, 0, len(raw)))[9:]
        for keep in (len(body) - len(packed) + 3, len(body) // 2, len(body) - 1):
            header = parse_chunk_header(body[:keep], "x", whole=False)
            prefix = decompress_prefix(body[:keep], header, 1 << 20, "x")
            assert raw.startswith(prefix)
        assert len(prefix) > len(raw) // 2


def test_a_cut_chunk_declaring_more_than_the_limit_is_refused_at_once() -> None:
    body = encode_record(Chunk("zstd", b"\0" * 32, 1, 0, 0, 1 << 40))[9:60]
    header = parse_chunk_header(body, "bad.mcap: at byte 8", whole=False)
    started = time.perf_counter()
    with pytest.raises(LogError, match=r"bad\.mcap: at byte 8: .*limit"):
        decompress_prefix(body, header, 64 << 20, "bad.mcap: at byte 8")
    assert time.perf_counter() - started < 0.5


def test_a_cut_bomb_stops_at_the_size_its_chunk_declares() -> None:
    zeros = b"\0" * (200 << 20)
    streamed = zstandard.ZstdCompressor(write_content_size=False).compressobj()
    for compression, packed in (
        ("zstd", streamed.compress(zeros) + streamed.flush()),
        ("lz4", lz4.frame.compress(zeros)),
    ):
        body = encode_record(Chunk(compression, packed, 1, 0, 0, 1000))[9:]
        header = parse_chunk_header(body[:-1], "x", whole=False)
        assert len(decompress_prefix(body[:-1], header, 64 << 20, "x")) <= 1000
    framed = zstandard.ZstdCompressor().compress(zeros)
    body = encode_record(Chunk("zstd", framed, 1, 0, 0, 1000))[9:-1]
    with pytest.raises(LogError, match="zstd frame declares"):
        decompress_prefix(body, parse_chunk_header(body, "x", whole=False), 64 << 20, "x")


def test_a_corrupt_chunk_is_listed_and_reading_goes_on(tmp_path: Path) -> None:
    whole = tmp_path / "whole.mcap"
    messages = foreign_file(whole, CompressionType.ZSTD)
    data = bytearray(whole.read_bytes())
    first_chunk = data.index(b"zstd", len(MAGIC)) + 30  # inside the first chunk's data
    data[first_chunk] ^= 0xFF
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data[: len(data) * 3 // 4]))
    records = salvage_records(bad)
    found = [r for r in records if isinstance(r, SalvagedMessage)]
    assert len(records.unreadable) == 1 and "bad.mcap: at byte" in records.unreadable[0]
    assert found and (found[0].channel, found[0].log_time, found[0].data) in messages[1:]


def test_not_mcap_and_too_short(tmp_path: Path) -> None:
    path = tmp_path / "x.mcap"
    path.write_bytes(b"not mcap at all")
    assert mcap_is_cut(path) and salvaged(path)[1:] == ([], "")
    path.write_bytes(MAGIC + b"\x01\x02")
    assert salvaged(path)[2] == "a record header is cut at byte 8"

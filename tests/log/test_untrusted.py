"""Malformed files give a LogError naming the file and offset, fast and without huge allocations."""

from __future__ import annotations

import struct
import time
import zlib
from pathlib import Path

import msgspec
import pytest
import zstandard
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.records import Chunk

from spice.errors import LogError
from spice.events import Pose, schema_bytes
from spice.log import LogReader, LogWriter
from spice.log._records import MAGIC, encode_record


def small_log(tmp_path: Path) -> bytes:
    path = tmp_path / "ok.mcap"
    with LogWriter(path, overwrite=True, chunk_bytes=300, flush_wall_s=None) as log:
        for i in range(40):
            log.write(Pose(t_ns=i, source="sim", carrier="c", x=i, y=0.0, theta=0.0))
    return path.read_bytes()


def foreign_log_without_crcs(tmp_path: Path) -> bytes:
    """A file whose corruption no CRC catches, so the parsers see the damage."""
    from mcap.writer import Writer

    path = tmp_path / "nocrc.mcap"
    with path.open("wb") as f:
        writer = Writer(f, chunk_size=300, enable_crcs=False)
        writer.start()
        schema = writer.register_schema(Pose.schema_name, "jsonschema", schema_bytes(Pose))
        channel = writer.register_channel(Pose.topic, "json", schema)
        writer.add_metadata("m", {"k": "v"})
        for i in range(40):
            pose = Pose(t_ns=i, source="sim", carrier="c", x=i, y=0.0, theta=0.0)
            writer.add_message(channel, i, msgspec.json.encode(pose), i)
        writer.finish()
    return path.read_bytes()


def read_all(path: Path) -> int:
    with LogReader(path) as reader:
        n = len(list(reader.events())) + len(list(reader.events([Pose.topic], 5, 30)))
        return n + len(reader.topics()) + len(reader.metadata()) + bool(reader.time_range())


def unreadable_chunk(path: Path) -> str:
    """Read all of a file whose only chunk cannot be read: nothing comes of it, and the
    reader says where and why its readable part ended (at byte 8, the chunk)."""
    assert read_all(path) == 0
    with LogReader(path) as reader:
        assert list(reader.events()) == []
        report = reader.report
    assert not report.clean and report.corrupt_at == 8 and report.end_offset == 8
    assert report.end_reason.startswith("the chunk at byte 8 cannot be read (")
    return report.end_reason


def with_chunk(tmp_path: Path, chunk: Chunk) -> Path:
    path = tmp_path / "bad.mcap"
    path.write_bytes(MAGIC + encode_record(chunk))
    return path


def test_a_chunk_declaring_a_terabyte_is_refused_at_once(tmp_path: Path) -> None:
    chunk = Chunk("zstd", b"\0" * 32, 1, 0, 0, 1 << 40)
    path = with_chunk(tmp_path, chunk)
    started = time.perf_counter()
    assert "limit" in unreadable_chunk(path)
    assert time.perf_counter() - started < 0.5


def test_a_zstd_frame_larger_than_its_chunk_is_refused(tmp_path: Path) -> None:
    bomb = zstandard.ZstdCompressor().compress(b"\0" * (200 << 20))
    chunk = Chunk("zstd", bomb, 1, 0, 0, 1000)
    started = time.perf_counter()
    assert "zstd frame declares" in unreadable_chunk(with_chunk(tmp_path, chunk))
    assert time.perf_counter() - started < 0.5


def test_a_lying_lz4_chunk_is_refused(tmp_path: Path) -> None:
    import lz4.frame

    data = lz4.frame.compress(b"\0" * (50 << 20))
    assert "decompressed to" in unreadable_chunk(
        with_chunk(tmp_path, Chunk("lz4", data, 1, 0, 0, 1000))
    )


def test_a_corrupt_chunk_crc_is_an_error(tmp_path: Path) -> None:
    raw = b"\x05" + struct.pack("<Q", 22) + b"\0" * 22
    chunk = Chunk("", raw, 0, 0, zlib.crc32(raw) ^ 1, len(raw))
    assert "CRC" in unreadable_chunk(with_chunk(tmp_path, chunk))


def test_a_huge_record_is_refused_without_reading_it(tmp_path: Path) -> None:
    path = tmp_path / "bad.mcap"
    body = b"\0" * (2 << 20)
    path.write_bytes(MAGIC + struct.pack("<BQ", 0x0C, len(body)) + body)
    with (
        LogReader(path, max_record_bytes=1 << 20) as reader,
        pytest.raises(LogError, match="more than the limit"),
    ):
        reader.metadata()


def test_a_record_longer_than_the_file_is_a_truncated_tail(tmp_path: Path) -> None:
    path = tmp_path / "cut.mcap"
    path.write_bytes(MAGIC + struct.pack("<BQ", 0x06, 1 << 50) + b"\0" * 10)
    with LogReader(path) as reader:
        assert list(reader.events()) == []
        assert "cut off" in reader.report.end_reason


@pytest.mark.parametrize("content", [b"", b"hello", b"\x89MCAP0\r", b"{}" * 100])
def test_not_mcap(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "x.mcap"
    path.write_bytes(content)
    with pytest.raises(LogError, match=r"x\.mcap: not an MCAP file"):
        LogReader(path)


def test_missing_file_and_folder(tmp_path: Path) -> None:
    with pytest.raises(LogError, match="no such file"):
        LogReader(tmp_path / "nope.mcap")
    with pytest.raises(LogError, match="is a folder"):
        LogReader(tmp_path)


@settings(max_examples=400, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), crcs=st.booleans())
def test_damaged_bytes_give_events_or_a_log_error_with_the_offset(
    tmp_path: Path, data: st.DataObject, crcs: bool
) -> None:
    original = small_log(tmp_path) if crcs else foreign_log_without_crcs(tmp_path)
    damaged = bytearray(original)
    for _ in range(data.draw(st.integers(1, 6))):
        at = data.draw(st.integers(0, len(damaged) - 1))
        damaged[at] = data.draw(st.integers(0, 255))
    if data.draw(st.booleans()):
        damaged = damaged[: data.draw(st.integers(8, len(damaged)))]
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(damaged))
    try:
        read_all(path)
    except LogError as err:
        assert str(err).startswith(f"{path}: ")
        assert "at byte" in str(err) or "not an MCAP file" in str(err)


def test_plain_mcap_reader_fails_on_a_crashed_file_where_ours_streams(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    path = tmp_path / "crashed.mcap"
    log = LogWriter(path, flush_wall_s=None, chunk_bytes=256)
    events = [Pose(t_ns=i, source="sim", carrier="c", x=i, y=0.0, theta=0.0) for i in range(50)]
    log.write_all(events)
    log.flush()  # the process dies here: no summary, no footer
    with path.open("rb") as f, pytest.raises(Exception):  # noqa: B017
        list(make_reader(f).iter_messages())
    with LogReader(path) as reader:
        assert list(reader.events()) == events
        assert not reader.clean


def _bomb(path: Path, chunks: int, size: int) -> Path:
    """A valid MCAP file of `chunks` chunks, each one message of `size` bytes of spaces: a
    few kilobytes on disk that would decompress to chunks x size bytes."""
    from mcap.writer import CompressionType, Writer

    with path.open("wb") as f:
        writer = Writer(f, chunk_size=1 << 10, compression=CompressionType.ZSTD)
        writer.start()
        schema = writer.register_schema(Pose.schema_name, "jsonschema", schema_bytes(Pose))
        channel = writer.register_channel(Pose.topic, "json", schema)
        payload = b" " * size
        for i in range(chunks):
            writer.add_message(channel, i, payload, i)
        writer.finish()
    return path


def test_a_decompression_bomb_is_refused_fast(tmp_path: Path) -> None:
    """Issue 17 item 8: honest zstd chunks of 60 MiB in a few kilobytes each."""
    path = _bomb(tmp_path / "bomb.mcap", chunks=4, size=60 << 20)
    assert path.stat().st_size < 100_000
    started = time.perf_counter()
    with LogReader(path) as reader:
        counts = reader.topics()  # from the summary: nothing is decompressed
        events = list(reader.events())
        report = reader.report
    assert time.perf_counter() - started < 2.0
    assert counts == {Pose.topic: 4} and events == []
    assert "more than 1000 times its size: refused as a decompression bomb" in report.end_reason
    assert report.corrupt_at is not None and not report.clean


def test_many_small_chunks_cannot_inflate_the_file_past_its_budget(tmp_path: Path) -> None:
    """Under the per-chunk floor (1 MiB) any ratio passes; the file as a whole is bounded."""
    path = _bomb(tmp_path / "many.mcap", chunks=300, size=(1 << 20) - 4096)
    with LogReader(path) as reader:
        list(reader.events())
        report = reader.report
    assert "the chunks read so far decompress to more than" in report.end_reason
    assert report.corrupt_at is not None

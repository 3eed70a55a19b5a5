"""The channels that hold no event (the viewer's) fill chunks of their own, which may span
longer than the events' chunks; every message reads back in order either way."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader

from spice.events import Heartbeat
from spice.kernel.config import RunConfig
from spice.log import LogReader, LogWriter
from spice.runtime.simulation import simulate

_S = 1_000_000_000


def _chunks(path: Path) -> list[tuple[set[str], int, int]]:
    """(topics, first log time, last log time) of each chunk, from the summary."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        channels = summary.channels
        return [
            ({channels[c].topic for c in index.message_index_offsets},
             index.message_start_time, index.message_end_time)
            for index in summary.chunk_indexes
        ]  # fmt: skip


def test_side_chunks_span_their_own_run_time(tmp_path: Path) -> None:
    path = tmp_path / "x.mcap"
    with LogWriter(path, flush_run_ns=_S, side_run_ns=10 * _S, flush_wall_s=None) as log:
        scene = log.add_channel("/scene/x", "x", b"{}")
        for i in range(300):  # 30 s at 10 Hz
            log.write(Heartbeat(t_ns=i * _S // 10, source="a"))
            log.write_message(scene, i * _S // 10, b'{"i":%d}' % i)
    chunks = _chunks(path)
    events = [(a, b) for topics, a, b in chunks if topics == {"/fleet/heartbeat"}]
    side = [(a, b) for topics, a, b in chunks if topics == {"/scene/x"}]
    assert len(events) + len(side) == len(chunks)  # never mixed
    assert len(events) == 30 and all(b - a < _S for a, b in events)
    assert len(side) == 3 and all(9 * _S < b - a < 10 * _S for a, b in side)
    with open(path, "rb") as f:
        got = [m.data for _, c, m in make_reader(f).iter_messages(topics=["/scene/x"])]
    assert got == [b'{"i":%d}' % i for i in range(300)]


def test_a_run_in_virtual_time_keeps_a_minute_of_scene_per_chunk(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    simulate(RunConfig(carriers=2, duration_s=150, seed=2), path)
    chunks = _chunks(path)
    side = [b - a for topics, a, b in chunks if all(t.startswith("/scene/") for t in topics)]
    events = [b - a for topics, a, b in chunks if not any(t.startswith("/scene/") for t in topics)]
    assert len(side) + len(events) == len(chunks)
    assert len(side) == 3 and max(side) > 50 * _S and max(events) < 10 * _S
    with LogReader(path) as log:  # the events read back whole, the scene's chunks skipped
        assert not log.report.unknown and log.time_range() is not None

"""A crashed file read from a time on: channels defined in chunks before that time are
still known (their definitions travel in the chunk of their first message)."""

from __future__ import annotations

from pathlib import Path

from spice.events import Heartbeat, Pose
from spice.log import LogReader, LogWriter

_S = 1_000_000_000


def test_a_window_after_a_channels_first_chunk_reads_its_later_messages(tmp_path: Path) -> None:
    path = tmp_path / "crashed.mcap"
    log = LogWriter(path, flush_run_ns=_S, flush_wall_s=None)
    for i in range(50):
        t = i * 200_000_000
        log.write(Pose(t_ns=t, source="sim", carrier="a", x=0.1 * i, y=0.0, theta=0.0))
        log.write(Heartbeat(t_ns=t, source="a"))
    log.flush()  # never closed: no summary, read by streaming
    with LogReader(path) as reader:
        assert not reader.clean
        late = list(reader.events(start_ns=6 * _S))
        raw = [(c.topic, t) for c, t, _ in reader.raw(None, 6 * _S)]
    assert {type(e) for e in late} == {Pose, Heartbeat}
    assert [e.t_ns for e in late] == sorted(e.t_ns for e in late)
    assert min(e.t_ns for e in late) == 6 * _S and len(late) == 2 * 20
    assert len(raw) == 40 and raw[0] == ("/fleet/pose", 6 * _S)

"""Events written to a log read back equal, field for field, in order."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spice.errors import LogError
from spice.events import Event, Pose, RunEnded, StateChanged
from spice.log import LogReader, LogWriter, read_events
from tests.strategies import event_sequences

_S = 1_000_000_000


def poses(n: int, step_ns: int = 100_000_000) -> list[Event]:
    return [
        Pose(
            t_ns=i * step_ns,
            source="sim",
            carrier=f"polybot{i % 5:02d}",
            x=i / 7,
            y=-i / 3,
            theta=0.5,
        )
        for i in range(n)
    ]


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(events=event_sequences(), chunk_bytes=st.sampled_from([64, 4096, 1 << 20]))
def test_any_sequence_roundtrips(tmp_path: Path, events: list[Event], chunk_bytes: int) -> None:
    path = tmp_path / "run.mcap"
    with LogWriter(path, overwrite=True, chunk_bytes=chunk_bytes, flush_wall_s=None) as log:
        log.write_all(events)
    with LogReader(path) as reader:
        assert reader.clean
        back = list(reader.events())
        assert reader.report.unknown == {} and reader.report.unreadable == {}
    assert back == events
    assert [type(e) for e in back] == [type(e) for e in events]


@settings(max_examples=30, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(events=event_sequences(), cut=st.floats(0, 1))
def test_a_cut_file_reads_as_a_prefix(tmp_path: Path, events: list[Event], cut: float) -> None:
    path = tmp_path / "run.mcap"
    with LogWriter(path, overwrite=True, chunk_bytes=256, flush_wall_s=None) as log:
        log.write_all(events)
    data = path.read_bytes()
    cut_path = tmp_path / "cut.mcap"
    cut_path.write_bytes(data[: max(8, int(len(data) * cut))])
    with LogReader(cut_path) as reader:
        back = list(reader.events())
    assert back == events[: len(back)]


def test_every_truncation_point_gives_an_exact_prefix(tmp_path: Path) -> None:
    events = poses(300)
    path = tmp_path / "run.mcap"
    with LogWriter(path, chunk_bytes=1024, flush_wall_s=None) as log:
        log.write_all(events)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    best = 0
    for end in range(8, len(data), 7):
        cut.write_bytes(data[:end])
        with LogReader(cut) as reader:
            back = list(reader.events())
            assert not reader.clean
            assert reader.report.end_offset <= end
        assert back == events[: len(back)]
        assert len(back) >= best  # more bytes never read fewer events
        best = len(back)
    assert best > 250


def test_topic_and_time_filters(tmp_path: Path) -> None:
    events: list[Event] = []
    for i in range(100):
        events.append(Pose(t_ns=i * _S // 10, source="sim", carrier="a", x=i, y=0, theta=0))
        if i % 10 == 0:
            events.append(StateChanged(t_ns=i * _S // 10, source="a", old="X", new="Y"))
    path = tmp_path / "run.mcap"
    with LogWriter(path, flush_wall_s=None, chunk_bytes=512) as log:
        log.write_all(events)
    with LogReader(path) as reader:
        states = list(reader.events(["/fleet/state_changed"]))
        window = list(reader.events(start_ns=2 * _S, end_ns=3 * _S))
        both = list(reader.events(["/fleet/pose"], start_ns=9 * _S))
    assert states == [e for e in events if isinstance(e, StateChanged)]
    assert window == [e for e in events if 2 * _S <= e.t_ns < 3 * _S]
    assert both == [e for e in events if isinstance(e, Pose) and e.t_ns >= 9 * _S]


def test_filters_on_a_file_without_summary(tmp_path: Path) -> None:
    events = [*poses(50), RunEnded(t_ns=50 * _S // 10, source="runtime", reason="completed")]
    path = tmp_path / "run.mcap"
    log = LogWriter(path, flush_wall_s=None, chunk_bytes=256)
    log.write_all(events)
    log.flush()  # never closed, as after a crash
    with LogReader(path) as reader:
        assert not reader.clean
        assert list(reader.events(["/run/ended"])) == events[-1:]
        assert list(reader.events(start_ns=_S, end_ns=2 * _S)) == events[10:20]
        assert reader.topics() == {"/fleet/pose": 50, "/run/ended": 1}


def test_metadata_roundtrips(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    with LogWriter(path, metadata={"seed": "1", "inputs": "runtime"}) as log:
        log.add_metadata("spice.end", {"wall_s": "0.5"})
    with LogReader(path) as reader:
        assert reader.metadata() == {
            "spice.run": {"seed": "1", "inputs": "runtime"},
            "spice.end": {"wall_s": "0.5"},
        }


def test_out_of_order_events_are_refused_and_the_log_stays_readable(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    events = poses(3)
    with LogWriter(path, flush_wall_s=None) as log:
        log.write_all(events)
        with pytest.raises(LogError, match="log-time order"):
            log.write(Pose(t_ns=0, source="sim", carrier="a", x=0, y=0, theta=0))
    assert read_events(path) == events


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_non_finite_numbers_are_refused(tmp_path: Path, value: float) -> None:
    path = tmp_path / "run.mcap"
    with LogWriter(path) as log, pytest.raises(LogError, match=r"Pose\.x"):
        log.write(Pose(t_ns=0, source="sim", carrier="a", x=value, y=0, theta=0))
    assert read_events(path) == []


def test_an_existing_file_is_not_overwritten(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    path.write_bytes(b"precious")
    with pytest.raises(LogError, match="exists"):
        LogWriter(path)
    assert path.read_bytes() == b"precious"


def test_run_time_window_closes_chunks(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    with LogWriter(path, flush_wall_s=None) as log:
        log.write_all(poses(100))  # 10 s of run time
        assert path.stat().st_size > 1000  # chunks reach the file while writing
    with LogReader(path) as reader:
        assert len(reader._chunk_indexes) == 10
        assert all(c.message_end_time - c.message_start_time < _S for c in reader._chunk_indexes)


def test_wall_time_window_closes_chunks(tmp_path: Path) -> None:
    clock = iter(range(1000))
    path = tmp_path / "run.mcap"
    with LogWriter(path, flush_wall_s=0.1, wall_clock=lambda: next(clock) * 0.05) as log:
        log.write_all(poses(20, step_ns=1))  # all within 20 ns of run time
    with LogReader(path) as reader:
        assert len(reader._chunk_indexes) >= 5
        assert list(reader.events()) == poses(20, step_ns=1)


@given(
    channel=st.integers(0, 0xFFFF),
    entries=st.lists(st.tuples(st.integers(0, 2**64 - 1), st.integers(0, 2**64 - 1))),
)
def test_the_packed_message_index_is_mcaps_record(
    channel: int, entries: list[tuple[int, int]]
) -> None:
    from mcap.records import MessageIndex

    from spice.log._records import encode_message_index, encode_record

    expected = encode_record(MessageIndex(channel_id=channel, records=entries))
    assert encode_message_index(channel, entries) == expected

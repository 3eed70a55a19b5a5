"""Log times are run time plus the run's clock origin (its wall-clock start); the reader
gives and takes run time whatever the origin, in clean and in crashed files."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from spice.errors import ConfigError
from spice.events import Heartbeat
from spice.kernel.config import RunConfig
from spice.log import LogReader, LogWriter, RunMetadata
from spice.log.clock import run_start
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate

_S = 1_000_000_000
ORIGIN = 1_798_000_000 * _S + 250_000_000


def _write(path: Path, origin: int | None, *, close: bool = True) -> None:
    log = LogWriter(
        path, metadata=RunMetadata(run_id="r", clock_origin_ns=origin), chunk_bytes=300,
        flush_run_ns=_S, flush_wall_s=None,
    )  # fmt: skip
    for i in range(40):
        log.write(Heartbeat(t_ns=i * 250_000_000, source=f"a{i % 3}"))
    log.flush()
    if close:
        log.close()


@pytest.mark.parametrize("origin", [None, 0, ORIGIN])
@pytest.mark.parametrize("clean", [True, False])
def test_the_reader_speaks_run_time(tmp_path: Path, origin: int | None, clean: bool) -> None:
    path = tmp_path / "log.mcap"
    _write(path, origin, close=clean)
    with LogReader(path) as log:
        assert log.clean is clean
        assert log.clock_origin_ns == (origin or 0)
        assert log.time_range() == (0, 39 * 250_000_000)
        window = [e.t_ns for e in log.events(start_ns=2 * _S, end_ns=3 * _S)]
        raw = [t for _, t, _ in log.raw(None, 2 * _S, 3 * _S)]
        if clean:
            spans = log.chunk_spans()
            assert spans[0][0] == 0 and spans[-1][1] == 39 * 250_000_000
    assert window == raw == [2 * _S + k * 250_000_000 for k in range(4)]


def test_a_writer_refuses_a_message_on_an_event_channel(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "x.mcap", flush_wall_s=None) as log:
        log.write(Heartbeat(t_ns=0, source="a"))
        with pytest.raises(Exception, match="not made by add_channel"):
            log.write_message(0, 1, b"{}")


def test_a_run_starts_at_the_wall_clock_without_source_date_epoch(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    config = RunConfig(carriers=2, duration_s=20, seed=4)
    before = int(time.time())
    simulate(config, tmp_path / "a.mcap")
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    simulate(config, tmp_path / "b.mcap")
    with LogReader(tmp_path / "a.mcap") as a, LogReader(tmp_path / "b.mcap") as b:
        assert before * _S <= a.clock_origin_ns <= (int(time.time()) + 1) * _S
        assert b.clock_origin_ns == 1_700_000_000 * _S
        assert b.run_metadata().created_at == "2023-11-14T22:13:20+00:00"
        # The origin moves the timeline only: the same events, the same decisions.
        assert list(a.events()) == list(b.events())
    assert replay(tmp_path / "a.mcap").digest == replay(tmp_path / "b.mcap").digest


@pytest.mark.parametrize("value", ["soon", "-5", "1.5"])
def test_a_bad_source_date_epoch_is_one_line(monkeypatch: pytest.MonkeyPatch, value: str) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", value)
    with pytest.raises(ConfigError, match=f"SOURCE_DATE_EPOCH={value!r}: expected whole seconds"):
        run_start()

"""A log read for serving is in time order, a crashed one too: its scene's chunks come
after the events' chunks they overlap, in the file."""

from __future__ import annotations

from pathlib import Path

from spice.floor import load_map
from spice.live.recording import load_recording
from spice.log import LogReader, LogWriter
from spice.scenario import load_scenario
from spice.scene import ScenePainter

_S = 1_000_000_000


def test_a_crashed_log_with_a_scene_is_served_in_time_order(recorded: Path, tmp_path: Path) -> None:
    with LogReader(recorded) as log:
        events = list(log.events())
        metadata = log.metadata()["spice.run"]
    scenario = load_scenario("lab")
    crashed = tmp_path / "crashed.mcap"
    writer = LogWriter(crashed, metadata=metadata, flush_run_ns=_S, flush_wall_s=None)
    writer.observe(ScenePainter(writer, scenario, load_map(scenario.floor)))
    writer.write_all(events)
    writer.flush()  # never closed: no summary, read in file order
    with LogReader(crashed) as log:
        assert not log.clean
        in_file = [t for _, t, _ in log.raw()]
    assert in_file != sorted(in_file)  # the overlapping chunks, as the file holds them

    def no_scene(log: LogReader) -> tuple[None, None]:
        raise AssertionError("the log has its scene")

    served = load_recording(crashed, no_scene)
    whole = load_recording(recorded, no_scene)
    assert served.times == sorted(served.times) and served.events == len(events)
    assert sorted(zip(served.times, served.payloads, strict=True)) == sorted(
        zip(whole.times, whole.payloads, strict=True)
    )

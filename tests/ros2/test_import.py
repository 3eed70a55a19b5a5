"""`spice import`: a Humble bag and an MCAP bag of the scripted lab, checked against the bag
read with rosbags alone."""

from __future__ import annotations

import json
from pathlib import Path

import duckdb
import pytest
from rosbags.rosbag2 import Reader

from spice.analysis.ingest import ingest_runs
from spice.cli import main
from spice.events import Pose, RawMessage, RecordedTransition, RunStarted, StateChanged
from spice.log import LogReader, read_events
from spice.ros2.importer import import_bag
from spice.ros2.types import typestore
from tests.ros2.bags import UNKNOWN_TYPE, Fixture

_NS = 1_000_000_000


def _metrics(log: Path, capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, object]:
    capsys.readouterr()
    assert main(["metrics", str(log), "--json", *args]) == 0
    out: dict[str, object] = json.loads(capsys.readouterr().out)
    return out


def _task_done_direct(bag: Path, window_s: float) -> tuple[int, float, float]:
    """Straight from the bag with rosbags: Task_done messages in the last `window_s` before the
    bag's last message, the mean of their `total_time`, and the mean time since the same
    carrier's latest Task_start of the same task id."""
    store = typestore()
    starts: dict[tuple[str, int], int] = {}
    done: list[tuple[int, int, int | None]] = []
    end = 0
    with Reader(bag) as reader:
        for conn, t, data in reader.messages():
            end = max(end, t)
            if conn.msgtype != "spice_msgs/msg/TaskData":
                continue
            m = store.deserialize_cdr(data, conn.msgtype)
            key = (m.robot_id.id, m.task_id)
            if m.task_state == "Task_start":
                starts[key] = t
            elif m.task_state == "Task_done":
                done.append((t, m.total_time, starts.get(key)))
    inside = [(t, total, s) for t, total, s in done if end - round(window_s * _NS) <= t <= end]
    mean_total = sum(total for _, total, _ in inside) / len(inside)
    times = [(t - s) / _NS for t, _, s in inside if s is not None]
    return len(inside), mean_total, sum(times) / len(times)


def test_a_humble_bag_gives_the_tasks_and_task_time_of_its_task_data(
    humble_bag: Fixture, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "real.mcap"
    assert main(["import", str(humble_bag.path), "-o", str(log), "--no-progress"]) == 0
    metrics = _metrics(log, capsys)  # the report's window: the last 600 s
    count, mean_total, mean_elapsed = _task_done_direct(humble_bag.path, 600.0)
    assert count >= 10
    assert metrics["tasks_completed"] == count
    # total_time is whole seconds the robot measured; the log's times are the bag's
    assert metrics["mean_task_time_s"] == pytest.approx(mean_elapsed, abs=1e-9)
    assert abs(metrics["mean_task_time_s"] - mean_total) < 1.0  # type: ignore[operator]


def test_every_message_is_accounted_for_per_topic(humble_bag: Fixture, tmp_path: Path) -> None:
    report = import_bag(humble_bag.path, tmp_path / "real.mcap")
    assert {name: c.read for name, c in report.topics.items()} == humble_bag.counts
    for counts in report.topics.values():
        assert counts.lost == 0 and counts.unreadable == 0 and counts.skipped == 0
    with LogReader(tmp_path / "real.mcap") as log:
        events = list(log.events())
        meta = log.metadata()["spice.run"]
    raw = [e for e in events if isinstance(e, RawMessage)]
    assert len(raw) == sum(c.raw + c.unreadable for c in report.topics.values())
    transitions = sum(n for t, n in humble_bag.counts.items() if t.endswith("transition_event"))
    assert sum(isinstance(e, StateChanged) for e in events) == transitions
    assert sum(isinstance(e, RecordedTransition) for e in events) == transitions
    assert meta["origin"] == "real" and meta["imported_from"] == str(humble_bag.path.resolve())
    assert meta["inputs"].split(",")[0] == "tf"
    assert {"polybot03", "lid_cell"} <= set(meta["inputs"].split(","))
    header = events[0]
    assert isinstance(header, RunStarted) and header.carriers == 6 and header.scenario == "lab"


def test_poses_compose_chains_and_namespaced_frames(humble_bag: Fixture, tmp_path: Path) -> None:
    """Every carrier's poses follow the scripted motion, whatever its frames look like."""
    import numpy as np

    from tests.ros2._script import script
    from tests.ros2.bags import BAG_START_NS, _pose

    run = script(6, 660.0, np.random.default_rng(7))
    import_bag(humble_bag.path, tmp_path / "real.mcap")
    with LogReader(tmp_path / "real.mcap") as log:
        t0 = int(log.metadata()["spice.run"]["t0_unix_ns"])
        poses = [e for e in log.events(["/fleet/pose"]) if isinstance(e, Pose)]
    assert {p.carrier for p in poses} == set(run.motion)
    for p in poses[::97]:
        x, y, _ = _pose(run.motion[p.carrier], p.t_ns + t0 - BAG_START_NS)
        assert abs(p.x - x) < 0.06 and abs(p.y - y) < 0.06, p


def test_the_window_keeps_the_metrics_of_the_whole_bag(
    short_bag: Fixture, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    whole, cut = tmp_path / "whole.mcap", tmp_path / "last.mcap"
    import_bag(short_bag.path, whole)
    report = import_bag(short_bag.path, cut, last_s=90.0)
    assert sum(c.skipped for c in report.topics.values()) > 0
    assert _metrics(whole, capsys, "--last", "90") == _metrics(cut, capsys, "--last", "90")


def test_robots_keeps_only_the_named_carriers(short_bag: Fixture, tmp_path: Path) -> None:
    report = import_bag(short_bag.path, tmp_path / "two.mcap", robots=["polybot03", "POLYBOT07"])
    assert report.carriers == ("polybot03", "polybot07")
    events = read_events(tmp_path / "two.mcap")
    carriers = {e.carrier for e in events if isinstance(e, Pose)}
    assert carriers == {"polybot03", "polybot07"}
    agents = {e.source for e in events if isinstance(e, StateChanged)}
    assert agents == {"polybot03", "polybot07", *report.workstations}
    assert len(report.workstations) == 4


def test_an_mcap_bag_uses_its_definitions_and_keeps_an_unknown_type_raw(
    mcap_bag: Fixture, tmp_path: Path
) -> None:
    report = import_bag(mcap_bag.path, tmp_path / "real.mcap")
    assert report.storage == "mcap"
    assert report.unknown_types == {"/battery_level": UNKNOWN_TYPE}
    with Reader(mcap_bag.path) as reader:
        defined = {c.msgtype for c in reader.connections if c.msgdef.data}
        battery = [d for c, _, d in reader.messages() if c.msgtype == UNKNOWN_TYPE]
    assert "spice_msgs/msg/TaskData" in defined
    kept = [e for e in read_events(tmp_path / "real.mcap") if isinstance(e, RawMessage)]
    unknown = [e for e in kept if e.msgtype == UNKNOWN_TYPE]
    assert [e.data for e in unknown] == [bytes(d) for d in battery]
    assert {e.reason for e in unknown} == {"unknown type"}
    assert report.topics["/battery_level"].raw == len(battery) > 0


def test_an_imported_run_ingests_and_its_run_metrics_agree(
    short_bag: Fixture, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "real.mcap"
    import_bag(short_bag.path, log, strategy="fpsp-sq")
    result = ingest_runs([log], tmp_path / "runs.duckdb")
    assert result.failed == [] and len(result.added) == 1
    con = duckdb.connect(str(tmp_path / "runs.duckdb"), read_only=True)
    rows = con.execute("SELECT * FROM run_metrics").fetchdf()
    imported = con.execute("SELECT imported_from, strategy FROM runs").fetchone()
    raw = con.execute("SELECT count(*) FROM ros_raw").fetchone()
    con.close()
    assert len(rows) == 1
    metrics = _metrics(log, capsys)
    assert int(rows["tasks_completed"][0]) == metrics["tasks_completed"]
    assert imported == (str(short_bag.path.resolve()), "fpsp-sq")
    assert raw is not None and raw[0] > 0

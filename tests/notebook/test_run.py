"""`spice.open`: the file checks, `topics`, and `events` as DataFrames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import spice
from spice.cli import main
from spice.cli._info import log_info
from spice.errors import LogError, UsageError
from spice.events import PlanEmitted, Pose, event_type
from spice.log import read_events
from spice.notebook import frame_columns
from tests.notebook.conftest import SCENE, Made

POSE_COLUMNS = ["t_s", "t_ns", "source", "carrier", "x", "y", "theta", "v", "omega"]


def test_open_reads_the_summary_and_the_metadata(made: Made) -> None:
    run = spice.open(made.run)
    assert run.path == made.run and run.clean
    assert run.metadata.run_id == "lab-stap-3-s1-d60"
    assert run.metadata.strategy == "stap" and run.metadata.carriers == 3
    info = log_info(str(made.run))
    assert run.end_s == info["end_s"]
    assert repr(run).startswith(f"<spice.Run {str(made.run)!r}: lab-stap-3-s1-d60, ")


def test_a_run_opened_by_a_relative_path_survives_a_change_of_folder(
    made: Made, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.chdir(made.folder)
    run = spice.open("runs/stap-3.mcap")
    monkeypatch.chdir(tmp_path)
    assert run.path == Path("runs/stap-3.mcap")
    assert len(run.events("/fleet/pose")) == run.topics["/fleet/pose"]
    assert run.state(10.0)["t_s"] == 10.0


def test_topics_are_the_counts_spice_info_lists(made: Made) -> None:
    run = spice.open(made.run)
    info = log_info(str(made.run))
    assert run.topics == {t["topic"]: t["messages"] for t in info["topics"]}
    assert list(run.topics) == [t["topic"] for t in info["topics"]]  # channel order
    run.topics.clear()  # a copy: the run keeps its own
    assert run.topics


@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("missing.mcap", "missing.mcap: no such file"),
        ("text.mcap", "text.mcap: not an MCAP file"),
        ("", "is a folder, not an MCAP file"),
    ],
)
def test_open_refuses_what_is_no_log(tmp_path: Path, where: str, message: str) -> None:
    (tmp_path / "text.mcap").write_text("no MCAP here\n")
    with pytest.raises(LogError, match=message) as caught:
        spice.open(tmp_path / where)
    assert "\n" not in str(caught.value)


def test_poses_are_a_frame_with_t_s_first(made: Made) -> None:
    run = spice.open(made.run)
    poses = run.events("/fleet/pose")
    assert isinstance(poses, pd.DataFrame)
    assert poses.columns.tolist() == POSE_COLUMNS == frame_columns(Pose)
    assert len(poses) == run.topics["/fleet/pose"]
    assert poses.t_ns.dtype == np.int64 and poses.x.dtype == np.float64
    assert (poses.t_s == poses.t_ns / 1e9).all()
    assert [t / 1e9 for t in poses.t_ns.tolist()] == poses.t_s.tolist()
    assert poses.t_ns.is_monotonic_increasing
    assert set(poses.source) == {"sim"}
    assert set(poses.carrier) == {"polybot01", "polybot02", "polybot03"}


def test_the_rows_are_the_events_field_for_field(made: Made) -> None:
    poses = spice.open(made.run).events("/fleet/pose")
    events = read_events(made.run, ["/fleet/pose"])
    assert len(events) == len(poses)
    for event, row in zip(events[::97], poses.iloc[::97].itertuples(index=False), strict=True):
        assert row.t_s == event.t_ns / 1e9
        assert (row.t_ns, row.source, row.carrier) == (event.t_ns, event.source, event.carrier)
        assert (row.x, row.y, row.theta, row.v, row.omega) == (
            event.x, event.y, event.theta, event.v, event.omega,
        )  # fmt: skip


def test_every_typed_topic_has_its_rows_and_columns(made: Made) -> None:
    run = spice.open(made.run)
    typed = {t: n for t, n in run.topics.items() if event_type(t) is not None}
    # The untyped ones are the viewer channels, and only those (a simulated run).
    assert {t for t in run.topics if t not in typed} == {
        "/scene/floor",
        "/scene/tf",
        "/scene/entities",
    }
    for topic, count in typed.items():
        cls = event_type(topic)
        assert cls is not None
        frame = run.events(topic)
        assert len(frame) == count, topic
        assert frame.columns.tolist() == frame_columns(cls), topic


def test_a_tuple_of_structs_is_a_tuple_of_dicts(made: Made) -> None:
    plans = spice.open(made.run).events("/traffic/plan")
    events = read_events(made.run, ["/traffic/plan"])
    first, event = plans.iloc[0], events[0]
    assert isinstance(event, PlanEmitted)
    assert isinstance(first.waypoints, tuple) and len(first.waypoints) == len(event.waypoints)
    assert first.waypoints[0] == {"x": event.waypoints[0].x, "y": event.waypoints[0].y}
    started = spice.open(made.run).events("/run/started").iloc[0]
    assert started.versions[0] == {"name": "spice", "version": spice.__version__}


def test_all_topics_are_one_frame_each(made: Made) -> None:
    run = spice.open(made.run)
    frames = run.events()
    assert isinstance(frames, dict)
    typed = {t: n for t, n in run.topics.items() if event_type(t) is not None}
    assert list(frames) == list(typed)
    assert {t: len(f) for t, f in frames.items()} == typed
    pd.testing.assert_frame_equal(frames["/fleet/pose"], run.events("/fleet/pose"))
    pd.testing.assert_frame_equal(frames["/traffic/plan"], run.events("/traffic/plan"))


def test_since_and_until_keep_run_times_in_the_interval(made: Made) -> None:
    run = spice.open(made.run)
    poses = run.events("/fleet/pose")
    some = run.events("/fleet/pose", since_s=10.0, until_s=20.5)
    assert len(some) == ((poses.t_s >= 10.0) & (poses.t_s < 20.5)).sum() > 0
    assert some.t_s.min() >= 10.0 and some.t_s.max() < 20.5
    assert len(run.events("/fleet/pose", since_s=run.end_s + 1)) == 0
    later = run.events(since_s=30.0)
    assert all((f.t_s >= 30.0).all() for f in later.values())


@pytest.mark.parametrize("bound", [{"since_s": -1.0}, {"until_s": float("nan")}])
def test_a_bound_that_is_no_run_time_is_refused(made: Made, bound: dict[str, float]) -> None:
    with pytest.raises(UsageError, match=f"{next(iter(bound))}=.*: expected run time"):
        spice.open(made.run).events("/fleet/pose", **bound)


def test_an_unknown_topic_is_refused_as_spice_events_refuses_it(
    made: Made, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(UsageError) as caught:
        spice.open(made.run).events("/nope")
    assert main(["events", str(made.run), "--topic", "/nope"]) == 2
    printed = capsys.readouterr().err.strip()
    assert printed == f"spice: error: {caught.value}"
    assert str(caught.value).startswith(f"{made.run}: no topic /nope; the log has /run/started, ")


def test_a_topic_without_an_event_type_is_listed_but_has_no_frame(made: Made) -> None:
    run = spice.open(made.foxglove)
    assert run.topics == {"/fleet/pose": 5, SCENE: 5}
    with pytest.raises(UsageError, match="no SPICE event type") as caught:
        run.events(SCENE)
    message = str(caught.value)
    assert message.startswith(f"{made.foxglove}: topic {SCENE} (foxglove.SceneUpdate) has no ")
    assert f"spice events {made.foxglove} --topic {SCENE}" in message
    assert list(run.events()) == ["/fleet/pose"]
    assert run.events("/fleet/pose").x.tolist() == [0.0, 1.0, 2.0, 3.0, 4.0]

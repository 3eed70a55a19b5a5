"""`spice export --rosbag2`: a simulated run as a ROS 2 bag, read back with rosbags alone."""

from __future__ import annotations

import math
import subprocess
import sys
from collections import Counter
from itertools import pairwise
from pathlib import Path
from typing import Any, cast

import pytest
from hypothesis import given
from hypothesis import strategies as st
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from ruamel.yaml import YAML

from spice.errors import LogError, UsageError
from spice.events import (
    CarrierCalled,
    Event,
    PlanEmitted,
    Pose,
    QueueAssigned,
    RawMessage,
    RunEnded,
    StateChanged,
    TaskAssigned,
    TaskCompleted,
    Waypoint,
)
from spice.kernel.config import RunConfig
from spice.log import read_events
from spice.ros2.export import ExportReport, export_rosbag2
from spice.ros2.export_events import Translator
from spice.ros2.export_messages import CARRIER_STATE_NAMES
from spice.ros2.importer import import_bag
from spice.runtime.simulation import simulate
from spice.scenario import load_scenario

_NS = 1_000_000_000


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("export") / "fpsp-3.mcap"
    simulate(RunConfig(strategy="fpsp-sq", carriers=3, duration_s=120.0, seed=1), path)
    return path


@pytest.fixture(scope="module")
def bag(run: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, ExportReport]:
    out = tmp_path_factory.mktemp("bag") / "fpsp-3"
    return out, export_rosbag2(run, out)


def read_bag(path: Path) -> list[tuple[str, str, int, Any]]:
    """(topic, type, bag time, message) of every message, decoded with the bag's own types."""
    with AnyReader([path]) as reader:  # no default type store: definitions must be embedded
        return [
            (c.topic, c.msgtype, t, reader.deserialize(raw, c.msgtype))
            for c, t, raw in reader.messages()
        ]


def yaw(q: Any) -> float:
    return 2.0 * math.atan2(q.z, q.w)


def stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def test_the_bag_is_mcap_with_every_definition_embedded(bag: tuple[Path, ExportReport]) -> None:
    path, report = bag
    assert sorted(p.name for p in path.iterdir()) == ["fpsp-3.mcap", "metadata.yaml"]
    info = YAML(typ="safe").load((path / "metadata.yaml").read_text())
    assert info["rosbag2_bagfile_information"]["storage_identifier"] == "mcap"
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert all(c.ext.serialization_format == "cdr" for c in reader.connections)
        latched = {
            c.topic
            for c in reader.connections
            if c.ext.offered_qos_profiles[0].durability == QosDurability.TRANSIENT_LOCAL
        }
    assert types["/tf"] == types["/tf_static"] == "tf2_msgs/msg/TFMessage"
    assert types["/map"] == "nav_msgs/msg/OccupancyGrid"
    assert types["/planned_paths"] == "visualization_msgs/msg/MarkerArray"
    assert {types[f"/polybot0{i}/plan"] for i in (1, 2, 3)} == {"nav_msgs/msg/Path"}
    assert types["/task_data"] == "spice_msgs/msg/TaskData"
    assert types["/polybot01/robot_state_transition_event"] == (
        "spice_msgs/msg/RobotStateTransition"
    )
    assert latched == {"/map", "/tf_static"}
    messages = read_bag(path)  # decodes with embedded definitions only
    assert Counter(topic for topic, *_ in messages) == report.topics


def test_poses_are_tf_from_map_to_each_base_link(run: Path, bag: tuple[Path, ExportReport]) -> None:
    events = read_events(run)
    base = _base(bag[0], events)
    poses = [e for e in events if isinstance(e, Pose)]
    tf = [(t, m.transforms) for topic, _, t, m in read_bag(bag[0]) if topic == "/tf"]
    ended = next(e for e in events if isinstance(e, RunEnded))
    # One transform per pose, then each carrier's last pose at the run's end.
    assert len(tf) == len(poses) + len({p.carrier for p in poses})
    for pose, (t, (transform,)) in zip(poses, tf, strict=False):
        assert t == stamp_ns(transform.header.stamp) == base + pose.t_ns
        assert transform.header.frame_id == "map"
        assert transform.child_frame_id == f"{pose.carrier}_base_link"
        assert transform.transform.translation.x == pose.x
        assert transform.transform.translation.y == pose.y
        turn = yaw(transform.transform.rotation) - pose.theta
        assert math.remainder(turn, math.tau) == pytest.approx(0.0, abs=1e-12)
    closing = tf[len(poses) :]
    assert {t for t, _ in closing} == {base + ended.t_ns}


def test_the_bag_spans_the_run(run: Path, bag: tuple[Path, ExportReport]) -> None:
    events = read_events(run)
    base = _base(bag[0], events)
    times = [t for _, _, t, _ in read_bag(bag[0])]
    assert min(times) == base + events[0].t_ns
    assert max(times) == base + next(e.t_ns for e in events if isinstance(e, RunEnded))


def test_state_transitions_per_agent_with_the_real_stacks_names(
    run: Path, bag: tuple[Path, ExportReport]
) -> None:
    events = [e for e in read_events(run) if isinstance(e, StateChanged)]
    scenario = load_scenario("lab")
    stations = {ws.id: ws.type for ws in scenario.workstations}
    codes = {"back_cover": 0, "drill": 1, "fuses": 2, "lid": 3}
    got = [(topic, m) for topic, _, _, m in read_bag(bag[0]) if "robot_state" in topic]
    assert len(got) == len(events)
    for event, (topic, message) in zip(events, got, strict=True):
        assert topic == f"/{event.source}/robot_state_transition_event"
        assert message.id.id == event.source
        if event.source in stations:
            assert message.id.robot_type.type == codes[stations[event.source]]
            assert message.new_state.internal_state == event.new
        else:
            assert message.id.robot_type.type == 5  # CARRIER_ROBOT
            assert message.old_state.internal_state == CARRIER_STATE_NAMES[event.old]
            assert message.new_state.internal_state == CARRIER_STATE_NAMES[event.new]
        ready = {"READY_FOR_JOB": 0, "READY_FOR_ROBOT": 2, "STARTUP": 3, "ERROR": 4}
        expected = ready.get(message.new_state.internal_state, 1)
        assert message.new_state.state == expected


def test_task_data_with_total_time_in_whole_seconds(
    run: Path, bag: tuple[Path, ExportReport]
) -> None:
    events = read_events(run)
    base = _base(bag[0], events)
    tasks = [m for topic, _, _, m in read_bag(bag[0]) if topic == "/task_data"]
    by_state = Counter(m.task_state for m in tasks)
    assert by_state["Task_start"] == sum(isinstance(e, TaskAssigned) for e in events)
    assert by_state["Enqueue_start"] == sum(isinstance(e, QueueAssigned) for e in events)
    assert by_state["Task_done"] == sum(isinstance(e, TaskCompleted) for e in events) > 0
    started = {(e.carrier, e.task_id): e.t_ns for e in events if isinstance(e, TaskAssigned)}
    done = [e for e in events if isinstance(e, TaskCompleted)]
    for event, message in zip(done, (m for m in tasks if m.task_state == "Task_done"), strict=True):
        assert message.robot_id.id == event.carrier
        assert message.task_id == event.task_id % 256
        assert stamp_ns(message.stamp) == base + event.t_ns
        elapsed = event.t_ns - started[event.carrier, event.task_id]
        assert message.total_time == math.floor(elapsed / _NS)
    queued = [m for m in tasks if m.task_state == "Enqueue_done"]
    assert queued and all(m.total_time >= 0 for m in queued)


def test_the_floor_and_the_workstations(bag: tuple[Path, ExportReport]) -> None:
    messages = {topic: m for topic, _, _, m in read_bag(bag[0]) if topic in ("/map", "/tf_static")}
    scenario = load_scenario("lab")
    omap = scenario.floor_map()
    grid = messages["/map"]
    assert (grid.info.height, grid.info.width) == omap.data.shape
    assert grid.info.resolution == pytest.approx(omap.resolution)
    assert grid.data.tolist() == omap.data.reshape(-1).tolist()
    frames = {t.child_frame_id: t.transform for t in messages["/tf_static"].transforms}
    assert set(frames) == {ws.id for ws in scenario.workstations}
    for ws in scenario.workstations:
        assert (frames[ws.id].translation.x, frames[ws.id].translation.y) == (ws.x, ws.y)


def test_plans_as_one_line_strip_per_carrier(run: Path, bag: tuple[Path, ExportReport]) -> None:
    plans = [e for e in read_events(run) if isinstance(e, PlanEmitted)]
    arrays = [m for topic, _, _, m in read_bag(bag[0]) if topic == "/planned_paths"]
    assert len(arrays) == len(plans) > 0
    for plan, array in zip(plans, arrays, strict=True):
        (marker,) = array.markers
        assert marker.ns == plan.carrier and marker.type == 4  # LINE_STRIP
        assert [(p.x, p.y) for p in marker.points] == [(w.x, w.y) for w in plan.waypoints]
        assert marker.text == f"{plan.planner} {plan.start_step}"


def test_plans_as_a_nav_path_per_carrier(run: Path, bag: tuple[Path, ExportReport]) -> None:
    events = read_events(run)
    base = _base(bag[0], events)
    humble = get_typestore(Stores.ROS2_HUMBLE)  # the standard type, not the bag's copy of it
    with Reader(bag[0]) as reader:
        paths = [
            (c.topic, t, cast(Any, humble.deserialize_cdr(raw, c.msgtype)))
            for c, t, raw in reader.messages()
            if c.msgtype == "nav_msgs/msg/Path"
        ]
    plans = [e for e in events if isinstance(e, PlanEmitted)]
    assert {topic for topic, *_ in paths} == {f"/{p.carrier}/plan" for p in plans}
    assert len(paths) == len(plans) > 0
    heading: dict[str, float] = {}  # each carrier's latest pose, as the path starts facing
    plan_index = 0
    for event in events:
        if isinstance(event, Pose):
            heading[event.carrier] = event.theta
        if not isinstance(event, PlanEmitted):
            continue
        topic, t, path = paths[plan_index]
        plan_index += 1
        assert topic == f"/{event.carrier}/plan"
        assert t == stamp_ns(path.header.stamp) == base + event.t_ns
        assert path.header.frame_id == "map"
        assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == [
            (w.x, w.y) for w in event.waypoints
        ]
        assert all(p.header.frame_id == "map" and p.header.stamp == path.header.stamp
                   for p in path.poses)  # fmt: skip
        want = _headings([(w.x, w.y) for w in event.waypoints], heading.get(event.carrier, 0.0))
        got = [yaw(p.pose.orientation) for p in path.poses]
        assert [math.remainder(a - b, math.tau) for a, b in zip(got, want, strict=True)] == (
            pytest.approx([0.0] * len(want), abs=1e-12)
        )


def _headings(points: list[tuple[float, float]], start: float) -> list[float]:
    """Each point faces the last move made up to it: the segment leaving it, or for the last
    point and a wait the latest segment with a length before it; `start` before any move."""
    moves = [
        (i, math.atan2(y1 - y0, x1 - x0))
        for i, ((x0, y0), (x1, y1)) in enumerate(pairwise(points))
        if (x0, y0) != (x1, y1)
    ]
    last = len(points) - 1
    return [
        next((h for j, h in reversed(moves) if j <= min(i, last - 1)), start)
        for i in range(len(points))
    ]


@given(
    points=st.lists(
        st.tuples(st.integers(-3, 3), st.integers(-3, 3)).map(lambda p: (p[0] / 2, p[1] / 2)),
        min_size=1,
        max_size=12,
    ),
    start=st.floats(-math.pi, math.pi),
)
def test_a_path_faces_along_its_segments_and_keeps_its_heading_while_waiting(
    points: list[tuple[float, float]], start: float
) -> None:
    translator = Translator(7 * _NS)
    translator.messages(Pose(t_ns=0, source="c", carrier="c", x=0.0, y=0.0, theta=start))
    plan = PlanEmitted(t_ns=_NS, source="stap", carrier="c", planner="stap", start_step=3,
                       waypoints=tuple(Waypoint(x=x, y=y) for x, y in points))  # fmt: skip
    markers, path = translator.messages(plan)
    assert markers.topic == "/planned_paths" and path.topic == "/c/plan"
    assert path.msgtype == "nav_msgs/msg/Path" and path.t_ns == 8 * _NS
    poses = [p.pose for p in path.body.poses]
    assert [(p.position.x, p.position.y) for p in poses] == points
    headings = [yaw(p.orientation) for p in poses]
    for i, (p, q) in enumerate(pairwise(points)):
        if p == q:  # a wait: the heading it had
            before = headings[i - 1] if i else start
            assert math.remainder(headings[i] - before, math.tau) == pytest.approx(0, abs=1e-12)
        else:  # facing the next point: the segment is along the heading, none of it across
            dx, dy = q[0] - p[0], q[1] - p[1]
            c, s = math.cos(headings[i]), math.sin(headings[i])
            assert c * dx + s * dy > 0 and c * dy - s * dx == pytest.approx(0, abs=1e-9)
    arrives = headings[-2] if len(points) > 1 else start  # the last faces the way it arrives
    assert math.remainder(headings[-1] - arrives, math.tau) == pytest.approx(0, abs=1e-12)
    assert all(p.orientation.z**2 + p.orientation.w**2 == pytest.approx(1.0) for p in poses)


def test_the_importer_keeps_the_paths_raw_and_reads_plans_once(
    run: Path, bag: tuple[Path, ExportReport], tmp_path: Path
) -> None:
    """`/<carrier>/plan` repeats `/planned_paths`: kept raw and counted, not a second plan."""
    report = import_bag(bag[0], tmp_path / "imported.mcap")
    imported = read_events(tmp_path / "imported.mcap")
    paths = {t: n for t, n in bag[1].topics.items() if t.endswith("/plan")}
    assert len(paths) == 3
    for topic, n in paths.items():
        counts = report.topics[topic]
        assert (counts.msgtype, counts.raw, counts.mapped, counts.unreadable) == (
            "nav_msgs/msg/Path",
            n,
            0,
            0,
        )
    kept = Counter(e.ros_topic for e in imported if isinstance(e, RawMessage))
    assert {t: kept[t] for t in paths} == paths
    latest: dict[str, tuple[Any, ...]] = {}
    plans = []  # the simulator's plans; the importer, as ever, drops a repeat of the latest
    for e in read_events(run):
        if not isinstance(e, PlanEmitted):
            continue
        plan = (e.planner, e.start_step, e.waypoints)
        if latest.get(e.carrier) != plan:
            latest[e.carrier] = plan
            plans.append((e.t_ns, e.carrier, *plan))
    again = [(e.t_ns, e.carrier, e.planner, e.start_step, e.waypoints) for e in imported
             if isinstance(e, PlanEmitted)]  # fmt: skip
    assert again == plans


def test_what_the_format_cannot_carry_is_counted(run: Path, bag: tuple[Path, ExportReport]) -> None:
    events = read_events(run)
    report = bag[1]
    kinds = Counter(type(e).__name__ for e in events)
    exported = {"Pose", "StateChanged", "TaskAssigned", "QueueAssigned", "CarrierCalled"}
    exported |= {"TaskCompleted", "TaskAborted", "PlanEmitted"}
    exported |= {"Contact", "FaultInjected", "PlanFailed"}  # SPICE's own topics
    assert report.not_exported == {k: n for k, n in sorted(kinds.items()) if k not in exported}
    moving = sum(isinstance(e, Pose) and (e.v != 0 or e.omega != 0) for e in events)
    assert report.lost_fields["Pose.v, Pose.omega"] == moving
    assert report.lost_fields["TaskAssigned.variant, TaskAssigned.stages"] == kinds["TaskAssigned"]
    assert (
        report.lost_fields["TaskCompleted.variant, TaskCompleted.steps"] == kinds["TaskCompleted"]
    )
    assert report.lost_fields["CarrierCalled.workstation"] == kinds["CarrierCalled"]


def test_the_same_log_gives_the_same_bag(run: Path, bag: tuple[Path, ExportReport]) -> None:
    again = bag[0].parent / "again" / bag[0].name
    again.parent.mkdir()
    export_rosbag2(run, again)
    for name in ("metadata.yaml", f"{bag[0].name}.mcap"):
        assert (again / name).read_bytes() == (bag[0] / name).read_bytes(), name


def test_an_existing_folder_needs_force(run: Path, tmp_path: Path) -> None:
    out = tmp_path / "bag"
    export_rosbag2(run, out)
    with pytest.raises(UsageError, match="already exists; give --force"):
        export_rosbag2(run, out)
    (out / "stale.txt").write_text("left by an older export")
    export_rosbag2(run, out, overwrite=True)
    assert sorted(p.name for p in out.iterdir()) == ["bag.mcap", "metadata.yaml"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]  # no temporary folder left


def test_force_does_not_replace_a_folder_that_is_not_a_bag(run: Path, tmp_path: Path) -> None:
    mine = tmp_path / "notes"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    with pytest.raises(UsageError, match="not a rosbag2 bag"):
        export_rosbag2(run, mine, overwrite=True)
    assert (mine / "thesis.tex").read_text() == "precious"
    with pytest.raises(UsageError, match="does not exist"):
        export_rosbag2(run, tmp_path / "missing" / "bag")


def test_a_bad_log_leaves_nothing_behind(tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(LogError, match="not an MCAP file"):
        export_rosbag2(junk, tmp_path / "bag")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.mcap"]


def test_a_truncated_log_exports_its_readable_part(run: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(run.read_bytes()[: run.stat().st_size // 2])
    report = export_rosbag2(cut, tmp_path / "bag")
    assert not report.clean
    poses = sum(isinstance(e, Pose) for e in read_events(cut))
    assert 0 < poses <= report.topics["/tf"] <= poses + 3


def test_the_command(run: Path, tmp_path: Path) -> None:
    def spice(*args: str) -> subprocess.CompletedProcess[str]:
        command = [sys.executable, "-m", "spice", "export", *args, "--no-progress"]
        return subprocess.run(command, capture_output=True, text=True, check=False)

    out = tmp_path / "bag"
    done = spice(str(run), "--rosbag2", str(out))
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("wrote ") and "/task_data" in done.stdout
    assert "Heartbeat" in done.stdout  # what was left out is said
    again = spice(str(run), "--rosbag2", str(out))
    assert again.returncode == 2
    assert again.stderr.strip().splitlines() == [
        f"spice: error: --rosbag2 {out}: already exists; give --force to replace it"
    ]
    both = spice(str(run), "--rosbag2", str(out), "--parquet", str(tmp_path / "pq"))
    assert both.returncode == 2 and "not allowed with" in both.stderr
    neither = spice(str(run))
    assert neither.returncode == 2 and "one of the arguments --parquet --rosbag2" in neither.stderr
    two = spice(str(run), str(run), "--rosbag2", str(tmp_path / "two"))
    assert two.returncode == 2 and "one run as one bag" in two.stderr


def _base(bag: Path, events: list[Event]) -> int:
    """The bag time of run time 0: the bag starts with the run's first event."""
    with Reader(bag) as reader:
        return int(reader.start_time) - events[0].t_ns


@given(
    tasks=st.lists(
        st.tuples(
            st.integers(0, 1000),  # task id
            st.integers(0, 5 * _NS),  # to its queue slot
            st.integers(0, 90 * _NS),  # enqueued
            st.integers(0, 900 * _NS),  # to done
        ),
        max_size=8,
    ),
    base=st.integers(0, 2_000_000_000 * _NS),
)
def test_total_time_is_whole_seconds_and_ids_wrap(
    tasks: list[tuple[int, int, int, int]], base: int
) -> None:
    translator = Translator(base)
    t, got, want, wrapped = 0, [], [], 0
    for task_id, to_queue, enqueued, to_done in tasks:
        start, queued, called = t, t + to_queue, t + to_queue + enqueued
        t = called + to_done
        events: list[Event] = [
            TaskAssigned(t_ns=start, source="a", carrier="c", task_id=task_id, variant="v",
                         stages=(("lid",),)),
            QueueAssigned(t_ns=queued, source="w", carrier="c", workstation="w", slot=0,
                          x=0.0, y=0.0, theta=0.0),
            CarrierCalled(t_ns=called, source="w", carrier="c", workstation="w"),
            TaskCompleted(t_ns=t, source="c", carrier="c", task_id=task_id, variant="v",
                          steps=("lid",)),
        ]  # fmt: skip
        for event in events:
            got += [(m.body.task_state, m.body.task_id, m.body.total_time, m.t_ns)
                    for m in translator.messages(event)]  # fmt: skip
        wrapped += task_id > 255
        want += [
            ("Task_start", task_id % 256, 0, base + start),
            ("Enqueue_start", task_id % 256, 0, base + queued),
            ("Enqueue_done", task_id % 256, enqueued // _NS, base + called),
            ("Task_done", task_id % 256, (t - start) // _NS, base + t),
        ]
    assert got == want
    assert translator.wrapped_task_ids == wrapped


@given(name=st.sampled_from([*CARRIER_STATE_NAMES, "SOMETHING_NEW"]))
def test_carrier_states_get_the_real_names_and_others_pass_through(name: str) -> None:
    translator = Translator(0, {"c": "carrier"})
    change = StateChanged(t_ns=0, source="c", old="STARTUP", new=name)
    (message,) = translator.messages(change)
    assert message.topic == "/c/robot_state_transition_event"
    assert message.body.new_state.internal_state == CARRIER_STATE_NAMES.get(name, name)

"""Properties of the import's parts: no message lost, tolerant state names, the fast tf
decoder against rosbags, the bag's own definitions first."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from spice.events import RawMessage, StateChanged
from spice.log import read_events
from spice.ros2.definitions import bag_types
from spice.ros2.importer import import_bag
from spice.ros2.states import state_name
from spice.ros2.tf import TfTree, decode_tf, from_message, yaw
from spice.ros2.types import typestore

_CARRIER_NAMES = [
    "STARTUP",
    "READY_FOR_JOB",
    "FIND_WORKCELL",
    "MOVING",
    "REGISTER_WORK",
    "ENQUEUED",
    "ENTER_WORKCELL",
    "READY_FOR_PROCESS",
    "PROCESS_DONE",
    "EXIT_WORKCELL",
    "ERROR",
]
_STATION_NAMES = ["STARTUP", "READY_FOR_ROBOT", "ROBOT_ENTERING", "PROCESSING", "ROBOT_EXITING"]
_RT = "spice_msgs/msg/RobotStateTransition"
_AGENTS = [("polybot03", 5), ("polybot04", 5), ("lid_cell", 3), ("drill_cell", 1)]

_transition = st.tuples(
    st.integers(0, len(_AGENTS) - 1),
    st.sampled_from(_CARRIER_NAMES + _STATION_NAMES + ["", "docking", "Processing..."]),
    st.sampled_from(_CARRIER_NAMES + _STATION_NAMES + ["?"]),
    st.integers(1, 3_000_000_000),
    st.booleans(),  # garbage bytes instead of the message
)


def _message(agent: str, kind: int, old: str, new: str) -> object:
    t = typestore().types
    state = t["spice_msgs/msg/RobotState"]
    return t[_RT](
        old_state=state(state=1, internal_state=old),
        new_state=state(state=1, internal_state=new),
        id=t["spice_msgs/msg/Id"](id=agent, robot_type=t["spice_msgs/msg/RobotType"](type=kind)),
    )


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    transitions=st.lists(_transition, min_size=1, max_size=40),
    mcap=st.booleans(),
    last=st.sampled_from([None, 5.0, 30.0]),
)
def test_random_transition_sequences_never_lose_a_message(
    tmp_path_factory: pytest.TempPathFactory,
    transitions: list[tuple[int, str, str, int, bool]],
    mcap: bool,
    last: float | None,
) -> None:
    folder = tmp_path_factory.mktemp("prop")
    store = typestore()
    written: dict[str, int] = {}
    good = 0
    plugin = StoragePlugin.MCAP if mcap else StoragePlugin.SQLITE3
    with Writer(folder / "bag", version=8, storage_plugin=plugin) as writer:
        conns = {}
        t = 1_700_000_000_000_000_000
        for a, old, new, dt, garbage in transitions:
            agent, kind = _AGENTS[a]
            topic = f"/{agent}/robot_state_transition_event"
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, _RT, typestore=store)
            t += dt
            data = (
                b"\x00\x01\x00\x00\xff"
                if garbage
                else store.serialize_cdr(_message(agent, kind, old, new), _RT)
            )
            good += not garbage
            writer.write(conns[topic], t, data)
            written[topic] = written.get(topic, 0) + 1
    report = import_bag(folder / "bag", folder / "run.mcap", last_s=last)
    assert {n: c.read for n, c in report.topics.items()} == written
    for c in report.topics.values():
        assert c.mapped + c.raw + c.unreadable + c.skipped == c.read and c.lost == 0
    events = read_events(folder / "run.mcap")
    raw = [e for e in events if isinstance(e, RawMessage)]
    assert len(raw) == sum(c.unreadable for c in report.topics.values())
    changed = sum(isinstance(e, StateChanged) for e in events)
    assert changed == sum(c.mapped for c in report.topics.values())
    if last is None:
        assert changed == good


_NAMES = st.sampled_from(_STATION_NAMES)


@given(
    name=_NAMES,
    prefix=st.sampled_from(["", "State.", "WC_", "ws::"]),
    suffix=st.sampled_from(["", " (queue 2)", ": lid", "..."]),
    lower=st.booleans(),
)
def test_workstation_names_match_with_qualifiers_case_and_extra_text(
    name: str, prefix: str, suffix: str, lower: bool
) -> None:
    text = prefix + name + suffix
    assert state_name(text.lower() if lower else text, 1, "lid") == (name, True)


@pytest.mark.parametrize(
    ("recorded", "expected"),
    [
        ("READY_FOR_JOB", "READY_FOR_TASK"),
        ("ready for process", "PROCESSING"),
        ("RobotState.ENTER_WORKCELL", "ENTER_WORKSTATION"),
        ("EXIT_WORKCELL done", "EXIT_WORKSTATION"),
        ("MOVING", "MOVING"),
        ("PROCESS_DONE", "PROCESS_DONE"),
    ],
)
def test_carrier_names_map_onto_spices(recorded: str, expected: str) -> None:
    assert state_name(recorded, 1, "carrier") == (expected, True)


def test_unknown_and_empty_names() -> None:
    assert state_name("  docking ", 1, "carrier") == ("docking", False)
    assert state_name("", 4, "carrier") == ("ERROR", True)
    assert state_name("", 2, "lid") == ("READY_FOR_ROBOT", True)


_FRAME = st.text(st.sampled_from("abcxyz_/0123"), min_size=1, max_size=12)
_F = st.floats(-1e6, 1e6, allow_nan=False)


_HUMBLE = get_typestore(Stores.ROS2_HUMBLE)


@settings(deadline=None)
@given(st.lists(st.tuples(_FRAME, _FRAME, st.lists(_F, min_size=7, max_size=7)), max_size=5))
def test_the_fast_tf_decoder_reads_what_rosbags_reads(
    transforms: list[tuple[str, str, list[float]]],
) -> None:
    store = _HUMBLE
    t = store.types
    msg = t["tf2_msgs/msg/TFMessage"](
        transforms=[
            t["geometry_msgs/msg/TransformStamped"](
                header=t["std_msgs/msg/Header"](
                    stamp=t["builtin_interfaces/msg/Time"](sec=5, nanosec=7), frame_id=parent
                ),
                child_frame_id=child,
                transform=t["geometry_msgs/msg/Transform"](
                    translation=t["geometry_msgs/msg/Vector3"](x=v[0], y=v[1], z=v[2]),
                    rotation=t["geometry_msgs/msg/Quaternion"](x=v[3], y=v[4], z=v[5], w=v[6]),
                ),
            )
            for parent, child, v in transforms
        ]
    )
    raw = bytes(store.serialize_cdr(msg, "tf2_msgs/msg/TFMessage"))
    assert decode_tf(raw) == from_message(store.deserialize_cdr(raw, "tf2_msgs/msg/TFMessage"))
    with pytest.raises(ValueError):
        decode_tf(raw[:-9] if transforms else raw + b"\x00" * 8)


@given(
    odom=st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-3, 3)),
    base=st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-3, 3)),
)
def test_a_chain_composes_like_planar_poses(
    odom: tuple[float, float, float], base: tuple[float, float, float]
) -> None:
    tree = TfTree()
    for parent, child, (x, y, a) in (("map", "r/odom", odom), ("r/odom", "r/base_link", base)):
        tree.set((parent, child, x, y, 0.0, 0.0, 0.0, math.sin(a / 2), math.cos(a / 2)))
    pose = tree.in_map("r/base_link")
    assert pose is not None
    c, s = math.cos(odom[2]), math.sin(odom[2])
    assert pose[0] == pytest.approx(odom[0] + c * base[0] - s * base[1], abs=1e-9)
    assert pose[1] == pytest.approx(odom[1] + s * base[0] + c * base[1], abs=1e-9)
    turned = yaw(*pose[3:])
    assert math.cos(turned - odom[2] - base[2]) == pytest.approx(1.0, abs=1e-9)
    assert tree.in_map("r/odom") is not None and tree.in_map("elsewhere") is None


def test_the_bags_definitions_come_before_spices() -> None:
    theirs = "string task_state\nstring robot\nuint16 task_id\n"
    types = bag_types([("spice_msgs/msg/TaskData", "msg", theirs)])
    assert "spice_msgs/msg/TaskData" in types.from_bag
    fields = [name for name, _ in types.store.fielddefs["spice_msgs/msg/TaskData"][1]]
    assert fields == ["task_state", "robot", "task_id"]
    assert types.knows("spice_msgs/msg/RobotStateTransition")  # the rest from SPICE
    clash = bag_types([("geometry_msgs/msg/Point", "msg", "float64 x\n")])
    assert clash.notes and "Humble" in clash.notes[0]
    assert not bag_types([]).knows("acme_msgs/msg/Thing")

"""Small ROS 2 bags of a scripted lab run, written with rosbags, for tests and benchmarks.

Test code, kept out of the `spice` package: `bench/import_speed.py` and
`bench/golden.py` import it as `tests.ros2.bags` from the repository root.

`write_bag(path)` records what the scripted run of `tests.ros2._script`
(not SPICE's simulator) would have put on the lab's topics
(`docs/recordings.md`): every agent's state transitions, task data,
`/tf` at 10 Hz per carrier, workstations as static frames, plans at 1 Hz,
the costmaps and `/system_performance`. The carriers' frames differ as real
stacks do: `polybot03_base_link`, `polybot05/base_link` under `map`, and
chains `map` -> `polybot07/odom` (on `/tf_static`) -> `polybot07/base_link`,
`map` -> `polybot08_odom` (on `/tf` at 1 Hz) -> `polybot08_base_link`.

Storage `sqlite3` with `humble=True` is a Humble bag: rosbag2 version 5
metadata, a `.db3` without message definitions or type hashes (rosbags
writes version 8; the file and `metadata.yaml` are then rewritten to the
older layout). Storage `mcap` embeds every definition. Variants:
`unknown_type` adds a topic of a type whose definition is nowhere;
`remove_metadata` and `cut_storage` damage a written bag.
"""

from __future__ import annotations

import math
import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg

from spice.ros2.types import typestore
from tests.ros2._script import STATIONS, Script, Segment, script

__all__ = ["BAG_START_NS", "UNKNOWN_TYPE", "Fixture", "cut_storage", "remove_metadata", "write_bag"]

#: Bag time of the scripted run's time 0 (2023-05-04, the lab's test week).
BAG_START_NS = 1_683_194_400_000_000_000
UNKNOWN_TYPE = "acme_msgs/msg/BatteryLevel"
_S = 1_000_000_000
_TICK = 100_000_000
_RT = "spice_msgs/msg/RobotStateTransition"
_TD = "spice_msgs/msg/TaskData"
_TF = "tf2_msgs/msg/TFMessage"
_ODOM_07 = (0.5, -0.3, 0.2)  # map -> polybot07/odom, static


@dataclass(frozen=True)
class Fixture:
    """A written bag: its folder, storage file, and messages per topic."""

    path: Path
    storage_file: Path
    counts: dict[str, int]


def write_bag(
    path: str | Path,
    *,
    storage: str = "sqlite3",
    humble: bool = True,
    carriers: int = 6,
    duration_s: float = 180.0,
    seed: int = 2023,
    unknown_type: bool = False,
) -> Fixture:
    """Write the scripted run as a rosbag2 bag at `path` (a new folder)."""
    rng = np.random.default_rng(seed)
    run = script(carriers, duration_s, rng)
    messages = sorted(_messages(run, round(duration_s * _S), rng, unknown_type), key=lambda m: m[0])
    store = typestore()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    path = Path(path)
    counts: dict[str, int] = {}
    with Writer(path, version=8, storage_plugin=plugin) as writer:
        connections: dict[str, Any] = {}
        for t, topic, msgtype, body in messages:
            conn = connections.get(topic)
            if conn is None:
                conn = connections[topic] = _connection(writer, store, topic, msgtype)
            data = body if isinstance(body, bytes) else store.serialize_cdr(body, msgtype)
            writer.write(conn, BAG_START_NS + t, data)
            counts[topic] = counts.get(topic, 0) + 1
    storage_file = next(p for p in path.iterdir() if p.suffix in (".db3", ".mcap"))
    if plugin == StoragePlugin.SQLITE3 and humble:
        _to_humble(path, storage_file)
    return Fixture(path, storage_file, counts)


def remove_metadata(bag: Path) -> Path:
    """Delete a bag's `metadata.yaml`; returns the storage file left behind."""
    (bag / "metadata.yaml").unlink()
    return next(p for p in bag.iterdir() if p.suffix in (".db3", ".mcap"))


def cut_storage(bag: Path, fraction: float) -> int:
    """Cut a bag's storage file to `fraction` of its bytes (a copy that stopped); the new size."""
    file = next(p for p in bag.iterdir() if p.suffix in (".db3", ".mcap"))
    data = file.read_bytes()
    size = int(len(data) * fraction)
    file.write_bytes(data[:size])
    return size


def _connection(writer: Writer, store: Any, topic: str, msgtype: str) -> Any:
    if msgtype == UNKNOWN_TYPE:  # a type whose definition the bag does not carry
        return writer.add_connection(topic, msgtype, msgdef="", rihs01="RIHS01_" + "0" * 64)
    return writer.add_connection(topic, msgtype, typestore=store)


def _messages(
    run: Script, end: int, rng: np.random.Generator, unknown: bool
) -> list[tuple[int, str, str, Any]]:
    """(bag time from the run's start, topic, type, message or CDR bytes)."""
    t = typestore().types
    out: list[tuple[int, str, str, Any]] = []
    last: dict[str, int] = {}
    for stamp, kind, fields in run.records:
        # The recorder gets each message a little later, one publisher's in the order sent.
        topic = f"/{fields[0]}/robot_state_transition_event" if kind == "state" else "/task_data"
        at = max(stamp + int(rng.integers(1, 15)) * 1_000_000, last.get(topic, -1) + 1)
        last[topic] = at
        if kind == "state":
            agent, rtype, old, oc, new, nc = fields
            body = t[_RT](
                old_state=t["spice_msgs/msg/RobotState"](state=oc, internal_state=old),
                new_state=t["spice_msgs/msg/RobotState"](state=nc, internal_state=new),
                id=_id(t, str(agent), int(rtype)),
            )
            out.append((at, f"/{agent}/robot_state_transition_event", _RT, body))
        else:
            carrier, what, task, total = fields
            body = t[_TD](
                task_state=what,
                robot_id=_id(t, str(carrier), 5),
                task_id=task,
                stamp=_time(t, BAG_START_NS + stamp),
                total_time=total,
            )
            out.append((at, "/task_data", _TD, body))
    out += _tf(t, run, end, rng)
    out += _periodic(t, run, end, rng, unknown)
    return out


def _id(t: Any, name: str, rtype: int) -> Any:
    return t["spice_msgs/msg/Id"](id=name, robot_type=t["spice_msgs/msg/RobotType"](type=rtype))


def _time(t: Any, ns: int) -> Any:
    return t["builtin_interfaces/msg/Time"](sec=ns // _S, nanosec=ns % _S)


def _transform(t: Any, stamp: int, parent: str, child: str, x: float, y: float, yaw: float) -> Any:
    return t["geometry_msgs/msg/TransformStamped"](
        header=t["std_msgs/msg/Header"](stamp=_time(t, BAG_START_NS + stamp), frame_id=parent),
        child_frame_id=child,
        transform=t["geometry_msgs/msg/Transform"](
            translation=t["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0),
            rotation=t["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
            ),
        ),
    )


def _tf(t: Any, run: Script, end: int, rng: np.random.Generator) -> list[tuple[int, str, str, Any]]:
    def tf(at: int, *parts: Any) -> tuple[int, str, str, Any]:
        return (at, "/tf", _TF, t[_TF](transforms=list(parts)))

    statics = [_transform(t, 0, "map", name, x, y, 0.0) for name, _, x, y in STATIONS]
    out = [(0, "/tf_static", _TF, t[_TF](transforms=statics))]
    for k, (name, joined) in enumerate(sorted(run.joined.items())):
        style = k % 6
        if style == 4:
            out.append(
                (
                    joined,
                    "/tf_static",
                    _TF,
                    t[_TF](transforms=[_transform(t, joined, "map", f"{name}/odom", *_ODOM_07)]),
                )
            )
        phase = int(rng.integers(0, _TICK // 1_000_000)) * 1_000_000
        segments = run.motion[name]
        drift = 0.0
        for at in range(joined + phase, end, _TICK):
            x, y, yaw = _pose(segments, at)
            x += float(rng.normal(0, 0.01))
            y += float(rng.normal(0, 0.01))
            if style < 2:
                out.append(tf(at, _transform(t, at, "map", f"{name}_base_link", x, y, yaw)))
            elif style < 4:
                out.append(tf(at, _transform(t, at, "map", f"{name}/base_link", x, y, yaw)))
            elif style == 4:
                ox, oy, oyaw = _relative(_ODOM_07, (x, y, yaw))
                out.append(
                    tf(at, _transform(t, at, f"{name}/odom", f"{name}/base_link", ox, oy, oyaw))
                )
            else:
                if (at - joined - phase) % _S == 0:
                    drift += float(rng.normal(0, 0.005))
                    out.append(
                        tf(at, _transform(t, at, "map", f"{name}_odom", drift, -drift, drift))
                    )
                ox, oy, oyaw = _relative((drift, -drift, drift), (x, y, yaw))
                out.append(
                    tf(at, _transform(t, at, f"{name}_odom", f"{name}_base_link", ox, oy, oyaw))
                )
    return out


def _relative(
    frame: tuple[float, float, float], pose: tuple[float, float, float]
) -> tuple[float, float, float]:
    """`pose` (in map) expressed in `frame` (a pose in map)."""
    fx, fy, fyaw = frame
    dx, dy = pose[0] - fx, pose[1] - fy
    c, s = math.cos(fyaw), math.sin(fyaw)
    return c * dx + s * dy, -s * dx + c * dy, pose[2] - fyaw


def _pose(segments: list[Segment], at: int) -> tuple[float, float, float]:
    """Where a carrier is at `at` on its straight-line segments, heading along the last one."""
    current = segments[0]
    for seg in segments:
        if seg.t0 > at:
            break
        current = seg
    yaw = (
        math.atan2(current.y1 - current.y0, current.x1 - current.x0)
        if current.t1 > current.t0
        else 0.0
    )
    if at >= current.t1 or current.t1 == current.t0:
        return current.x1, current.y1, yaw
    f = (at - current.t0) / (current.t1 - current.t0)
    return (
        current.x0 + f * (current.x1 - current.x0),
        current.y0 + f * (current.y1 - current.y0),
        yaw,
    )


def _periodic(
    t: Any, run: Script, end: int, rng: np.random.Generator, unknown: bool
) -> list[tuple[int, str, str, Any]]:
    """Plans, costmaps and system performance once a second; the unknown type at 0.5 Hz."""
    out: list[tuple[int, str, str, Any]] = []
    for at in range(_S // 2, end, _S):
        markers = []
        for name, segments in sorted(run.motion.items()):
            seg = next((s for s in segments if s.t0 <= at < s.t1), None)
            if seg is None:
                continue
            x, y, _ = _pose(segments, at)
            points = [
                t["geometry_msgs/msg/Point"](x=px, y=py, z=0.0)
                for px, py in ((x, y), (seg.x1, seg.y1))
            ]
            markers.append(_marker(t, at, name, points))
        out.append(
            (
                at,
                "/planned_paths",
                "visualization_msgs/msg/MarkerArray",
                t["visualization_msgs/msg/MarkerArray"](markers=markers),
            )
        )
        out.append(
            (at, "/prioritized_costmap", "nav_msgs/msg/OccupancyGrid", _grid(t, at, 40, 32, rng))
        )
        if at % (2 * _S) == _S // 2:
            for name, _, _, _ in STATIONS:
                out.append(
                    (
                        at,
                        f"/queue_costmap/{name}",
                        "nav_msgs/msg/OccupancyGrid",
                        _grid(t, at, 16, 16, rng),
                    )
                )
        out.append(
            (
                at,
                "/system_performance",
                "spice_msgs/msg/Performance",
                t["spice_msgs/msg/Performance"](
                    cpu_usage=float(rng.uniform(20, 60)),
                    mega_bit_upload=float(rng.uniform(1, 5)),
                    mega_bit_download=float(rng.uniform(1, 5)),
                    packet_loss_percent=float(rng.uniform(0, 1)),
                    packets_sent=int(at // 1_000_000),
                    packets_received=int(at // 1_000_000),
                    packets_sent_dropped=0,
                    packets_received_dropped=0,
                ),
            )
        )
        if unknown and at % (2 * _S) == _S // 2:
            out.append((at, "/battery_level", UNKNOWN_TYPE, _battery(at, rng)))
    return out


def _marker(t: Any, at: int, ns: str, points: list[Any]) -> Any:
    m = t["visualization_msgs/msg/Marker"]
    zero = t["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0)
    return m(
        header=t["std_msgs/msg/Header"](stamp=_time(t, BAG_START_NS + at), frame_id="map"),
        ns=ns,
        id=0,
        type=4,
        action=0,
        pose=t["geometry_msgs/msg/Pose"](
            position=zero, orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
        ),
        scale=t["geometry_msgs/msg/Vector3"](x=0.05, y=0.0, z=0.0),
        color=t["std_msgs/msg/ColorRGBA"](r=0.1, g=0.5, b=0.9, a=1.0),
        lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        frame_locked=False,
        points=points,
        colors=[],
        texture_resource="",
        texture=t["sensor_msgs/msg/CompressedImage"](
            header=t["std_msgs/msg/Header"](stamp=_time(t, 0), frame_id=""),
            format="",
            data=np.zeros(0, dtype=np.uint8),
        ),
        uv_coordinates=[],
        text="",
        mesh_resource="",
        mesh_file=t["visualization_msgs/msg/MeshFile"](
            filename="", data=np.zeros(0, dtype=np.uint8)
        ),
        mesh_use_embedded_materials=False,
    )


def _grid(t: Any, at: int, width: int, height: int, rng: np.random.Generator) -> Any:
    info = t["nav_msgs/msg/MapMetaData"](
        map_load_time=_time(t, BAG_START_NS),
        resolution=0.25,
        width=width,
        height=height,
        origin=t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )
    cells = rng.integers(0, 101, size=width * height).astype(np.int8)
    return t["nav_msgs/msg/OccupancyGrid"](
        header=t["std_msgs/msg/Header"](stamp=_time(t, BAG_START_NS + at), frame_id="map"),
        info=info,
        data=cells,
    )


def _battery(at: int, rng: np.random.Generator) -> bytes:
    """CDR of a type no store of this bag knows (serialized with a private store)."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg("float32 percent\nuint32 cycles\n", UNKNOWN_TYPE))
    body = store.types[UNKNOWN_TYPE](percent=float(rng.uniform(40, 90)), cycles=int(at // _S))
    return bytes(store.serialize_cdr(body, UNKNOWN_TYPE))


def _to_humble(bag: Path, db3: Path) -> None:
    """Rewrite a rosbags version-8 sqlite3 bag as ROS 2 Humble writes it (version 5)."""
    from ruamel.yaml import YAML

    con = sqlite3.connect(db3)
    with con:
        con.executescript(
            """
            DROP TABLE message_definitions;
            CREATE TABLE topics_humble(id INTEGER PRIMARY KEY, name TEXT NOT NULL,
              type TEXT NOT NULL, serialization_format TEXT NOT NULL,
              offered_qos_profiles TEXT NOT NULL);
            INSERT INTO topics_humble SELECT id, name, type, serialization_format,
              offered_qos_profiles FROM topics;
            DROP TABLE topics;
            ALTER TABLE topics_humble RENAME TO topics;
            UPDATE schema SET schema_version = 3, ros_distro = 'humble';
            """
        )
    con.execute("VACUUM")
    con.close()
    yaml = YAML(typ="safe")
    meta = bag / "metadata.yaml"
    doc = yaml.load(meta.read_text())
    info = doc["rosbag2_bagfile_information"]
    info["version"] = 5
    info.pop("ros_distro", None)
    info.pop("custom_data", None)
    for topic in info["topics_with_message_count"]:
        topic["topic_metadata"].pop("type_description_hash", None)
    with open(meta, "w") as f:
        yaml.dump(doc, f)

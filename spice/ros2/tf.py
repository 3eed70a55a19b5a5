"""Carrier poses from `/tf`: a fast decoder for `tf2_msgs/msg/TFMessage` and the tf tree.

The robots published `map` -> `<robot>_base_link` at 10 Hz (report 4.3.1);
other stacks publish a namespaced child frame (`polybot03/base_link`) or a
chain (`map` -> `odom` -> `base_link`, with fixed parts on `/tf_static`).
`TfTree` keeps the latest transform of every edge and composes a base frame's
chain up to `map` in full 3-D (quaternions), then projects it onto the floor:
x, y and the yaw about z.

`decode_tf` reads the CDR of a TFMessage with `struct` directly: tf is most
of a recording, and rosbags' generic deserializer builds a Python object per
header, vector and quaternion. It is used only where the type store's
definitions of TFMessage and the types it is made of are Humble's own
(`standard_tf`); otherwise the importer deserializes with the type store.
"""

from __future__ import annotations

import struct
from typing import TYPE_CHECKING, Any

from spice.floor.frames import base_robot, yaw
from spice.ros2.types import defines_as_humble

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ["TfTree", "Transform", "base_robot", "decode_tf", "from_message", "standard_tf", "yaw"]

#: (parent frame, child frame, tx, ty, tz, qx, qy, qz, qw).
Transform = tuple[str, str, float, float, float, float, float, float, float]

_TF_TYPES = (
    "tf2_msgs/msg/TFMessage",
    "geometry_msgs/msg/TransformStamped",
    "std_msgs/msg/Header",
    "builtin_interfaces/msg/Time",
    "geometry_msgs/msg/Transform",
    "geometry_msgs/msg/Vector3",
    "geometry_msgs/msg/Quaternion",
)
_U32 = struct.Struct("<I")
_SEVEN = struct.Struct("<7d")


def standard_tf(store: Typestore) -> bool:
    """Whether `store` defines TFMessage and its parts exactly as ROS 2 Humble does."""
    return defines_as_humble(store, _TF_TYPES)


def decode_tf(raw: bytes) -> list[Transform]:
    """The transforms of a little-endian CDR TFMessage; ValueError if the bytes are not one."""
    if raw[:2] != b"\x00\x01":
        raise ValueError("not little-endian CDR")
    unpack, seven, size = _U32.unpack_from, _SEVEN.unpack_from, len(raw)
    try:
        (count,) = unpack(raw, 4)
        out: list[Transform] = []
        at = 8  # offsets are absolute; CDR aligns relative to the payload at byte 4
        for _ in range(count):
            at += 8 + (-at % 4)  # the stamp: sec, nanosec
            (n,) = unpack(raw, at)
            end = at + 4 + n
            if n == 0 or end > size:
                raise ValueError("frame id beyond the message")
            parent = raw[at + 4 : end - 1].decode()
            at = end + (-end % 4)
            (n,) = unpack(raw, at)
            end = at + 4 + n
            if n == 0 or end > size:
                raise ValueError("child frame id beyond the message")
            child = raw[at + 4 : end - 1].decode()
            at = end + (-(end - 4) % 8)
            x, y, z, qx, qy, qz, qw = seven(raw, at)
            out.append((parent, child, x, y, z, qx, qy, qz, qw))
            at += 56
    except struct.error as err:
        raise ValueError(f"TFMessage ends early: {err}") from err
    if at + 3 < size:  # CDR pads to 4 at most; more is not this type (as rosbags checks)
        raise ValueError("bytes left over after the TFMessage")
    return out


def from_message(message: Any) -> list[Transform]:
    """The transforms of a TFMessage deserialized by rosbags."""
    out: list[Transform] = []
    for ts in message.transforms:
        t, q = ts.transform.translation, ts.transform.rotation
        out.append((ts.header.frame_id, ts.child_frame_id, t.x, t.y, t.z, q.x, q.y, q.z, q.w))
    return out


_Pose3 = tuple[float, float, float, float, float, float, float]


class TfTree:
    """The latest transform of every edge (child -> parent), dynamic and static alike."""

    def __init__(self) -> None:
        self._edges: dict[str, tuple[str, _Pose3]] = {}

    def set(self, tf: Transform) -> str:
        """Take one transform; returns its child frame (without a leading `/`)."""
        parent, child = tf[0].lstrip("/"), tf[1].lstrip("/")
        self._edges[child] = (parent, tf[2:])
        return child

    def in_map(self, frame: str) -> _Pose3 | None:
        """`frame` in `map`, composed along its chain; None if the chain does not reach `map`."""
        edge = self._edges.get(frame)
        if edge is None:
            return None
        parent, pose = edge
        if parent == "map":
            return pose
        seen = {frame}
        while parent != "map":
            up = self._edges.get(parent)
            if up is None or parent in seen:  # a chain that stops short, or a loop
                return None
            seen.add(parent)
            parent, above = up
            pose = _compose(above, pose)
        return pose


def _compose(a: _Pose3, b: _Pose3) -> _Pose3:
    """a * b: b's pose expressed in the frame a's pose is in."""
    ax, ay, az, aqx, aqy, aqz, aqw = a
    bx, by, bz, bqx, bqy, bqz, bqw = b
    # rotate b's translation by a's quaternion: v' = v + 2w(q x v) + 2 q x (q x v)
    cx = aqy * bz - aqz * by
    cy = aqz * bx - aqx * bz
    cz = aqx * by - aqy * bx
    dx = aqy * cz - aqz * cy
    dy = aqz * cx - aqx * cz
    dz = aqx * cy - aqy * cx
    x = ax + bx + 2.0 * (aqw * cx + dx)
    y = ay + by + 2.0 * (aqw * cy + dy)
    z = az + bz + 2.0 * (aqw * cz + dz)
    qw = aqw * bqw - aqx * bqx - aqy * bqy - aqz * bqz
    qx = aqw * bqx + aqx * bqw + aqy * bqz - aqz * bqy
    qy = aqw * bqy - aqx * bqz + aqy * bqw + aqz * bqx
    qz = aqw * bqz + aqx * bqy - aqy * bqx + aqz * bqw
    return (x, y, z, qx, qy, qz, qw)

"""A fast decoder for `visualization_msgs/msg/MarkerArray`, the planners' `/planned_paths`.

After tf, the planned paths are the costliest part of a recording to read:
rosbags' generic deserializer builds a Python object per point, colour and
nested header. `decode_markers` reads the CDR with `struct` and keeps only what
a plan needs (`Marker`); like `decode_tf` it is used only where the type
store's definitions of the marker types are ROS 2 Humble's own
(`standard_markers`), else `from_message` converts what rosbags deserialized.
A property test holds the two to the same result on messages rosbags writes.
"""

from __future__ import annotations

import struct
from typing import TYPE_CHECKING, Any, NamedTuple

from spice.ros2.types import defines_as_humble

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ["Marker", "decode_markers", "from_message", "standard_markers"]

_TYPES = (
    "visualization_msgs/msg/MarkerArray",
    "visualization_msgs/msg/Marker",
    "visualization_msgs/msg/UVCoordinate",
    "visualization_msgs/msg/MeshFile",
    "sensor_msgs/msg/CompressedImage",
    "std_msgs/msg/Header",
    "std_msgs/msg/ColorRGBA",
    "builtin_interfaces/msg/Time",
    "builtin_interfaces/msg/Duration",
    "geometry_msgs/msg/Pose",
    "geometry_msgs/msg/Point",
    "geometry_msgs/msg/Quaternion",
    "geometry_msgs/msg/Vector3",
)
_U32 = struct.Struct("<I")
_I32X3 = struct.Struct("<iii")
_SEVEN = struct.Struct("<7d")


class Marker(NamedTuple):
    """What a plan needs of one marker."""

    frame_id: str
    ns: str
    type: int
    action: int
    pose: tuple[float, float, float, float, float, float, float]
    """position x, y, z and orientation x, y, z, w"""
    points: tuple[tuple[float, float], ...]
    """x, y of each point"""
    text: str


def standard_markers(store: Typestore) -> bool:
    """Whether `store` defines MarkerArray and its parts exactly as ROS 2 Humble does."""
    return defines_as_humble(store, _TYPES)


class _Cursor:
    """A read position in CDR bytes; alignment is relative to the payload at byte 4."""

    __slots__ = ("at", "raw")

    def __init__(self, raw: bytes) -> None:
        self.raw, self.at = raw, 4

    def align(self, n: int) -> None:
        self.at += -(self.at - 4) % n

    def u32(self) -> int:
        self.align(4)
        value: int = _U32.unpack_from(self.raw, self.at)[0]
        self.at += 4
        return value

    def string(self) -> str:
        n = self.u32()
        end = self.at + n
        if n == 0 or end > len(self.raw):
            raise ValueError("a string runs past the message")
        text = self.raw[self.at : end - 1].decode()
        self.at = end
        return text

    def skip(self, count: int, size: int, align: int) -> None:
        """Skip a sequence of `count` elements of `size` bytes aligned to `align`."""
        if count:
            self.align(align)
            self.at += count * size

    def skip_bytes(self) -> None:
        n = self.u32()  # first: `self.at += self.u32()` would add to the position before it
        self.at += n


def decode_markers(raw: bytes) -> list[Marker]:
    """The markers of a little-endian CDR MarkerArray; ValueError if the bytes are not one."""
    if raw[:2] != b"\x00\x01":
        raise ValueError("not little-endian CDR")
    c = _Cursor(raw)
    try:
        markers = [_marker(c) for _ in range(c.u32())]
    except (struct.error, UnicodeDecodeError) as err:
        raise ValueError(f"MarkerArray ends early or is malformed: {err}") from err
    if c.at > len(raw) or c.at + 3 < len(raw):  # CDR pads to 4 at most (as rosbags checks)
        raise ValueError("the bytes are not one MarkerArray")
    return markers


def _marker(c: _Cursor) -> Marker:
    c.align(4)
    c.at += 8  # header stamp: sec, nanosec
    frame_id = c.string()
    ns = c.string()
    c.align(4)
    _, kind, action = _I32X3.unpack_from(c.raw, c.at)
    c.at += 12
    c.align(8)
    pose = _SEVEN.unpack_from(c.raw, c.at)
    c.at += 56 + 24  # pose, then scale (3 float64, aligned with it)
    c.align(4)
    c.at += 16 + 8 + 1  # color (4 float32), lifetime (sec, nanosec), frame_locked
    n = c.u32()
    points: tuple[tuple[float, float], ...] = ()
    if n:
        c.align(8)
        xyz = struct.unpack_from(f"<{3 * n}d", c.raw, c.at)
        c.at += 24 * n
        points = tuple(zip(xyz[0::3], xyz[1::3], strict=True))
    c.skip(c.u32(), 16, 4)  # colors
    c.string()  # texture_resource
    c.align(4)
    c.at += 8  # texture: header stamp
    c.string()  # texture: header frame_id
    c.string()  # texture: format
    c.skip_bytes()  # texture: data
    c.skip(c.u32(), 8, 4)  # uv_coordinates
    text = c.string()
    c.string()  # mesh_resource
    c.string()  # mesh_file: filename
    c.skip_bytes()  # mesh_file: data
    c.at += 1  # mesh_use_embedded_materials
    return Marker(frame_id, ns, kind, action, pose, points, text)


def from_message(message: Any) -> list[Marker]:
    """The markers of a MarkerArray deserialized by rosbags."""
    out: list[Marker] = []
    for m in message.markers:
        p, q = m.pose.position, m.pose.orientation
        out.append(
            Marker(
                m.header.frame_id,
                m.ns,
                m.type,
                m.action,
                (p.x, p.y, p.z, q.x, q.y, q.z, q.w),
                tuple((pt.x, pt.y) for pt in m.points),
                m.text,
            )
        )
    return out

"""Foxglove's well-known messages as JSON-ready dicts: the floor, frames and scene entities.

Every builder returns what Foxglove's JSON Schema of the type asks for, all the
required fields included (`tests/scene/test_foxglove_log.py` validates them against
the schemas as shipped). Coordinates are rounded to the millimetre: the
messages are for eyes, the events keep the exact values.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Iterable, Sequence
from typing import Any

import msgspec
import numpy as np

from spice.floor import OccupancyMap

__all__ = [
    "Colour",
    "arrow",
    "cube",
    "cylinder",
    "deletion",
    "entity",
    "frame_transforms",
    "grid",
    "line",
    "sphere",
    "stamp",
    "text",
    "turns",
]

Colour = tuple[float, float, float, float]
Json = dict[str, Any]

_S = 1_000_000_000
#: foxglove.NumericType INT8: cells as nav_msgs/OccupancyGrid holds them (-1 unknown).
_INT8 = 2
_LINE_STRIP, _LINE_LOOP = 0, 1
_NONE: list[Any] = []


def stamp(unix_ns: int) -> Json:
    """A foxglove time: whole seconds and nanoseconds since 1970."""
    return {"sec": unix_ns // _S, "nsec": unix_ns % _S}


def _r(value: float) -> float:
    return round(value, 3)


def _point(x: float, y: float, z: float = 0.0) -> Json:
    return {"x": _r(x), "y": _r(y), "z": _r(z)}


def _pose(x: float = 0.0, y: float = 0.0, yaw: float = 0.0, z: float = 0.0) -> Json:
    return {"position": _point(x, y, z), "orientation": _yaw(yaw)}


_IDENTITY = {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
             "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}  # fmt: skip


def _yaw(theta: float) -> Json:
    half = theta / 2
    return {"x": 0.0, "y": 0.0, "z": _r(math.sin(half)), "w": _r(math.cos(half))}


def _rgba(colour: Colour) -> Json:
    r, g, b, a = colour
    return {"r": r, "g": g, "b": b, "a": a}


def grid(omap: OccupancyMap, unix_ns: int, frame: str = "map") -> Json:
    """foxglove.Grid of an occupancy map: one INT8 `occupancy` field per cell (-1 unknown,
    0 free, 100 occupied), row 0 at the map's origin as the map holds it."""
    width = omap.shape[1]
    ox, oy, yaw = omap.origin
    cells = np.ascontiguousarray(omap.data, dtype=np.int8)
    return {
        "timestamp": stamp(unix_ns),
        "frame_id": frame,
        "pose": _pose(ox, oy, yaw),
        "column_count": width,
        "cell_size": {"x": omap.resolution, "y": omap.resolution},
        "row_stride": width,
        "cell_stride": 1,
        "fields": [{"name": "occupancy", "offset": 0, "type": _INT8}],
        "data": base64.b64encode(cells.tobytes()).decode("ascii"),
    }


def frame_transforms(
    unix_ns: int, poses: Sequence[tuple[str, float, float, float]], parent: str = "map"
) -> bytes:
    """A foxglove.FrameTransforms as JSON: each (child, x, y, theta) as `child`'s pose in
    `parent` on the floor, to the millimetre and a tenth of a degree, all at one time.

    Written straight to bytes with one format per message, not through dicts: a run has
    one transform per carrier per pose (10 Hz), most of its viewer channels' bytes.
    """
    template = _TRANSFORMS.get(len(poses))
    if template is None:
        template = _TRANSFORMS[len(poses)] = (
            b'{"transforms":[' + b",".join([_TRANSFORM] * len(poses)) + b"]}"
        )
    sec, nsec = divmod(unix_ns, _S)
    frame = _name(parent)
    values: list[object] = []
    for child, x, y, theta in poses:
        half = 0.5 * theta
        values += (sec, nsec, frame, _name(child), x, y, math.sin(half), math.cos(half))
    return template % tuple(values)


_TRANSFORM = (
    b'{"timestamp":{"sec":%d,"nsec":%d},"parent_frame_id":%s,"child_frame_id":%s,'
    b'"translation":{"x":%.3f,"y":%.3f,"z":0},"rotation":{"x":0,"y":0,"z":%.3f,"w":%.3f}}'
)
_TRANSFORMS: dict[int, bytes] = {}
_XYZ = b'{"x":%.3f,"y":%.3f,"z":%.3f}'
_names: dict[str, bytes] = {}


def _name(frame: str) -> bytes:
    """A frame's name as a JSON string (a run names a handful, each thousands of times)."""
    encoded = _names.get(frame)
    if encoded is None:
        encoded = _names[frame] = msgspec.json.encode(frame)
    return encoded


def entity(
    unix_ns: int,
    frame: str,
    id: str,
    *,
    lifetime_ns: int = 0,
    metadata: Iterable[tuple[str, str]] = (),
    arrows: Sequence[Json] = _NONE,
    cubes: Sequence[Json] = _NONE,
    spheres: Sequence[Json] = _NONE,
    cylinders: Sequence[Json] = _NONE,
    lines: Sequence[Json] = _NONE,
    texts: Sequence[Json] = _NONE,
) -> Json:
    """A foxglove.SceneEntity; a later one of the same id replaces it (lifetime 0: forever)."""
    return {
        "timestamp": stamp(unix_ns),
        "frame_id": frame,
        "id": id,
        "lifetime": {"sec": lifetime_ns // _S, "nsec": lifetime_ns % _S},
        "frame_locked": True,
        "metadata": [{"key": k, "value": v} for k, v in metadata],
        "arrows": list(arrows),
        "cubes": list(cubes),
        "spheres": list(spheres),
        "cylinders": list(cylinders),
        "lines": list(lines),
        "triangles": [],
        "texts": list(texts),
        "models": [],
    }


def deletion(unix_ns: int, id: str) -> Json:
    """A foxglove.SceneEntityDeletion of the entity `id` on its topic."""
    return {"timestamp": stamp(unix_ns), "type": 0, "id": id}


def cube(x: float, y: float, yaw: float, size: tuple[float, float, float], colour: Colour) -> Json:
    """A box centred at (x, y, half its height), turned by `yaw`."""
    return {
        "pose": _pose(x, y, yaw, size[2] / 2),
        "size": {"x": size[0], "y": size[1], "z": size[2]},
        "color": _rgba(colour),
    }


def cylinder(x: float, y: float, radius: float, height: float, colour: Colour) -> Json:
    """An upright cylinder standing on the floor at (x, y)."""
    return {
        "pose": _pose(x, y, 0.0, height / 2),
        "size": {"x": 2 * radius, "y": 2 * radius, "z": height},
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": _rgba(colour),
    }


def sphere(x: float, y: float, z: float, diameter: float, colour: Colour) -> Json:
    """A ball of `diameter` centred at (x, y, z)."""
    return {
        "pose": _pose(x, y, 0.0, z),
        "size": {"x": diameter, "y": diameter, "z": diameter},
        "color": _rgba(colour),
    }


def arrow(x: float, y: float, yaw: float, length: float, colour: Colour, z: float = 0.0) -> Json:
    """An arrow from (x, y) pointing along `yaw`, `length` long."""
    return {
        "pose": _pose(x, y, yaw, z),
        "shaft_length": _r(0.7 * length),
        "shaft_diameter": 0.02,
        "head_length": _r(0.3 * length),
        "head_diameter": 0.06,
        "color": _rgba(colour),
    }


def line(
    points: Iterable[tuple[float, float]],
    colour: Colour,
    *,
    closed: bool = False,
    thickness: float = 0.03,
    z: float = 0.01,
) -> Json:
    """A polyline (closed: a polygon) through `points` on the floor, `z` above it."""
    return {
        "type": _LINE_LOOP if closed else _LINE_STRIP,
        "pose": _IDENTITY,
        "thickness": thickness,
        "scale_invariant": False,
        # Pre-encoded: a path planner's plan has hundreds of points.
        "points": msgspec.Raw(b"[" + b",".join(_XYZ % (x, y, z) for x, y in points) + b"]"),
        "color": _rgba(colour),
        "colors": [],
        "indices": [],
    }


def turns(points: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """`points` without those that lie on the straight way between their neighbours: the
    same polyline drawn, a grid planner's path in a quarter of the points."""
    if len(points) < 3:
        return list(points)
    kept = [points[0]]
    a, b = points[0], points[1]
    for c in points[2:]:
        # b is dropped when it lies on the way from a on to c: twice the triangle's area
        # (m^2) under 1e-9, far below a millimetre's width, and no turn back.
        ux, uy, vx, vy = b[0] - a[0], b[1] - a[1], c[0] - b[0], c[1] - b[1]
        if abs(ux * vy - uy * vx) > 1e-9 or ux * vx + uy * vy <= 0.0:
            kept.append(b)
            a = b
        b = c
    kept.append(b)
    return kept


def text(x: float, y: float, z: float, words: str, colour: Colour, size: float = 14.0) -> Json:
    """A label facing the camera at (x, y, z), `size` pixels high whatever the zoom."""
    return {
        "pose": _pose(x, y, 0.0, z),
        "billboard": True,
        "font_size": size,
        "scale_invariant": True,
        "color": _rgba(colour),
        "text": words,
    }

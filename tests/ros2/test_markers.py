"""The fast MarkerArray decoder reads what rosbags writes exactly as rosbags reads it."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.ros2.markers import decode_markers, from_message, standard_markers
from spice.ros2.types import typestore

STORE = typestore()
T = STORE.types
floats = st.floats(allow_nan=False, allow_infinity=False, width=64)
names = st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=12)


def time() -> Any:
    return T["builtin_interfaces/msg/Time"](sec=3, nanosec=7)


@st.composite
def markers(draw: st.DrawFn) -> Any:
    point = T["geometry_msgs/msg/Point"]
    color = T["std_msgs/msg/ColorRGBA"]
    n = draw(st.integers(0, 6))
    return T["visualization_msgs/msg/Marker"](
        header=T["std_msgs/msg/Header"](stamp=time(), frame_id=draw(names)),
        ns=draw(names),
        id=draw(st.integers(-(2**31), 2**31 - 1)),
        type=draw(st.integers(0, 11)),
        action=draw(st.integers(0, 3)),
        pose=T["geometry_msgs/msg/Pose"](
            position=point(x=draw(floats), y=draw(floats), z=draw(floats)),
            orientation=T["geometry_msgs/msg/Quaternion"](
                x=draw(floats), y=draw(floats), z=draw(floats), w=draw(floats)
            ),
        ),
        scale=T["geometry_msgs/msg/Vector3"](x=0.1, y=0.1, z=0.1),
        color=color(r=1.0, g=0.5, b=0.0, a=1.0),
        lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        frame_locked=draw(st.booleans()),
        points=[point(x=draw(floats), y=draw(floats), z=0.0) for _ in range(n)],
        colors=[color(r=0.0, g=0.0, b=1.0, a=1.0) for _ in range(draw(st.integers(0, 3)))],
        texture_resource=draw(names),
        texture=T["sensor_msgs/msg/CompressedImage"](
            header=T["std_msgs/msg/Header"](stamp=time(), frame_id=draw(names)),
            format=draw(names),
            data=np.frombuffer(draw(st.binary(max_size=9)), dtype=np.uint8),
        ),
        uv_coordinates=[
            T["visualization_msgs/msg/UVCoordinate"](u=0.5, v=0.25)
            for _ in range(draw(st.integers(0, 2)))
        ],
        text=draw(names),
        mesh_resource=draw(names),
        mesh_file=T["visualization_msgs/msg/MeshFile"](
            filename=draw(names), data=np.frombuffer(draw(st.binary(max_size=5)), dtype=np.uint8)
        ),
        mesh_use_embedded_materials=draw(st.booleans()),
    )


@settings(max_examples=200, deadline=None)
@given(ms=st.lists(markers(), max_size=4))
def test_fast_and_rosbags_decoding_agree(ms: list[Any]) -> None:
    name = "visualization_msgs/msg/MarkerArray"
    raw = bytes(STORE.serialize_cdr(T[name](markers=ms), name))
    assert decode_markers(raw) == from_message(STORE.deserialize_cdr(raw, name))


def test_the_shipped_store_is_humbles_and_bad_bytes_are_refused() -> None:
    assert standard_markers(STORE)
    name = "visualization_msgs/msg/MarkerArray"
    raw = bytes(STORE.serialize_cdr(T[name](markers=[]), name))
    assert decode_markers(raw) == []
    for bad in (raw[:-4] + b"\x05\x00\x00\x00", b"\x01\x00" + raw[2:], raw + bytes(8)):
        with pytest.raises(ValueError):
            decode_markers(bad)

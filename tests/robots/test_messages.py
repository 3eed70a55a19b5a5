"""The live run's messages are ROS 2's on the wire: the same CDR as rosbags' Humble types."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_typestore

from spice.floor.frames import yaw
from spice.robots.messages import TFMessage, Twist, base_link, transform, twist

_STORE = get_typestore(Stores.ROS2_HUMBLE)
_FINITE = st.floats(-1e6, 1e6, allow_nan=False)


@given(_FINITE, _FINITE)
def test_a_twist_is_geometry_msgs_twist(v: float, omega: float) -> None:
    ours = twist(v, omega).serialize()
    theirs = _STORE.deserialize_cdr(ours, "geometry_msgs/msg/Twist")
    assert (theirs.linear.x, theirs.angular.z) == (v, omega)
    assert bytes(_STORE.serialize_cdr(theirs, "geometry_msgs/msg/Twist")) == ours
    assert Twist.__idl_typename__ == "geometry_msgs::msg::dds_::Twist_"


@given(
    st.lists(
        st.tuples(
            st.text("abcxyz_0123", min_size=1, max_size=12),
            _FINITE,
            _FINITE,
            st.floats(-math.pi, math.pi),
        ),
        max_size=4,
    ),
    st.integers(0, 2**31 * 1_000_000_000 - 1),  # builtin_interfaces/Time: int32 seconds
)
def test_a_tf_message_is_tf2_msgs_tfmessage(
    poses: list[tuple[str, float, float, float]], unix_ns: int
) -> None:
    message = TFMessage([transform("map", base_link(n), x, y, t, unix_ns) for n, x, y, t in poses])
    ours = message.serialize()
    theirs = _STORE.deserialize_cdr(ours, "tf2_msgs/msg/TFMessage")
    assert bytes(_STORE.serialize_cdr(theirs, "tf2_msgs/msg/TFMessage")) == ours
    for tf, (name, x, y, _) in zip(theirs.transforms, poses, strict=True):
        assert tf.child_frame_id == f"{name}_base_link" and tf.header.frame_id == "map"
        assert tf.header.stamp.sec * 1_000_000_000 + tf.header.stamp.nanosec == unix_ns
        assert (tf.transform.translation.x, tf.transform.translation.y) == (x, y)
    back = TFMessage.deserialize(ours)
    for tf, (_, _, _, theta) in zip(back.transforms, poses, strict=True):
        assert math.isclose(math.remainder(yaw(*_xyzw(tf.transform.rotation)) - theta, 2 * math.pi),
                            0.0, abs_tol=1e-9)  # fmt: skip


def _xyzw(q: object) -> tuple[float, float, float, float]:
    return q.x, q.y, q.z, q.w  # type: ignore[attr-defined]

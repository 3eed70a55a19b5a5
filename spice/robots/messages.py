"""The ROS 2 messages of a live run, as CycloneDDS types with ROS 2's DDS names.

A ROS 2 type `pkg/msg/Type` is the DDS type `pkg::msg::dds_::Type_`; its CDR is
what these dataclasses serialise to (`tests/robots/test_messages.py` holds them
byte for byte to rosbags' Humble serialiser). Only the types a live run reads or
writes are here: `/tf` in, `/<robot>/cmd_vel` out.
"""

# No `from __future__ import annotations`: CycloneDDS reads the fields' types at run time.
import math
from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, int32, sequence, uint32

__all__ = [
    "TF_TOPIC",
    "Header",
    "Quaternion",
    "TFMessage",
    "Time",
    "Transform",
    "TransformStamped",
    "Twist",
    "Vector3",
    "base_link",
    "cmd_vel_topic",
    "transform",
    "twist",
]

#: The DDS topic of ROS 2's `/tf`.
TF_TOPIC = "rt/tf"
_S = 1_000_000_000


@final
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    """builtin_interfaces/Time."""

    sec: int32 = 0
    nanosec: uint32 = 0


@final
@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    """std_msgs/Header."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@final
@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    """geometry_msgs/Vector3."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@final
@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    """geometry_msgs/Quaternion."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@final
@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    """geometry_msgs/Transform."""

    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@final
@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    """geometry_msgs/TransformStamped."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@final
@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    """tf2_msgs/TFMessage."""

    # CycloneDDS reads `sequence[T]` at run time; its stubs do not take the parameter.
    transforms: sequence[TransformStamped] = field(default_factory=list)  # type: ignore[type-arg,assignment]


@final
@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    """geometry_msgs/Twist."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


def cmd_vel_topic(robot: str) -> str:
    """The DDS topic of a robot's `/<robot>/cmd_vel`."""
    return f"rt/{robot}/cmd_vel"


def base_link(robot: str) -> str:
    """The frame a robot's pose is published for, as the lab stack names it."""
    return f"{robot}_base_link"


def twist(v: float, omega: float) -> Twist:
    """A planar velocity command: `v` m/s forward, `omega` rad/s counter-clockwise."""
    return Twist(Vector3(v, 0.0, 0.0), Vector3(0.0, 0.0, omega))


def transform(
    parent: str, child: str, x: float, y: float, theta: float, unix_ns: int
) -> TransformStamped:
    """`child`'s pose on the floor in `parent` at `unix_ns`."""
    sec, nsec = divmod(unix_ns, _S)
    half = 0.5 * theta
    return TransformStamped(
        Header(Time(sec, nsec), parent),
        child,
        Transform(Vector3(x, y, 0.0), Quaternion(0.0, 0.0, math.sin(half), math.cos(half))),
    )

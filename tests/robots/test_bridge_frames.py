"""The bridge takes a robot's pose under either name a ROS stack gives its base frame."""

from __future__ import annotations

import math
import time

from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic

from spice.robots.bridge import RobotBridge
from spice.robots.dds import TF_OUT, open_domain
from spice.robots.messages import TF_TOPIC, TFMessage, transform


def test_lab_and_namespaced_base_frames_are_both_poses(domain: int) -> None:
    bridge = RobotBridge({"c1": "polybot01", "c2": "polybot02"}, domain, interface="lo")
    _, participant = open_domain(domain, "lo")
    writer = DataWriter(participant, Topic(participant, TF_TOPIC, TFMessage), qos=TF_OUT)
    got: dict[str, object] = {}
    try:
        deadline = time.monotonic() + 10.0
        while len(got) < 2:
            assert time.monotonic() < deadline, f"only {sorted(got)} arrived"
            stamp = time.time_ns()
            writer.write(
                TFMessage(
                    [
                        transform("map", "polybot01_base_link", 1.0, 2.0, 0.5, stamp),
                        transform("/map", "/polybot02/base_link", 3.0, 4.0, -1.0, stamp),
                        transform("map", "forklift/base_link", 5.0, 5.0, 0.0, stamp),
                        transform("odom", "polybot01_base_link", 9.0, 9.0, 0.0, stamp),
                    ]
                )
            )
            time.sleep(0.05)
            got.update(bridge.poll())
    finally:
        bridge.close()
    one, two = got["c1"], got["c2"]
    assert (one.x, one.y) == (1.0, 2.0) and math.isclose(one.theta, 0.5)  # type: ignore[attr-defined]
    assert (two.x, two.y) == (3.0, 4.0) and math.isclose(two.theta, -1.0)  # type: ignore[attr-defined]
    # Another robot's frame and a pose in another parent frame are counted, not taken.
    assert bridge.ignored >= 2

"""The bridge's safety: a robot's command drops to zero when the loop stalls, when its pose
goes stale, and when the bridge closes; a stale robot is never sent a moving command."""

from __future__ import annotations

import threading
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from spice.robots.bridge import RobotBridge
from spice.robots.dds import COMMANDS
from spice.robots.messages import Twist, cmd_vel_topic
from spice.robots.virtual import VirtualRobots


def _until(check: object, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not check():  # type: ignore[operator]
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def test_a_stalled_loop_and_a_stale_pose_zero_the_command(domain: int) -> None:
    robots = VirtualRobots({"polybot01": (1.0, 1.0, 0.0)}, domain, interface="lo")
    serving = threading.Thread(target=robots.run, daemon=True)
    serving.start()
    bridge = RobotBridge({"polybot01": "polybot01"}, domain, interface="lo")
    participant = DomainParticipant(domain)
    reader = DataReader(participant, Topic(participant, cmd_vel_topic("polybot01"), Twist),
                        qos=COMMANDS)  # fmt: skip
    seen: list[tuple[float, float, float]] = []

    def commands() -> list[tuple[float, float, float]]:
        seen.extend((time.monotonic(), m.linear.x, m.angular.z) for m in reader.take(64)
                    if isinstance(m, Twist))  # fmt: skip
        return seen

    try:
        _until(lambda: bridge.poll() or bridge.fresh("polybot01"))
        bridge.beat()
        bridge.command("polybot01", 0.3, 0.1)
        _until(lambda: any(v == 0.3 for _, v, _ in commands()))
        sent = time.monotonic()
        # No beat from here: the loop has stalled. Within 0.2 s and a watchdog period,
        # the robot is sent zero.
        _until(lambda: commands()[-1][1:] == (0.0, 0.0), timeout=2.0)
        assert commands()[-1][0] - sent < 0.5
        # The robot goes silent: its pose is stale, and a moving command goes out as zero.
        robots.stop()
        serving.join()
        for _ in range(14):  # the loop polls every period, as a run does
            bridge.poll()
            time.sleep(0.05)
        assert not bridge.fresh("polybot01")
        bridge.beat()
        bridge.command("polybot01", 0.3, 0.0)
        _until(lambda: len(commands()) >= 3)
        assert commands()[-1][1:] == (0.0, 0.0)
    finally:
        bridge.close()
    _until(lambda: commands()[-1][1:] == (0.0, 0.0))
    assert robots.commands_taken >= 1

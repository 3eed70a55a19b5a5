"""The live run's end of the wire: the robots' poses in, their velocity commands out.

`RobotBridge` reads `map` -> `<robot>_base_link` (or `<robot>/base_link`) transforms
from `/tf` (or another topic of `tf2_msgs/TFMessage`) and writes `geometry_msgs/Twist` on
`/<robot>/cmd_vel`. The run loop `poll`s it once a control period and sends each
robot's command through it; a watchdog thread zeroes every robot's command when
the loop has not beaten for `stall_s`, and a robot's whose pose is older than
`stale_s`. `close` (and leaving the `with` block, Ctrl-C included) zeroes them all.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import TracebackType

from cyclonedds.core import Listener
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from spice.floor.frames import base_robot, yaw
from spice.robots.dds import COMMANDS, POSES_IN, open_domain
from spice.robots.messages import (
    TF_TOPIC,
    TFMessage,
    Twist,
    cmd_vel_topic,
    twist,
)

__all__ = ["Received", "RobotBridge"]

_S = 1_000_000_000
#: Samples taken from the pose reader at once.
_TAKE = 512
#: Latencies and beats kept for the figures (the last ones).
_KEPT = 100_000


@dataclass(frozen=True, slots=True)
class Received:
    """A robot's latest pose as it came: where, its stamp, and when it was taken (monotonic)."""

    x: float
    y: float
    theta: float
    stamp_ns: int
    """The transform's header stamp, Unix ns."""
    taken_s: float
    """When it arrived, on the bridge's clock (monotonic)."""


class RobotBridge:
    """Poses in, commands out, for `robots` (carrier id -> robot name) on DDS `domain_id`."""

    def __init__(
        self,
        robots: Mapping[str, str],
        domain_id: int,
        *,
        interface: str | None = None,
        pose_topic: str = "/tf",
        parent: str = "map",
        stale_s: float = 0.5,
        stall_s: float = 0.2,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.robots = dict(robots)
        self._by_robot = {robot: cid for cid, robot in self.robots.items()}
        """Its carrier by robot name: a pose's child frame names the robot (`base_robot`)."""
        self._parent = parent
        self._clock = clock
        self._stale_s, self._stall_s = stale_s, stall_s
        self._lock = threading.Lock()
        self._arrived: dict[str, Received] = {}
        """The latest pose of each robot that came since the last poll."""
        self._latest: dict[str, Received] = {}
        self._beat = clock()
        self._sent: dict[str, tuple[float, float]] = {}
        self._unsent: dict[str, float] = {}
        """Robots whose latest polled pose no command has followed yet: when it arrived."""
        self.latencies: deque[float] = deque(maxlen=_KEPT)
        """Seconds from a pose's arrival to the first command sent after it, per command."""
        self.beats: deque[float] = deque(maxlen=_KEPT)
        """When the loop beat (once a control period), on the bridge's clock."""
        self.ignored = 0
        """Transforms of frames that are no robot's of this run (other frames of `/tf`)."""
        self.superseded = 0
        """Poses that a later one of the same robot replaced before a period consumed it."""
        self.commands = 0
        self._domain, self._participant = open_domain(domain_id, interface)
        topic = TF_TOPIC if pose_topic == "/tf" else "rt" + pose_topic
        # Samples are taken as they arrive (a DDS thread calls the listener), stamped with
        # when: that is the start of the pose-to-command latency, and of a pose's age.
        self._reader = DataReader(
            self._participant, Topic(self._participant, topic, TFMessage), qos=POSES_IN,
            listener=Listener(on_data_available=self._arrive),  # type: ignore[no-untyped-call]
        )  # fmt: skip
        self._writers = {
            cid: DataWriter(
                self._participant,
                Topic(self._participant, cmd_vel_topic(robot), Twist),
                qos=COMMANDS,
            )
            for cid, robot in self.robots.items()
        }
        self._stop = threading.Event()
        self._watchdog = threading.Thread(target=self._watch, name="spice-watchdog", daemon=True)
        self._watchdog.start()

    def _arrive(self, reader: DataReader[TFMessage]) -> None:
        now = self._clock()
        for message in reader.take(_TAKE):
            for tf in getattr(message, "transforms", ()):  # a writer's leaving has none
                robot = base_robot(tf.child_frame_id)
                cid = None if robot is None else self._by_robot.get(robot)
                if cid is None or tf.header.frame_id.lstrip("/") != self._parent:
                    self.ignored += 1
                    continue
                stamp = tf.header.stamp.sec * _S + tf.header.stamp.nanosec
                at = tf.transform.translation
                q = tf.transform.rotation
                pose = Received(at.x, at.y, yaw(q.x, q.y, q.z, q.w), stamp, now)
                with self._lock:
                    # Of the poses since the last poll, the latest stamp wins. Not held to
                    # the poses before: a robot that restarts may start its clock again.
                    was = self._arrived.get(cid)
                    if was is not None:
                        self.superseded += 1
                    if was is None or stamp >= was.stamp_ns:
                        self._arrived[cid] = pose

    def poll(self) -> dict[str, Received]:
        """The poses that came since the last poll, the latest per robot (carrier id keyed)."""
        with self._lock:
            got, self._arrived = self._arrived, {}
            self._latest.update(got)
            for cid, pose in got.items():
                self._unsent[cid] = pose.taken_s
        return got

    def seen(self) -> set[str]:
        """The carriers whose robot has sent a pose so far."""
        with self._lock:
            return set(self._latest)

    def fresh(self, cid: str) -> bool:
        """Whether the robot's latest pose is younger than `stale_s`."""
        latest = self._latest.get(cid)
        return latest is not None and self._clock() - latest.taken_s <= self._stale_s

    def command(self, cid: str, v: float, omega: float) -> None:
        """Send the robot `v` m/s and `omega` rad/s (zero for a robot whose pose is stale)."""
        if not self.fresh(cid):
            v = omega = 0.0
        with self._lock:
            self._writers[cid].write(twist(v, omega))
            self._sent[cid] = (v, omega)
            self.commands += 1
            arrived = self._unsent.pop(cid, None)
            if arrived is not None:
                self.latencies.append(self._clock() - arrived)

    def beat(self) -> None:
        """The loop is alive: called once a control period."""
        self._beat = self._clock()
        self.beats.append(self._beat)

    def stop_all(self) -> None:
        """A zero command to every robot."""
        with self._lock:
            for cid, writer in self._writers.items():
                writer.write(twist(0.0, 0.0))
                self._sent[cid] = (0.0, 0.0)

    def close(self) -> None:
        """Zero every robot, stop the watchdog, leave the domain."""
        self._stop.set()
        self._watchdog.join(timeout=1.0)
        self.stop_all()
        # Reliable writers deliver what was written before they go: give them the time,
        # a second in all (a robot gone but not yet noticed would hold each writer).
        deadline = time.monotonic() + 1.0
        for writer in self._writers.values():
            left = deadline - time.monotonic()
            if left <= 0:
                break
            writer.wait_for_acks(int(left * _S))

    def __enter__(self) -> RobotBridge:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def _watch(self) -> None:
        period = min(self._stall_s, self._stale_s) / 4
        while not self._stop.wait(period):
            now = self._clock()
            stalled = now - self._beat > self._stall_s
            with self._lock:
                for cid, writer in self._writers.items():
                    latest = self._latest.get(cid)
                    stale = latest is None or now - latest.taken_s > self._stale_s
                    if (stalled or stale) and self._sent.get(cid, (0.0, 0.0)) != (0.0, 0.0):
                        writer.write(twist(0.0, 0.0))
                        self._sent[cid] = (0.0, 0.0)

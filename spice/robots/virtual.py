"""Virtual PolyBots: SPICE's diff-drive kinematics as robots on ROS 2's wire.

`VirtualRobots` is what `spice robots serve` runs, in a process of its own: each
robot takes `geometry_msgs/Twist` on `/<robot>/cmd_vel` (the last one holds, as a
base driver's does, until `command_timeout_s` without one stops it), moves by the
PolyBot's kinematics and limits (`spice.sim.kinematics`), and publishes its pose
as `map` -> `<robot>_base_link` on `/tf` at 10 Hz, as the lab stack did, with
localisation noise and a latency (the pose published is the one measured
`latency_s` before, stamped with that time). Robots do not touch each other or
the walls here: what this rehearses is the wire and the control loop, not contact
physics, which the simulator has.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence

import numpy as np
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from spice.robots.dds import COMMANDS, TF_OUT, open_domain
from spice.robots.messages import TF_TOPIC, TFMessage, Twist, base_link, cmd_vel_topic, transform
from spice.sim.kinematics import POLYBOT, BodyState, Limits, step

__all__ = ["VirtualRobots", "start_spots"]

_S = 1_000_000_000


class VirtualRobots:
    """`robots` (name -> start pose x, y, theta) on DDS `domain_id` (see the module)."""

    def __init__(
        self,
        robots: dict[str, tuple[float, float, float]],
        domain_id: int,
        *,
        interface: str | None = None,
        seed: int = 1,
        physics_hz: float = 50.0,
        pose_hz: float = 10.0,
        noise: tuple[float, float, float] = (0.02, 0.02, 0.01),
        latency_s: float = 0.03,
        command_timeout_s: float = 0.5,
        limits: Limits = POLYBOT,
        wall: Callable[[], float] = time.time,
    ) -> None:
        self.names = sorted(robots)
        self.bodies = {name: BodyState(*robots[name]) for name in self.names}
        self._domain, participant = open_domain(domain_id, interface)
        self._tf = DataWriter(participant, Topic(participant, TF_TOPIC, TFMessage), qos=TF_OUT)
        self._commands = {
            name: DataReader(
                participant, Topic(participant, cmd_vel_topic(name), Twist), qos=COMMANDS
            )
            for name in self.names
        }
        self._dt = 1.0 / physics_hz
        self._every = max(1, round(physics_hz / pose_hz))
        self._noise = np.asarray(noise, dtype=float)
        self._random = np.random.default_rng(seed)
        self._delay = max(0, round(latency_s * physics_hz))
        self._timeout = command_timeout_s
        self._limits = limits
        self._wall = wall
        self._held: dict[str, tuple[float, float, float]] = {
            n: (0.0, 0.0, -math.inf) for n in self.names
        }
        self._past: dict[str, deque[tuple[int, BodyState]]] = {
            n: deque(maxlen=self._delay + 1) for n in self.names
        }
        self.commands_taken = 0
        self._stop = threading.Event()

    def stop(self) -> None:
        """Make `run` return (from another thread or a signal handler)."""
        self._stop.set()

    def run(self, duration_s: float | None = None) -> None:
        """Move and publish until `stop` (or `duration_s` of wall time)."""
        started = time.monotonic()
        tick = 0
        while not self._stop.is_set():
            if duration_s is not None and time.monotonic() - started >= duration_s:
                break
            self.step(tick, started + tick * self._dt)
            tick += 1
            ahead = started + tick * self._dt - time.monotonic()
            if ahead > 0:
                self._stop.wait(ahead)

    def step(self, tick: int, now_s: float) -> None:
        """One physics period: take commands, move, and every few periods publish poses."""
        unix_ns = round(self._wall() * _S)
        for name in self.names:
            # A writer that goes (the live run ending) leaves a sample without data.
            samples = [m for m in self._commands[name].take(16) if isinstance(m, Twist)]
            if samples:
                last = samples[-1]
                self._held[name] = (last.linear.x, last.angular.z, now_s)
                self.commands_taken += len(samples)
            v, omega, at = self._held[name]
            if now_s - at > self._timeout:
                v = omega = 0.0
            body = step(self.bodies[name], v, omega, self._dt, self._limits)
            self.bodies[name] = body
            self._past[name].append((unix_ns, body))
        if tick % self._every == 0:
            for name in self.names:
                measured_ns, body = self._past[name][0]  # `latency_s` ago
                nx, ny, nt = self._random.normal(0.0, 1.0, 3) * self._noise
                tf = transform("map", base_link(name), body.x + nx, body.y + ny, body.theta + nt,
                               measured_ns)  # fmt: skip
                self._tf.write(TFMessage([tf]))  # type: ignore[arg-type]  # see TFMessage


def start_spots(
    spots: Sequence[tuple[float, float]], near: tuple[float, float], count: int, apart: float = 0.75
) -> list[tuple[float, float]]:
    """`count` of `spots`, nearest `near` first, each at least `apart` from those before."""
    chosen: list[tuple[float, float]] = []
    for x, y in sorted(spots, key=lambda s: (math.hypot(s[0] - near[0], s[1] - near[1]), s)):
        if all(math.hypot(x - cx, y - cy) >= apart for cx, cy in chosen):
            chosen.append((x, y))
            if len(chosen) == count:
                return chosen
    return chosen

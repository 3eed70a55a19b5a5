"""End to end on loopback: virtual PolyBots (`spice robots serve`, processes of their own)
driven by `spice run --fleet ros2`, watched by a plain CycloneDDS reader that is none of
SPICE's code; one robot is killed mid-run."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from spice.events import (
    AgentLost,
    CarrierJoined,
    Event,
    FaultInjected,
    Pose,
    ProcessingStarted,
    TaskAborted,
    TaskAssigned,
)
from spice.log import LogReader
from spice.runtime.replan import replan_log
from spice.runtime.replay import replay

_S = 1_000_000_000
_ROBOTS = ("polybot01", "polybot02", "polybot03")
_LOOPBACK = (
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name='lo'/></Interfaces>"
    "</General></Domain></CycloneDDS>"
)


# ROS 2's geometry_msgs/Twist as any DDS program would declare it.
@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


class _Watcher:
    """Takes every command sent to the robots, in a thread of its own."""

    def __init__(self, domain: int) -> None:
        self._domain = Domain(domain, _LOOPBACK)
        participant = DomainParticipant(domain)
        qos = Qos(Policy.Reliability.Reliable(max_blocking_time=0), Policy.History.KeepLast(10))
        self.readers = {
            r: DataReader(participant, Topic(participant, f"rt/{r}/cmd_vel", Twist), qos=qos)
            for r in _ROBOTS
        }
        self.seen: dict[str, list[tuple[float, float]]] = {r: [] for r in _ROBOTS}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._take, daemon=True)
        self._thread.start()

    def _take(self) -> None:
        while not self._stop.wait(0.02):
            for robot, reader in self.readers.items():
                for sample in reader.take(64):
                    if isinstance(sample, Twist):  # not the writer's leaving
                        self.seen[robot].append((sample.linear.x, sample.angular.z))

    def stop(self) -> None:
        time.sleep(0.3)
        self._stop.set()
        self._thread.join()


def _spice(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "spice", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip


def _serve(domain: int, only: str) -> subprocess.Popen[str]:
    proc = _spice("robots", "serve", "--carriers", "3", "--only", only, "--domain", str(domain),
                  "--interface", "lo")  # fmt: skip
    assert proc.stdout is not None
    line = proc.stdout.readline()  # once it prints, its robots are on the wire
    assert line.startswith("serving"), (line, proc.stderr.read() if proc.stderr else "")
    return proc


def test_a_live_run_drives_virtual_polybots_loses_one_and_replays(
    domain: int, tmp_path: Path
) -> None:
    out = tmp_path / "live.mcap"
    pair, third = _serve(domain, "polybot01,polybot02"), _serve(domain, "polybot03")
    watcher = _Watcher(domain)
    try:
        run = _spice("run", "--fleet", "ros2", "--carriers", "3", "--strategy", "stap",
                     "--duration", "32", "--domain", str(domain), "--interface", "lo",
                     "-o", str(out))  # fmt: skip
        time.sleep(8.0)
        third.kill()  # polybot03 is gone: no goodbye, its poses just stop
        stdout, stderr = run.communicate(timeout=120)
        assert run.returncode == 0, stderr
        assert "3 robots" in stdout and "commands sent" in stdout
    finally:
        watcher.stop()
        for proc in (pair, third):
            proc.kill()
            proc.wait()

    with LogReader(out) as log:
        events = list(log.events())
        assert log.run_metadata().run_origin(out) == "live"
    joined = {e.carrier for e in events if isinstance(e, CarrierJoined)}
    assert joined == set(_ROBOTS)
    poses = [e for e in events if isinstance(e, Pose)]
    assert all(e.source == "robots" for e in poses)
    assert sum(e.carrier == "polybot01" for e in poses) > 250  # a pose a period, 32 s
    assert any(isinstance(e, ProcessingStarted) for e in events)  # robots reached stations
    # The lost robot: disconnected once its poses stopped, lost on the heartbeat timeout,
    # its task written off (and kept for the next free carrier: tests/swarm).
    gone = [e for e in events if isinstance(e, FaultInjected) and e.target == "polybot03"]
    last = max(e.t_ns for e in poses if e.carrier == "polybot03")
    # (Run time starts when the run process is up, so the kill's time in it varies.)
    assert [e.kind for e in gone] == ["disconnect"]
    assert 2 * _S < gone[0].t_ns - last <= 2 * _S + 200_000_000
    assert any(isinstance(e, AgentLost) and e.agent == "polybot03" for e in events)
    if any(isinstance(e, TaskAssigned) and e.carrier == "polybot03" for e in events):
        assert any(isinstance(e, TaskAborted) and e.carrier == "polybot03" for e in events)

    result = replay(out)
    assert result.live and result.complete and result.events == len(events)

    # The same robots' start and losses, with another planner, in the simulator.
    other = tmp_path / "fpsp-sq.mcap"
    replan_log(out, other, swap={"strategy": "fpsp-sq"})
    with LogReader(other) as log:
        counter = list(log.events())
        assert log.run_metadata().run_origin(other) == "sim"

    def joins(evs: list[Event]) -> list[tuple[int, str, float, float]]:
        return [(e.t_ns, e.carrier, e.x, e.y) for e in evs if isinstance(e, CarrierJoined)]

    assert joins(counter) == joins(events)
    assert [(e.t_ns, e.target, e.kind) for e in counter if isinstance(e, FaultInjected)] == [
        (e.t_ns, e.target, e.kind) for e in gone
    ]
    assert any(isinstance(e, Pose) and e.source == "sim" for e in counter)
    assert replay(other).complete

    # The commands as any DDS reader sees them: moving ones, and zero at the end for all.
    assert any(v > 0.05 for v, _ in watcher.seen["polybot01"])
    for robot in _ROBOTS:
        assert watcher.seen[robot] and watcher.seen[robot][-1] == (0.0, 0.0), robot


def test_ctrl_c_ends_a_live_run_whole_and_stops_the_robot(domain: int, tmp_path: Path) -> None:
    import signal

    from spice.events import RunEnded

    out = tmp_path / "stopped.mcap"
    robot = _spice("robots", "serve", "--carriers", "1", "--domain", str(domain),
                   "--interface", "lo")  # fmt: skip
    assert robot.stdout is not None and robot.stdout.readline().startswith("serving")
    watcher = _Watcher(domain)
    try:
        run = _spice("run", "--fleet", "ros2", "--carriers", "1", "--duration", "120",
                     "--domain", str(domain), "--interface", "lo", "-o", str(out))  # fmt: skip
        # Interrupted once the robot is being driven (its first moving command).
        deadline = time.monotonic() + 60.0
        while not any(v or w for v, w in watcher.seen["polybot01"]):
            assert time.monotonic() < deadline and run.poll() is None
            time.sleep(0.1)
        time.sleep(1.0)
        started = time.monotonic()
        run.send_signal(signal.SIGINT)
        _, stderr = run.communicate(timeout=30)
        assert run.returncode == 0, stderr
        assert time.monotonic() - started < 5.0  # at the end of a period, not of the run
    finally:
        watcher.stop()
        robot.kill()
        robot.wait()
    with LogReader(out) as log:
        ended = [e for e in log.events() if isinstance(e, RunEnded)]
        assert log.report.clean
    assert [(e.reason, e.detail) for e in ended] == [("interrupted", "SIGINT")]
    assert replay(out).complete
    assert watcher.seen["polybot01"][-1] == (0.0, 0.0)

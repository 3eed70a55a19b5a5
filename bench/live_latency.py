"""Pose-to-command latency and the control loop's period jitter of a live run.

    .venv/bin/python bench/live_latency.py [--robots 5 20] [--duration 30] [--domain 150]

For each fleet size, `spice robots serve --carriers N` runs in a process of its own
(virtual PolyBots on loopback DDS, 10 Hz poses each) and `spice run --fleet ros2`'s
code drives them for `--duration` s of STAP here (`spice.runtime.robots.run_robots`,
the 20 ms control period of a live run). Printed: from a pose's arrival (the DDS
listener's time) to the first command sent after it, median and p99; the control
periods' wall-time length, median, p99 and worst against the nominal period.
"""

from __future__ import annotations

import argparse
import itertools
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from spice.kernel.config import RunConfig
from spice.robots.bridge import RobotBridge
from spice.runtime.assemble import scenario_of
from spice.runtime.robots import run_robots

_PERIOD_MS = 20


def _quantile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def measure(robots: int, duration: float, domain: int) -> dict[str, float]:
    """One fleet's figures, in milliseconds."""
    serve = subprocess.Popen(
        [sys.executable, "-m", "spice", "robots", "serve", "--carriers", str(robots),
         "--domain", str(domain), "--interface", "lo"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert serve.stdout is not None and serve.stdout.readline().startswith("serving")
    try:
        config = RunConfig(strategy="stap", carriers=robots, duration_s=duration,
                           period_ms=_PERIOD_MS, fleet="ros2", redo_lost=True)  # fmt: skip
        ids = scenario_of(config).carriers.ids
        bridge = RobotBridge({c: c for c in ids}, domain, interface="lo")
        with tempfile.TemporaryDirectory() as tmp:
            run_robots(config, Path(tmp) / "live.mcap", bridge)
    finally:
        serve.terminate()
        serve.wait()
    latency = [1e3 * s for s in bridge.latencies]
    beats = list(bridge.beats)
    periods = [1e3 * (b - a) for a, b in itertools.pairwise(beats)]
    return {
        "commands": float(len(latency)),
        "latency_median": statistics.median(latency),
        "latency_p99": _quantile(latency, 0.99),
        "period_median": statistics.median(periods),
        "period_p99": _quantile(periods, 0.99),
        "period_max": max(periods),
    }


def main() -> None:
    """Measure each fleet size and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[5, 20])
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--domain", type=int, default=150)
    args = parser.parse_args()
    print(f"# {platform.machine()}, python {platform.python_version()}, STAP, "
          f"{args.duration:g} s per fleet, control period {_PERIOD_MS} ms, "
          "loopback DDS")  # fmt: skip
    print(f"{'robots':>6} {'commands':>9} {'latency median':>15} {'p99':>8} "
          f"{'period median':>14} {'p99':>8} {'worst':>8}")  # fmt: skip
    for i, n in enumerate(args.robots):
        f = measure(n, args.duration, args.domain + i)
        print(f"{n:6d} {f['commands']:9.0f} {f['latency_median']:12.2f} ms "
              f"{f['latency_p99']:5.2f} ms {f['period_median']:11.2f} ms "
              f"{f['period_p99']:5.2f} ms {f['period_max']:5.2f} ms")  # fmt: skip


if __name__ == "__main__":
    main()

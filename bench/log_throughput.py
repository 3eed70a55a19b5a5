"""Write and read throughput of the event log, next to the plain `mcap` library path.

    .venv/bin/python bench/log_throughput.py [--events N] [--repeat R]

Prints events/s for writing and for reading with decoding, and bytes per
event, for SPICE's log and for the plain path a user would write with the
`mcap` library (`Writer.add_message` with `json.dumps`, and
`make_reader(...).iter_messages()` with `json.loads`), measured in the same
run on the same events. The best of R repeats is reported (the machine is
shared; the best run is the least disturbed).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import Writer

from spice.events import Pose, schema_bytes
from spice.log import LogReader, LogWriter


def make_poses(n: int) -> list[Pose]:
    """N poses of five carriers at 10 Hz each, like a simulated run."""
    return [
        Pose(
            t_ns=(i // 5) * 100_000_000,
            source="sim",
            carrier=f"polybot{i % 5 + 3:02d}",
            x=1.0 + (i % 7919) * 0.001,
            y=5.0 - (i % 6007) * 0.0005,
            theta=(i % 628) * 0.01 - 3.14,
        )
        for i in range(n)
    ]


def spice_write(path: Path, poses: list[Pose]) -> None:
    with LogWriter(path, overwrite=True, flush_wall_s=None) as log:
        write = log.write
        for pose in poses:
            write(pose)


def spice_read(path: Path, use_message_index: bool = True) -> int:
    with LogReader(path) as log:
        log.use_message_index = use_message_index
        return sum(1 for _ in log.events())


def plain_write(path: Path, poses: list[Pose]) -> None:
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        schema = writer.register_schema(Pose.schema_name, "jsonschema", schema_bytes(Pose))
        channel = writer.register_channel(Pose.topic, "json", schema)
        for p in poses:
            data = {"t_ns": p.t_ns, "source": p.source, "carrier": p.carrier}
            data.update(x=p.x, y=p.y, theta=p.theta)
            writer.add_message(channel, p.t_ns, json.dumps(data).encode(), p.t_ns)
        writer.finish()


def plain_read(path: Path) -> int:
    with path.open("rb") as f:
        return sum(1 for _ in (json.loads(m.data) for _, _, m in make_reader(f).iter_messages()))


def plain_read_raw(path: Path) -> int:
    with path.open("rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


def best(repeat: int, fn: Callable[[], object]) -> float:
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    n = args.events
    poses = make_poses(n)
    print(f"log throughput, {n:,} pose events, best of {args.repeat}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        ours, theirs = Path(tmp) / "spice.mcap", Path(tmp) / "plain.mcap"
        rows = [
            ("spice  write", best(args.repeat, lambda: spice_write(ours, poses))),
            ("plain  write", best(args.repeat, lambda: plain_write(theirs, poses))),
            ("spice  read+decode", best(args.repeat, lambda: spice_read(ours))),
            ("spice  same, no index", best(args.repeat, lambda: spice_read(ours, False))),
            ("plain  read+decode", best(args.repeat, lambda: plain_read(theirs))),
            ("plain  read, no decode", best(args.repeat, lambda: plain_read_raw(theirs))),
        ]
        assert spice_read(ours) == plain_read(theirs) == n
        sizes = {"spice": ours.stat().st_size, "plain": theirs.stat().st_size}
    for name, seconds in rows:
        print(f"{name:<24} {n / seconds:>12,.0f} events/s  ({seconds:.2f} s)")
    for name, size in sizes.items():
        print(f"{name:<6} file {size / n:>24.1f} bytes/event  ({size / 2**20:.1f} MiB)")
    write_ratio = rows[1][1] / rows[0][1]
    read_ratio = rows[4][1] / rows[2][1]
    print(f"speed-up over the plain path: write x{write_ratio:.1f}, read+decode x{read_ratio:.1f}")


if __name__ == "__main__":
    main()

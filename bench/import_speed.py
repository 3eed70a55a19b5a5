"""Import speed: `spice import` of a 10-minute six-robot bag next to rosbags alone.

The bag is the scripted lab run of `tests/ros2/bags.py` (not SPICE's simulator): six
carriers with tf at 10 Hz each, every agent's state transitions, task data, plans and the
prioritized costmap at 1 Hz, four queue costmaps at 0.5 Hz, system performance at 1 Hz.
In the same run, the baseline reads every message of the same bag with rosbags and
deserializes it with the type store (`rosbags.rosbag2.Reader` + `Typestore.deserialize_cdr`);
the import reads, maps and writes the run log. Both are best of `--repeat`, in messages per
second of the bag. Target (issue 8): the import at 80 % or more of rosbags' own rate.

    .venv/bin/python bench/import_speed.py [--storage sqlite3|mcap] [--repeat 3]
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from pathlib import Path

# The bag writer is test code (`tests/ros2/bags.py`), not in the package, and Python puts
# bench/ on the path of `python bench/import_speed.py`, not the repository root.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rosbags.rosbag2 import Reader

from spice.ros2.importer import import_bag
from spice.ros2.types import typestore
from tests.ros2.bags import write_bag

DURATION_S = 600.0
TARGET = 0.8


def rosbags_alone(bag: Path) -> float:
    """Seconds to read and deserialize every message of `bag` with rosbags."""
    store = typestore()
    started = time.perf_counter()
    with Reader(bag) as reader:
        for connection, _, data in reader.messages():
            store.deserialize_cdr(data, connection.msgtype)
    return time.perf_counter() - started


def spice_import(bag: Path, out: Path) -> float:
    """Seconds of `import_bag(bag, out)`, the log written."""
    started = time.perf_counter()
    import_bag(bag, out, overwrite=True)
    return time.perf_counter() - started


def main() -> None:
    """Write the bag, time both paths, print messages per second and the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        bag = write_bag(Path(tmp) / "bag", storage=args.storage, duration_s=DURATION_S, seed=1)
        count = sum(bag.counts.values())
        tf = bag.counts["/tf"]
        print(
            f"bag        {args.storage}, {DURATION_S:.0f} s, 6 carriers: {count} messages "
            f"({tf} on /tf), written in {time.perf_counter() - started:.1f} s"
        )
        alone = min(rosbags_alone(bag.path) for _ in range(args.repeat))
        out = Path(tmp) / "run.mcap"
        imported = min(spice_import(bag.path, out) for _ in range(args.repeat))
        ratio = alone / imported
        print(f"rosbags    {count / alone:10,.0f} msg/s  (read + deserialize every message)")
        print(f"import     {count / imported:10,.0f} msg/s  (read, map, write the run log)")
        verdict = "ok" if ratio >= TARGET else "BELOW TARGET"
        print(f"ratio      {ratio:10.2f}        (target >= {TARGET:.2f}: {verdict})")
        print(f"machine    {platform.machine()}, Python {platform.python_version()}")


if __name__ == "__main__":
    main()

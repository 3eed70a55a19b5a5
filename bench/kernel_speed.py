"""Run speed of this checkout against another (the commit before a refactor), side by side.

    git worktree add /tmp/base cd44963   # the commit before the kernel redesign
    .venv/bin/python bench/kernel_speed.py --base /tmp/base [--rounds 7]

Each round simulates every configuration once with each checkout, in a fresh
interpreter each, alternating which goes first, so a slow spell of this
shared machine hits both sides. Printed: the best and the median of each,
and their ratio (this checkout's time over the base's; below 1 is faster).
The interpreters run with `-S` and the venv's site-packages on the path, so
each imports its own checkout's `spice`, not the one installed in the venv.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

_CONFIGS = [
    {"strategy": "stap", "carriers": 5, "duration_s": 600.0, "seed": 1},
    {"strategy": "fpsp-dq", "carriers": 5, "duration_s": 600.0, "seed": 1},
]

# What is timed: `simulate` from its config to the log closed, after one warm-up run.
_PROGRAM = """
import json, sys, time
try:
    from spice.kernel.config import RunConfig
except ImportError:
    from spice.runtime.config import RunConfig
from spice.runtime.simulation import simulate
config = RunConfig(**json.loads(sys.argv[1]))
simulate(RunConfig(carriers=2, duration_s=10.0), sys.argv[2] + ".warm", overwrite=True)
started = time.perf_counter()
result = simulate(config, sys.argv[2], overwrite=True)
print(json.dumps({"wall_s": time.perf_counter() - started, "events": result.events}))
"""


def _time(root: Path, config: dict[str, object], out: Path) -> tuple[float, int]:
    site = sysconfig.get_paths()["purelib"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), site]), SPICE_CACHE_DIR="")
    done = subprocess.run(
        [sys.executable, "-S", "-c", _PROGRAM, json.dumps(config), str(out)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    found = json.loads(done.stdout.splitlines()[-1])
    return float(found["wall_s"]), int(found["events"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", type=Path, required=True, help="the other checkout")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    here = Path(__file__).resolve().parents[1]
    sides = {"base": args.base.resolve(), "this": here}
    times: dict[tuple[str, str], list[float]] = {}
    events: dict[tuple[str, str], int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for round_ in range(args.rounds):
            for config in _CONFIGS:
                label = f"{config['strategy']} x{config['carriers']}"
                order = list(sides) if round_ % 2 == 0 else list(sides)[::-1]
                for side in order:
                    wall, count = _time(sides[side], config, Path(tmp) / f"{side}.mcap")
                    times.setdefault((label, side), []).append(wall)
                    events[label, side] = count
    print(f"{'run':<14} {'side':<5} {'events':>7} {'best s':>7} {'median s':>8}")
    for config in _CONFIGS:
        label = f"{config['strategy']} x{config['carriers']}"
        for side in sides:
            t = times[label, side]
            print(
                f"{label:<14} {side:<5} {events[label, side]:>7} {min(t):>7.3f} "
                f"{statistics.median(t):>8.3f}"
            )
        best = min(times[label, "this"]) / min(times[label, "base"])
        median = statistics.median(times[label, "this"]) / statistics.median(times[label, "base"])
        print(f"{label:<14} this/base: best {best:.3f}, median {median:.3f}")


if __name__ == "__main__":
    main()

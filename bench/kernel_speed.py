"""Run speed of this checkout against another (the commit before a refactor), side by side.

    git worktree add /tmp/base cd44963   # the commit before the kernel redesign
    .venv/bin/python bench/kernel_speed.py --base /tmp/base [--rounds 7]

Each round simulates every configuration once with each checkout, in a fresh
interpreter each, alternating which goes first, so a slow spell of this
shared machine hits both sides. Printed: the best and the median of each,
and their ratio (this checkout's time over the base's; below 1 is faster).
The interpreters run with `-S` and the venv's site-packages on the path, so
each imports its own checkout's `spice`, not the one installed in the venv.

`--instructions` counts instead of timing: each side runs once under
`valgrind --tool=callgrind` with the run and once without it (imports, the
scenario and a 10 s warm-up run alone), and the difference is the run's
instruction count, the same on a busy machine as on a quiet one (the runs are
shortened to `--duration`, default 120 s, since valgrind is ~50x slower).
"""

from __future__ import annotations

import argparse
import json
import os
import re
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
if len(sys.argv) > 3:  # the baseline of an instruction count: everything but the run
    raise SystemExit(0)
started = time.perf_counter()
result = simulate(config, sys.argv[2], overwrite=True)
print(json.dumps({"wall_s": time.perf_counter() - started, "events": result.events}))
"""


def _env(root: Path) -> dict[str, str]:
    site = sysconfig.get_paths()["purelib"]
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), site]), SPICE_CACHE_DIR="")


def _instructions(root: Path, config: dict[str, object], out: Path, bare: bool) -> int:
    """Instructions valgrind counts for the program (without the run itself if `bare`)."""
    command = [sys.executable, "-S", "-c", _PROGRAM, json.dumps(config), str(out)]
    done = subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}.cg", *command,
         *(["bare"] if bare else [])],
        env=_env(root), capture_output=True, text=True, check=True,
    )  # fmt: skip
    found = re.search(r"Collected : (\d+)", done.stderr)
    assert found, done.stderr[-2000:]
    return int(found.group(1))


def _time(root: Path, config: dict[str, object], out: Path) -> tuple[float, int]:
    done = subprocess.run(
        [sys.executable, "-S", "-c", _PROGRAM, json.dumps(config), str(out)],
        env=_env(root),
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
    parser.add_argument("--instructions", action="store_true", help="count, under callgrind")
    parser.add_argument("--duration", type=float, default=120.0, help="with --instructions")
    args = parser.parse_args()
    here = Path(__file__).resolve().parents[1]
    sides = {"base": args.base.resolve(), "this": here}
    if args.instructions:
        _count(sides, args.duration)
        return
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


def _count(sides: dict[str, Path], duration_s: float) -> None:
    print(f"{'run':<14} {'side':<5} {'instructions':>15}")
    with tempfile.TemporaryDirectory() as tmp:
        for config in _CONFIGS:
            config = {**config, "duration_s": duration_s}
            label = f"{config['strategy']} x{config['carriers']}"
            counts = {}
            for side, root in sides.items():
                out = Path(tmp) / f"{side}.mcap"
                full = _instructions(root, config, out, bare=False)
                counts[side] = full - _instructions(root, config, out, bare=True)
                print(f"{label:<14} {side:<5} {counts[side]:>15,}", flush=True)
            print(f"{label:<14} this/base: {counts['this'] / counts['base']:.4f}", flush=True)


if __name__ == "__main__":
    main()

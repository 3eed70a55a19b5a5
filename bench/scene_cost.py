"""What the viewer channels cost: log size and run time with and without `/scene/...`.

    .venv/bin/python bench/scene_cost.py [--rounds 3] [--carriers 5] [--duration 600]
        [--seed 1] [--against WORKTREE]

Each round runs every strategy twice in one fresh process, with the viewer channels
and with `scene=False` (the real `simulate` path, the log written to a temporary
folder), alternating which goes first; the best wall time of the rounds and the log
sizes are printed with their ratios, then the median of the rounds' paired ratios
(the steadier figure on a shared machine), and what the painter's calls take inside
the run with the channels, over the rest of that run: the steadiest figure, a share
of one run's time, which the machine's speed changing between runs does not move.
It leaves out the compression of the viewer's chunks, done on another thread. Issue
16's budget: at most +30% log size and +15% run time.

`--against WORKTREE` also runs each strategy with another checkout's code (the commit
before the viewer channels, say) in a second process, round by round in turn, and prints
the new runs' ratio to those: what a user of the old code pays.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

_OLD = """
import json, sys, tempfile, time
from pathlib import Path
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate
strategies, carriers, duration, seed, first = json.loads(sys.argv[1])
out = {}
with tempfile.TemporaryDirectory() as tmp:
    for name in strategies:
        simulate(RunConfig(strategy=name, carriers=2, duration_s=10.0), Path(tmp) / "w.mcap",
                 overwrite=True)
    for name in strategies:
        config = RunConfig(strategy=name, carriers=carriers, duration_s=duration, seed=seed)
        path = Path(tmp) / f"{name}.mcap"
        started = time.perf_counter()
        simulate(config, path)
        out[f"{name}/old"] = [time.perf_counter() - started, path.stat().st_size]
print(json.dumps(out))
"""

_ROUND = """
import json, sys, tempfile, time
from pathlib import Path
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate
from spice.scene import ScenePainter
strategies, carriers, duration, seed, first = json.loads(sys.argv[1])
out = {}
inside = [0.0]
def timed(method):
    def call(*args):
        started = time.perf_counter()
        try:
            return method(*args)
        finally:
            inside[0] += time.perf_counter() - started
    return call
# The painter's calls with the writes they make (a run in virtual time calls them about
# forty times): what the channels cost the run's own thread, measured within the run.
ScenePainter.observe_all = timed(ScenePainter.observe_all)
ScenePainter.finish = timed(ScenePainter.finish)
with tempfile.TemporaryDirectory() as tmp:
    for name in strategies:  # imports, and the compiled kernels loaded
        simulate(RunConfig(strategy=name, carriers=2, duration_s=10.0), Path(tmp) / "w.mcap",
                 overwrite=True)
    for name in strategies:
        config = RunConfig(strategy=name, carriers=carriers, duration_s=duration, seed=seed)
        for scene in ((True, False) if first else (False, True)):
            path = Path(tmp) / f"{name}-{scene}.mcap"
            inside[0] = 0.0
            started = time.perf_counter()
            simulate(config, path, scene=scene)
            wall = time.perf_counter() - started
            out[f"{name}/{scene}"] = [wall, path.stat().st_size]
            if scene:
                out[f"{name}/inside"] = [inside[0] / (wall - inside[0]), 0]
print(json.dumps(out))
"""

STRATEGIES = ["stap", "fpsp-sq", "fpsp-dq"]


def main() -> None:
    """Run the rounds and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--carriers", type=int, default=5)
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--against", type=Path, metavar="WORKTREE", help="old code to compare")
    args = parser.parse_args()
    best: dict[str, list[float]] = {}
    walls: dict[str, list[float]] = {}
    for r in range(args.rounds):
        spec = json.dumps([STRATEGIES, args.carriers, args.duration, args.seed, r % 2 == 0])
        runs = [(_ROUND, None)] + ([(_OLD, args.against)] if args.against else [])
        for code, root in runs if r % 2 == 0 else runs[::-1]:
            env = dict(os.environ, PYTHONPATH=str(root.resolve())) if root else None
            done = subprocess.run(
                [sys.executable, "-c", code, spec], check=True, capture_output=True, text=True,
                env=env, cwd=root,  # `-c` puts the working folder first on the path
            )  # fmt: skip
            for key, (wall, size) in json.loads(done.stdout).items():
                walls.setdefault(key, []).append(wall)
                was = best.get(key)
                best[key] = [min(wall, was[0]) if was else wall, size]
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    print(f"# {platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"{args.carriers} carriers x {args.duration:g} s, seed {args.seed}, "
          f"best of {args.rounds}")  # fmt: skip
    print(f"{'strategy':10} {'wall s':>8} {'no scene':>9} {'ratio':>6}   "
          f"{'log MiB':>8} {'no scene':>9} {'ratio':>6}")  # fmt: skip
    for name in STRATEGIES:
        (wall, size), (bare_wall, bare_size) = best[f"{name}/True"], best[f"{name}/False"]
        print(
            f"{name:10} {wall:8.2f} {bare_wall:9.2f} {wall / bare_wall:6.3f}   "
            f"{size / 2**20:8.2f} {bare_size / 2**20:9.2f} {size / bare_size:6.3f}"
        )
    # Each round's pair ran one after the other in one process: their ratio cancels what
    # the machine's load did over minutes, which the best of each alone does not.
    print("paired: each round's run with the channels / its run without, median [min, max]")
    for name in STRATEGIES:
        ratios = sorted(
            a / b for a, b in zip(walls[f"{name}/True"], walls[f"{name}/False"], strict=True)
        )
        print(f"{name:10} {statistics.median(ratios):6.3f} [{ratios[0]:.3f}, {ratios[-1]:.3f}]")
    print("inside the run: the painter's time with its writes / the rest of the run, "
          "median [min, max]")  # fmt: skip
    for name in STRATEGIES:
        shares = sorted(walls[f"{name}/inside"])
        print(f"{name:10} {statistics.median(shares):6.3f} [{shares[0]:.3f}, {shares[-1]:.3f}]")
    if args.against:
        print(f"against {args.against}: the run with viewer channels / the old code's run")
        for name in STRATEGIES:
            (wall, size), (old_wall, old_size) = best[f"{name}/True"], best[f"{name}/old"]
            print(f"{name:10} wall {wall:6.2f} / {old_wall:6.2f} = {wall / old_wall:6.3f}   "
                  f"log {size / 2**20:6.2f} / {old_size / 2**20:6.2f} MiB = "
                  f"{size / old_size:6.3f}")  # fmt: skip


if __name__ == "__main__":
    main()

"""FPSP against STAP: 5-carrier 10-minute runs of every strategy, side by side.

    .venv/bin/python bench/strategy_speed.py [--rounds 5] [--carriers 5] [--duration 600]
        [--seed 1] [--profile ideal|lab] [--against WORKTREE]

Each round runs every strategy once (the real `simulate` path, the MCAP log
written to a temporary folder), rotating which goes first, in a fresh process
after a short warm-up run of each (which imports the code and loads the
compiled kernels, timed and printed apart); the best of the rounds and each
strategy's ratio to STAP are printed. Issue 21's target: fpsp-sq and fpsp-dq
at most 1.5x STAP.

`--against WORKTREE` runs the same rounds with another checkout's code (for
instance the commit before a speed-up) in a second process, round by round
in turn with this one, and prints both, so a speed-up is a ratio measured
in one run of a shared, noisy machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

_ROUND = """
import json, sys, tempfile, time
from pathlib import Path
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate
strategies, carriers, duration, seed, profile, first = json.loads(sys.argv[1])
with tempfile.TemporaryDirectory() as tmp:
    warm = {}
    for name in strategies:  # imports, and the compiled kernels loaded (or compiled)
        started = time.perf_counter()
        simulate(RunConfig(strategy=name, carriers=2, duration_s=10.0), Path(tmp) / "warm.mcap",
                 overwrite=True)
        warm[name] = time.perf_counter() - started
    walls = {}
    for name in strategies[first:] + strategies[:first]:
        config = RunConfig(
            strategy=name, carriers=carriers, duration_s=duration, seed=seed, profile=profile
        )
        started = time.perf_counter()
        simulate(config, Path(tmp) / "run.mcap", overwrite=True)
        walls[name] = time.perf_counter() - started
print(json.dumps([walls, warm]))
"""

STRATEGIES = ["stap", "fpsp-sq", "fpsp-dq"]


def one_round(
    root: Path, args: argparse.Namespace, first: int
) -> tuple[dict[str, float], dict[str, float]]:
    """Wall seconds of each strategy's run with the code of checkout `root`, and of each
    one's first (10 s, 2 carriers) run in the fresh process, which loads its code."""
    env = dict(os.environ, PYTHONPATH=str(root))
    spec = json.dumps([STRATEGIES, args.carriers, args.duration, args.seed, args.profile, first])
    done = subprocess.run(
        [sys.executable, "-c", _ROUND, spec],
        env=env,
        cwd=root,
        check=True,
        capture_output=True,
        text=True,
    )
    walls, warm = json.loads(done.stdout.strip().splitlines()[-1])
    return walls, warm


def main() -> None:
    """Run the rounds and print the best wall time of each strategy and its ratio to STAP."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--carriers", type=int, default=5)
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--profile", default="ideal", help="the run profile (ideal or lab)")
    parser.add_argument("--against", type=Path, help="another checkout to time in turn")
    args = parser.parse_args()
    roots = {"this": Path(__file__).resolve().parents[1]}
    if args.against:
        roots["against"] = args.against.resolve()
    best: dict[str, dict[str, float]] = {label: {} for label in roots}
    first_runs: dict[str, dict[str, float]] = {label: {} for label in roots}
    for round_ in range(args.rounds):
        for label, root in roots.items():
            walls, warm = one_round(root, args, round_ % len(STRATEGIES))
            for name, wall in walls.items():
                best[label][name] = min(best[label].get(name, wall), wall)
            for name, wall in warm.items():
                first_runs[label][name] = min(first_runs[label].get(name, wall), wall)
    print(
        f"{args.carriers} carriers, {args.duration:.0f} s, seed {args.seed}, "
        f"{args.profile} profile, best of "
        f"{args.rounds}; {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    header = f"{'strategy':<9}" + "".join(f" {label + ' s':>10} {'x stap':>7}" for label in roots)
    if args.against:
        header += f" {'speed-up':>9}"
    print(header)
    for name in STRATEGIES:
        line = f"{name:<9}"
        for label in roots:
            wall = best[label][name]
            line += f" {wall:>10.2f} {wall / best[label]['stap']:>7.2f}"
        if args.against:
            line += f" {best['against'][name] / best['this'][name]:>8.2f}x"
        print(line)
    for label in roots:
        warm = ", ".join(f"{name} {wall:.2f} s" for name, wall in first_runs[label].items())
        print(f"first 10-s run in a fresh process ({label}, loads the code): {warm}")


if __name__ == "__main__":
    main()

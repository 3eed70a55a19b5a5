"""Simulation speed: run seconds per wall second on the lab, STAP, logging on.

    .venv/bin/python bench/sim_speed.py [--strategies stap fpsp-sq] [--carriers 5 20 50]
        [--duration 600] [--repeat 1]

Each run is the real `spice run` path (all components, the MCAP log written
to a temporary folder). Prints the wall time, the run time simulated (the
protocol's duration plus the time to switch every carrier on), the speed-up
over real time and the events per wall second. Targets: a 10-minute
5-carrier run in under 2 s (300x), 50 carriers at 20x or better.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
from pathlib import Path

from spice.analysis import metrics_of_log
from spice.kernel.config import RunConfig
from spice.kernel.strategies import strategy_names
from spice.runtime.simulation import simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strategies", nargs="+", default=list(strategy_names()))
    parser.add_argument("--carriers", type=int, nargs="+", default=[5, 20, 50])
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--repeat", type=int, default=1, help="best of N runs per size")
    args = parser.parse_args()
    print(f"simulation speed, lab, {args.duration:.0f} s after the last carrier joined")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    print(
        f"{'strategy':>9} {'carriers':>8} {'wall s':>8} {'run s':>8} {'x real':>8} "
        f"{'events/s':>10} {'tasks':>6}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for strategy, n in ((s, n) for s in args.strategies for n in args.carriers):
            best = None
            for r in range(args.repeat):
                path = Path(tmp) / f"{strategy}-{n}-{r}.mcap"
                config = RunConfig(strategy=strategy, carriers=n, duration_s=args.duration)
                result = simulate(config, path)
                if best is None or result.wall_s < best[0].wall_s:
                    best = (result, path)
            assert best is not None
            result, path = best
            run_s = result.end_ns / 1e9
            tasks = metrics_of_log(path, last_s=None).tasks_completed
            print(
                f"{strategy:>9} {n:>8} {result.wall_s:>8.2f} {run_s:>8.1f} "
                f"{run_s / result.wall_s:>8.0f} "
                f"{result.events / result.wall_s:>10,.0f} {tasks:>6}"
            )


if __name__ == "__main__":
    main()

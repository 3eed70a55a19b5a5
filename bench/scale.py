"""Benchmark: how a run's cost grows with the fleet, on generated warehouse floors (issue 18).

    .venv/bin/python bench/scale.py [--carriers 10 30 100 300] [--strategies stap fpsp-sq]
        [--duration 300] [--seed 1] [--plot scale.png]

For each fleet size N a warehouse floor is generated wide enough to hold it
(`spice.floor.generate`: four rows of start poses, so at least N / 4 + 2 m, and at
least the built-in warehouse's 32 m) with a workstation of each type per 33
carriers (at least 3), and each strategy runs N carriers for `--duration` s of
protocol time in a fresh process (`simulate`, the log written with its viewer
channels). Printed per run: wall time, times real time (run time over wall
time: the join phase counts), events per second, peak memory (the process's
maximum resident set), log size and tasks completed. Then per strategy the
log-log slope of wall time over N from 30 carriers up (1: linear, 2: quadratic),
and with `--plot` the same as a figure.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

_RUN = """
import json, resource, sys, time
from pathlib import Path
from spice.analysis.metrics import metrics_of_log
from spice.floor.generate import WarehouseSpec, warehouse, write_floor
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate
strategy, carriers, width, stations, duration, seed, folder = json.loads(sys.argv[1])
floor = warehouse(WarehouseSpec(width_m=width, stations_per_type=stations, carriers=carriers))
scenario = write_floor(floor, Path(folder))
out = Path(folder) / f"{strategy}-{carriers}.mcap"
config = RunConfig(scenario=str(scenario), strategy=strategy, carriers=carriers,
                   duration_s=duration, seed=seed)
started = time.perf_counter()
done = simulate(config, out, overwrite=True)
wall = time.perf_counter() - started
metrics = metrics_of_log(out, last_s=None)
print(json.dumps({
    "wall_s": wall, "events": done.events, "run_s": done.end_ns / 1e9,
    "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "log_mib": out.stat().st_size / 2**20, "tasks": metrics.tasks_completed,
}))
"""


def floor_for(carriers: int) -> tuple[float, int]:
    """(width in m, workstations per type) of the floor a fleet of `carriers` runs on."""
    width = max(32.0, 2.0 * math.ceil((carriers / 4 + 2) / 2))
    return width, max(3, round(carriers / 33))


def main() -> None:
    """Run every fleet size with every strategy and print the table and the slopes."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--carriers", type=int, nargs="+", default=[10, 30, 100, 300])
    parser.add_argument("--strategies", nargs="+", default=["stap", "fpsp-sq"])
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--plot", type=Path, help="write the log-log figure here")
    args = parser.parse_args()
    print(
        f"{'strategy':9} {'carriers':>8} {'floor':>9} {'wall s':>8} {'x real':>7} "
        f"{'events/s':>9} {'peak MiB':>9} {'log MiB':>8} {'tasks':>6}"
    )
    rows: dict[str, list[tuple[int, float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for strategy in args.strategies:
            for n in args.carriers:
                width, stations = floor_for(n)
                job = [strategy, n, width, stations, args.duration, args.seed, tmp]
                done = subprocess.run(
                    [sys.executable, "-c", _RUN, json.dumps(job)],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                r = json.loads(done.stdout.strip().splitlines()[-1])
                rows.setdefault(strategy, []).append((n, r["wall_s"]))
                print(
                    f"{strategy:9} {n:8d} {f'{width:g} m':>9} {r['wall_s']:8.2f} "
                    f"{r['run_s'] / r['wall_s']:7.1f} {r['events'] / r['wall_s']:9.0f} "
                    f"{r['peak_mib']:9.0f} {r['log_mib']:8.2f} {r['tasks']:6d}",
                    flush=True,
                )
    for strategy, points in rows.items():
        fit = [(n, w) for n, w in points if n >= 30]
        if len(fit) >= 2:
            slope = np.polyfit(np.log([n for n, _ in fit]), np.log([w for _, w in fit]), 1)[0]
            growth = "no worse than quadratic" if slope <= 2.0 else "worse than quadratic"
            print(f"{strategy}: wall time ~ carriers^{slope:.2f} from 30 up ({growth})")
    if args.plot:
        _plot(rows, args.plot)


def _plot(rows: dict[str, list[tuple[int, float]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for strategy, points in rows.items():
        ns, walls = zip(*points, strict=True)
        ax.loglog(ns, walls, "o-", label=strategy)
    first = min(n for points in rows.values() for n, _ in points)
    ref = min(w for points in rows.values() for n, w in points if n == first)
    xs = np.array(sorted({n for points in rows.values() for n, _ in points}), dtype=float)
    ax.loglog(xs, ref * xs / first, ":", color="grey", label="linear")
    ax.loglog(xs, ref * (xs / first) ** 2, "--", color="grey", label="quadratic")
    ax.set_xlabel("carriers")
    ax.set_ylabel("wall time (s)")
    ax.set_title("A run's cost against the fleet (warehouse floors)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

"""Campaign speed: the paper protocol end to end, simulation and ingest.

    .venv/bin/python bench/campaign_speed.py [--reps N] [--duration S] [--jobs J]
        [--plan FILE] [--executor local|dask] [--quiet]

Runs `pipelines/paper.toml` (or FILE; optionally with fewer repetitions or
shorter runs) into a temporary folder with `run_campaign`, exactly as `spice
campaign` does, and prints the wall time of each run, the mean per run, each
strategy's share of the runs' time, and the campaign's total (ingest
included); then times `spice report` on it, as a user runs it (`--no-report`
skips that). Issue 21's target: the paper campaign and its report in under
3 minutes on this 2-core machine.

`--executor dask` measures the same campaign through a dask.distributed
`LocalCluster` on loopback (J worker processes of one thread each, no
dashboard), started before the clock and not counted.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from spice.campaign import load_plan, run_campaign

PAPER = Path(__file__).parents[1] / "pipelines" / "paper.toml"


@contextlib.contextmanager
def local_cluster(workers: int) -> Iterator[str]:
    """A LocalCluster of `workers` one-thread processes on 127.0.0.1; its address."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        yield cluster.scheduler_address


def main() -> None:
    """Run the (reduced) paper campaign and print its timings."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", type=Path, default=PAPER, help="the campaign file")
    parser.add_argument("--reps", type=int, help="repetitions (default: the file's, 10)")
    parser.add_argument("--duration", type=float, help="seconds per run (default: 600)")
    parser.add_argument("--jobs", type=int, help="processes or dask workers (default: all cores)")
    parser.add_argument("--executor", choices=("local", "dask"), default="local")
    parser.add_argument("--quiet", action="store_true", help="only the summary lines")
    parser.add_argument("--no-report", action="store_true", help="time the campaign alone")
    args = parser.parse_args()
    plan = load_plan(args.plan, repetitions=args.reps, duration_s=args.duration)
    jobs = args.jobs or os.cpu_count() or 1
    print(
        f"{platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, {args.executor} executor, {jobs} workers: "
        f"{len(plan.runs)} runs of {plan.campaign.duration_s:g} s ({args.plan.name})"
    )
    with contextlib.ExitStack() as stack:
        tmp = stack.enter_context(tempfile.TemporaryDirectory())
        if args.executor == "dask":
            started = time.perf_counter()
            address = stack.enter_context(local_cluster(jobs))
            print(f"LocalCluster at {address} started in {time.perf_counter() - started:.2f} s")
            result = run_campaign(plan, tmp, progress=False, executor="dask", scheduler=address)
        else:
            result = run_campaign(plan, tmp, jobs=jobs, progress=False)
        report_s = None if args.no_report else time_report(Path(tmp))
    walls = result.run_wall_s
    if not args.quiet:
        for run in plan.runs:  # plan order; the workers finish them in any order
            print(f"  {run.file_name:<24} {walls[run.file_name]:7.3f} s")
    busy = sum(walls.values())
    print(
        f"per run: mean {statistics.mean(walls.values()):.3f} s, "
        f"max {max(walls.values()):.3f} s (simulation in its worker)"
    )
    by_strategy: dict[str, float] = {}
    for run in plan.runs:
        name = run.config.strategy
        by_strategy[name] = by_strategy.get(name, 0.0) + walls[run.file_name]
    for name, spent in sorted(by_strategy.items(), key=lambda kv: -kv[1]):
        count = sum(run.config.strategy == name for run in plan.runs)
        print(
            f"  {name:<8} {spent:7.2f} s of runs ({spent / busy:5.1%}), "
            f"{spent / count:.3f} s per run"
        )
    print(
        f"campaign: {result.wall_s:.2f} s wall ({busy:.2f} s of runs over {jobs} workers, "
        f"{result.wall_s / len(plan.runs):.3f} s per run overall, ingest included)"
    )
    if report_s is not None:
        print(f"report: {report_s:.2f} s wall (`spice report`)")
        print(f"campaign and report: {result.wall_s + report_s:.2f} s")


def time_report(campaign: Path) -> float:
    """Wall seconds of `spice report` on a campaign folder, in its own process."""
    started = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "spice", "report", str(campaign), "-o", str(campaign / "report")],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - started


if __name__ == "__main__":
    main()

"""Campaign speed: the paper protocol end to end, simulation and ingest.

    .venv/bin/python bench/campaign_speed.py [--reps N] [--duration S] [--jobs J]

Runs `pipelines/paper.toml` (optionally with fewer repetitions or shorter runs)
into a temporary folder with `run_campaign`, exactly as `spice campaign` does,
and prints the wall time of each run, the mean per run, and the campaign's
total (ingest included). Acceptance: the full campaign (90 x 600 s) in under
10 minutes on a 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
from pathlib import Path

from spice.campaign import load_plan, run_campaign

PAPER = Path(__file__).parents[1] / "pipelines" / "paper.toml"


def main() -> None:
    """Run the (reduced) paper campaign and print its timings."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, help="repetitions (default: the file's, 10)")
    parser.add_argument("--duration", type=float, help="seconds per run (default: 600)")
    parser.add_argument("--jobs", type=int, help="processes (default: all cores)")
    parser.add_argument("--quiet", action="store_true", help="only the summary lines")
    args = parser.parse_args()
    plan = load_plan(PAPER, repetitions=args.reps, duration_s=args.duration)
    jobs = args.jobs or os.cpu_count() or 1
    print(
        f"{platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, jobs={jobs}: {len(plan.runs)} runs of "
        f"{plan.campaign.duration_s:g} s"
    )
    with tempfile.TemporaryDirectory() as tmp:
        result = run_campaign(plan, tmp, jobs=jobs, progress=False)
    walls = result.run_wall_s
    if not args.quiet:
        for run in plan.runs:  # plan order; the pool finishes them in any order
            print(f"  {run.file_name:<24} {walls[run.file_name]:7.3f} s")
    busy = sum(walls.values())
    print(
        f"per run: mean {statistics.mean(walls.values()):.3f} s, "
        f"max {max(walls.values()):.3f} s (simulation in its process)"
    )
    print(
        f"campaign: {result.wall_s:.2f} s wall ({busy:.2f} s of runs over {jobs} processes, "
        f"{result.wall_s / len(plan.runs):.3f} s per run overall, ingest included)"
    )


if __name__ == "__main__":
    main()

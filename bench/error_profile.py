"""Error profile: the report's error tables (5.1 to 5.3) and tasks completed, simulated.

    .venv/bin/python bench/error_profile.py [--strategies fpsp-sq fpsp-dq stap]
        [--carriers 3 4 5] [--seeds 3] [--first-seed 1] [--duration 600] [--jobs 1]
        [--json OUT.json] [--keep DIR] [--from-json OUT.json]

For each strategy and carrier count, runs seeds first-seed .. first-seed + seeds - 1
through the real `spice run` path (logs in a temporary folder), classifies the errors of
the last 600 s as `spice metrics` does (report 5.2.2, `spice.analysis.taxonomy`) and
prints them scaled to 10 runs (the report's tables are totals over 10 repetitions) next
to the report's figures, with the mean tasks completed per run and its range. Rescues
(the operator's lifts) and raw `Contact` events between carriers are printed too: they
are what the categories are made of.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from spice.analysis import metrics_of_reader
from spice.analysis.taxonomy import CATEGORIES, TOPICS, classify_errors
from spice.events import Contact, FaultInjected
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.runtime.simulation import simulate
from spice.scenario import load_scenario

#: Report tables 5.1 to 5.3, totals over 10 runs; None is the report's '-' (not applicable).
REPORT: dict[tuple[str, int], tuple[int | None, ...]] = {
    # straight-line, stuck in ws, deadlock, fatal, small, system error, unable to move
    ("fpsp-sq", 3): (0, 1, 0, 2, None, 1, 1),
    ("fpsp-dq", 3): (9, 7, 2, 2, None, 0, 2),
    ("stap", 3): (None, None, None, 2, 1, 0, None),
    ("fpsp-sq", 4): (0, 0, 2, 4, None, 2, 0),
    ("fpsp-dq", 4): (18, 8, 6, 2, None, 0, 0),
    ("stap", 4): (None, None, None, 2, 0, 0, None),
    ("fpsp-sq", 5): (1, 8, 23, 0, None, 4, 3),
    ("fpsp-dq", 5): (7, 28, 12, 3, None, 1, 2),
    ("stap", 5): (None, None, None, 4, 6, 0, None),
}
_SHORT = ("straight", "stuck ws", "deadlock", "fatal", "small", "sys err", "unable")


def one_run(job: tuple[str, int, int, float, str, bool]) -> dict[str, Any]:
    """Simulate one run and return its error categories, tasks, rescues and contacts."""
    strategy, carriers, seed, duration, folder, keep = job
    path = Path(folder) / f"{strategy}-{carriers}-{seed}.mcap"
    config = RunConfig(strategy=strategy, carriers=carriers, duration_s=duration, seed=seed)
    simulate(config, path, overwrite=True)
    gantries = {}
    for ws in load_scenario(config.scenario).workstations:
        g = ws.geometry()
        gantries[ws.id] = (g.entry, np.asarray(g.footprint))
    with LogReader(path) as log:
        metrics = metrics_of_reader(log, duration)
        start, end = (round(t * 1e9) for t in metrics.window_s)
        errors = classify_errors(log.events(list(TOPICS)), (start, end), gantries)
        rescues = contacts = 0
        for e in log.events(["/faults/injected", "/sim/contact"], start, end + 1):
            if isinstance(e, FaultInjected) and e.kind == "moved_clear":
                rescues += 1
            elif isinstance(e, Contact) and e.b.startswith("polybot"):
                contacts += 1
    if not keep:
        path.unlink()
    return {
        "strategy": strategy,
        "carriers": carriers,
        "seed": seed,
        "tasks": metrics.tasks_completed,
        "errors": errors,
        "rescues": rescues,
        "carrier_contacts": contacts,
    }


def _cell(value: float, report: int | None) -> str:
    ours = f"{value:.0f}" if float(value).is_integer() else f"{value:.1f}"
    theirs = "-" if report is None else str(report)
    return f"{ours}/{theirs}"


def print_table(runs: list[dict[str, Any]], seeds: int) -> None:
    """Per strategy and carrier count: errors per 10 runs (ours/report's), tasks per run."""
    scale = 10.0 / seeds
    print(
        f"{'strategy':>8} {'n':>2} "
        + " ".join(f"{s:>9}" for s in _SHORT)
        + f" {'rescues':>8} {'contacts':>8} {'tasks mean [min-max]':>21}"
    )
    groups: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault((r["strategy"], r["carriers"]), []).append(r)
    for (strategy, n), rs in groups.items():
        report = REPORT.get((strategy, n), (None,) * len(CATEGORIES))
        cells = [
            _cell(scale * sum(r["errors"][c] for r in rs), report[k])
            for k, c in enumerate(CATEGORIES)
        ]
        tasks = [r["tasks"] for r in rs]
        rescues = scale * sum(r["rescues"] for r in rs)
        contacts = scale * sum(r["carrier_contacts"] for r in rs)
        print(
            f"{strategy:>8} {n:>2} "
            + " ".join(f"{c:>9}" for c in cells)
            + f" {rescues:>8.0f} {contacts:>8.0f} "
            + f"{np.mean(tasks):>8.1f} [{min(tasks)}-{max(tasks)}]".rjust(21)
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strategies", nargs="+", default=["fpsp-sq", "fpsp-dq", "stap"])
    parser.add_argument("--carriers", type=int, nargs="+", default=[3, 4, 5])
    parser.add_argument("--seeds", type=int, default=3, help="runs per configuration")
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--json", type=Path, help="also write every run's figures here")
    parser.add_argument("--keep", type=Path, help="keep the logs in this folder")
    parser.add_argument("--from-json", type=Path, help="print the table of a --json file, no runs")
    args = parser.parse_args()
    if args.from_json:
        runs = json.loads(args.from_json.read_text())
        seeds = len({r["seed"] for r in runs})
        print(f"errors per 10 runs as ours/report's, {seeds} seeds, from {args.from_json}")
        print_table(runs, seeds)
        return
    print(
        f"error profile, lab, {args.duration:.0f} s, seeds {args.first_seed}.."
        f"{args.first_seed + args.seeds - 1}; errors per 10 runs as ours/report's "
        "(tables 5.1-5.3), tasks completed per run"
    )
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        folder = str(args.keep or tmp)
        if args.keep:
            args.keep.mkdir(parents=True, exist_ok=True)
        jobs = [
            (s, n, seed, args.duration, folder, args.keep is not None)
            for s in args.strategies
            for n in args.carriers
            for seed in range(args.first_seed, args.first_seed + args.seeds)
        ]
        with ProcessPoolExecutor(args.jobs) as pool:
            runs = list(tqdm(pool.map(one_run, jobs), total=len(jobs), leave=False))
    print_table(runs, args.seeds)
    if args.json:
        args.json.write_text(json.dumps(runs, indent=1))


if __name__ == "__main__":
    main()

"""Ingest speed: 90 ten-minute runs into a new database, then the same folder again.

Targets (issue 6): the first ingest under 30 s, the second (every file unchanged) under 2 s.
Both are timed as the user runs them, `spice ingest` in a child process, Python start-up and
imports included.

The runs are seeds 1..90 with 3, 4 and 5 carriers in turn, simulated once into the folder of
`--runs` and reused by later runs of this script (about a minute to make, in parallel).

    .venv/bin/python bench/ingest_speed.py --runs /tmp/spice-ingest-runs
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate

RUNS = 90
DURATION_S = 600.0


def config(seed: int) -> RunConfig:
    """Run `seed` of the campaign: 3, 4, 5 carriers in turn."""
    return RunConfig(carriers=3 + (seed - 1) % 3, duration_s=DURATION_S, seed=seed)


def make(folder: Path, seed: int) -> Path:
    """The log of run `seed`, simulated unless it is already in `folder`."""
    cfg = config(seed)
    path = folder / f"stap-{cfg.carriers}-s{seed:02d}.mcap"
    if not path.exists():
        partial = path.with_suffix(".part")
        simulate(cfg, partial, overwrite=True)
        partial.rename(path)  # a killed bench leaves no half-written run to reuse
    return path


def ingest(folder: Path, db: Path) -> tuple[float, str]:
    """Seconds of `spice ingest folder --db db` and its summary line."""
    started = time.perf_counter()
    result = subprocess.run(
        [sys.executable, "-m", "spice", "ingest", str(folder), "--db", str(db), "--no-progress"],
        capture_output=True,
        text=True,
        check=False,
    )
    seconds = time.perf_counter() - started
    if result.returncode != 0:
        sys.exit(f"spice ingest failed: {result.stderr.strip()}")
    return seconds, result.stdout.strip()


def main() -> None:
    """Make or reuse the runs, ingest them twice, print both times."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=Path, required=True, help="folder of the cached runs")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    args.runs.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        paths = list(pool.map(make, [args.runs] * RUNS, range(1, RUNS + 1)))
    size = sum(p.stat().st_size for p in paths)
    print(
        f"runs       {len(paths)} x {DURATION_S:.0f} s in {args.runs} "
        f"({size / 2**20:.0f} MiB; ready in {time.perf_counter() - started:.1f} s)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "runs.duckdb"
        first, summary = ingest(args.runs, db)
        print(f"first      {first:6.2f} s  (target < 30 s)  {summary}")
        second, summary = ingest(args.runs, db)
        print(f"second     {second:6.2f} s  (target <  2 s)  {summary}")
        print(f"database   {db.stat().st_size / 2**20:.0f} MiB")


if __name__ == "__main__":
    main()

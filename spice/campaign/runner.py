"""Run a campaign's plan: in parallel, resumable, ending with an ingest into DuckDB.

Each run is written to a hidden temporary name and renamed into place with
`os.replace` only once its log is closed, so a killed campaign never leaves a
clean-looking partial log under a run's name. On the next call a run whose log
exists, was closed cleanly and was made with the planned config is skipped;
everything else is (re)run. Runs depend only on their config, so the logs are
the same whatever the number of processes (apart from wall-clock metadata).
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import FIRST_EXCEPTION, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm

from spice.campaign.plan import Plan, PlannedRun
from spice.errors import LogError
from spice.log.reader import LogReader
from spice.runtime.simulation import RunConfig, simulate

if TYPE_CHECKING:
    from spice.analysis.ingest import IngestReport

__all__ = ["DB_NAME", "CampaignResult", "is_done", "run_campaign"]

#: The database a campaign ends by writing, inside its output folder.
DB_NAME = "runs.duckdb"


@dataclass
class CampaignResult:
    """What one call of `run_campaign` did."""

    out_dir: Path
    db: Path
    ran: list[Path] = field(default_factory=list)
    """Logs simulated by this call, in plan order."""
    skipped: list[Path] = field(default_factory=list)
    """Logs already complete, left alone."""
    run_wall_s: dict[str, float] = field(default_factory=dict)
    """Wall seconds of each run simulated by this call, by file name."""
    wall_s: float = 0.0
    """Wall seconds of the whole call, ingest included."""
    ingest: IngestReport | None = None


def is_done(path: Path, config: RunConfig) -> bool:
    """Whether `path` is a cleanly closed log of exactly `config` (so need not be rerun)."""
    if not path.is_file():
        return False
    try:
        with LogReader(path) as log:
            if not log.clean:
                return False
            # A log of another config (say, the same folder run with --duration) is stale.
            return log.metadata().get("spice.run", {}).get("config") == config.canonical()
    except LogError:
        return False


def _partial(path: Path) -> Path:
    # Hidden, and not ending in .mcap, so neither `spice ingest` nor a resume picks it up.
    return path.with_name(f".{path.name}.part")


def _simulate(config: RunConfig, path: Path) -> float:
    """Run one config into `path` via a temporary file; the wall seconds it took."""
    part = _partial(path)
    result = simulate(config, part, overwrite=True)
    os.replace(part, path)
    return result.wall_s


def run_campaign(
    plan: Plan, out_dir: str | os.PathLike[str], jobs: int | None = None, progress: bool = True
) -> CampaignResult:
    """Simulate every run of `plan` not yet complete in `out_dir`, then ingest all its logs
    into `out_dir/runs.duckdb`. `jobs` processes (default: one per CPU)."""
    from spice.analysis.ingest import ingest_runs  # duckdb only when it is needed

    started = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = CampaignResult(out, out / DB_NAME)
    todo: list[PlannedRun] = []
    for run in plan.runs:
        path = out / run.file_name
        if is_done(path, run.config):
            result.skipped.append(path)
        else:
            todo.append(run)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))
    bar = tqdm(
        total=len(plan.runs),
        initial=len(result.skipped),
        desc=plan.campaign.name,
        unit="run",
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=True,
    )
    with bar:
        if jobs == 1:
            for run in todo:
                result.run_wall_s[run.file_name] = _simulate(run.config, out / run.file_name)
                bar.update()
        else:
            _in_pool(todo, out, jobs, result, bar)
    done = {run.file_name for run in todo}
    result.ran = [out / run.file_name for run in plan.runs if run.file_name in done]
    logs = [out / run.file_name for run in plan.runs]
    result.ingest = ingest_runs(logs, result.db, progress=progress)
    result.wall_s = time.perf_counter() - started
    return result


def _in_pool(
    todo: list[PlannedRun], out: Path, jobs: int, result: CampaignResult, bar: tqdm[None]
) -> None:
    """Run `todo` in `jobs` processes; the first failure cancels the rest and is raised."""
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures: dict[Future[float], str] = {
            pool.submit(_simulate, run.config, out / run.file_name): run.file_name for run in todo
        }
        pending = set(futures)
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_EXCEPTION)
                for future in finished:
                    result.run_wall_s[futures[future]] = future.result()  # raises a failure
                    bar.update()
        except BaseException:
            # Ctrl-C or a failed run: do not start the queued runs; finished logs stay.
            pool.shutdown(wait=True, cancel_futures=True)
            raise

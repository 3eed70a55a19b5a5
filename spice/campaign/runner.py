"""Run a campaign's plan: in parallel, resumable, ending with an ingest into DuckDB.

Each run is written to a hidden temporary name and renamed into place with
`os.replace` only once its log is closed (`spice.campaign._work`), so a killed
campaign never leaves a clean-looking partial log under a run's name. On the
next call a run whose log exists, was closed cleanly and was made with the
planned config is skipped; everything else is (re)run, and the temporary files
a killed attempt left are removed and counted. Runs depend only on their
config, so the logs are the same whatever the executor and the number of
processes (apart from the wall clock: `created_at`, `wall_s` and the clock origin of
the log times, which `SOURCE_DATE_EPOCH` fixes).

Executors: `local` (processes on this machine, the default) and `dask` (an
existing dask.distributed cluster, `spice.campaign._dask`).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from spice.campaign._local import run_local
from spice.campaign._work import partials_of
from spice.campaign.plan import Plan, PlannedRun
from spice.errors import LogError, UsageError
from spice.kernel.config import RunConfig
from spice.log.reader import LogReader
from spice.progress import progress as progress_bar

if TYPE_CHECKING:
    from spice.analysis.ingest import IngestReport

__all__ = ["DB_NAME", "EXECUTORS", "CampaignResult", "is_done", "run_campaign"]

#: The database a campaign ends by writing, inside its output folder.
DB_NAME = "runs.duckdb"
EXECUTORS = ("local", "dask")


@dataclass
class CampaignResult:
    """What one call of `run_campaign` did."""

    out_dir: Path
    db: Path
    ran: list[Path] = field(default_factory=list)
    """Logs simulated by this call, in plan order."""
    skipped: list[Path] = field(default_factory=list)
    """Logs already complete, left alone."""
    removed: list[Path] = field(default_factory=list)
    """Temporary files of runs a killed campaign had not finished, deleted."""
    run_wall_s: dict[str, float] = field(default_factory=dict)
    """Wall seconds of each run simulated by this call, by file name."""
    broken: dict[str, list[str]] = field(default_factory=dict)
    """The invariants each run simulated by this call broke (`spice.checks`), if any."""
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
            return log.run_metadata().config == config.canonical()
    except LogError:
        return False


def run_campaign(
    plan: Plan,
    out_dir: str | os.PathLike[str],
    jobs: int | None = None,
    progress: bool = True,
    *,
    executor: str = "local",
    scheduler: str | None = None,
    connect_timeout_s: float = 10.0,
    scene: bool = True,
) -> CampaignResult:
    """Simulate every run of `plan` not yet complete in `out_dir`, then ingest all its logs
    into `out_dir/runs.duckdb`.

    `executor="local"`: `jobs` processes (default: one per CPU). `executor="dask"`:
    the dask.distributed scheduler at `scheduler`, whose workers must see `out_dir`
    at the same path; `jobs` does not apply (the cluster's threads decide). `scene`
    False leaves the logs' viewer channels out (a calibration's candidates, which no one
    looks at: 13-21% less run time, a quarter less disk).
    """
    from spice.analysis.ingest import ingest_runs  # duckdb only when it is needed

    _check_executor(executor, scheduler, jobs)
    started = time.perf_counter()
    if executor == "dask":
        from spice.campaign._dask import require_dask  # dask only when asked for

        require_dask()
    out = Path(out_dir).absolute()  # dask workers have their own working folder
    out.mkdir(parents=True, exist_ok=True)
    result = CampaignResult(out, out / DB_NAME)
    todo: list[PlannedRun] = []
    for run in plan.runs:
        path = out / run.file_name
        if is_done(path, run.config):
            result.skipped.append(path)
        else:
            todo.append(run)
        for part in partials_of(path):
            part.unlink(missing_ok=True)
            result.removed.append(part)
    client = None
    if todo and executor == "dask":  # connect first: an unreachable cluster fails at once
        from spice.campaign._dask import connect

        assert scheduler is not None
        client = connect(scheduler, out, timeout_s=connect_timeout_s)
    bar = progress_bar(
        total=len(plan.runs),
        initial=len(result.skipped),
        desc=plan.campaign.name,
        unit="run",
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=True,
    )

    def done(file_name: str, wall_s: float, broken: list[str]) -> None:
        result.run_wall_s[file_name] = wall_s
        if broken:
            result.broken[file_name] = broken
        bar.update()

    try:
        with bar:
            if client is not None:
                from spice.campaign._dask import run_dask

                run_dask(client, todo, out, done, scene)
            elif todo:
                jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo)))
                run_local(todo, out, jobs, done, scene)
    finally:
        if client is not None:
            client.close()
    finished = {run.file_name for run in todo}
    result.ran = [out / run.file_name for run in plan.runs if run.file_name in finished]
    logs = [out / run.file_name for run in plan.runs]
    result.ingest = ingest_runs(logs, result.db, progress=progress)
    result.wall_s = time.perf_counter() - started
    return result


def _check_executor(executor: str, scheduler: str | None, jobs: int | None) -> None:
    """UsageError for executor options that do not go together."""
    if executor not in EXECUTORS:
        raise UsageError(f"--executor {executor!r}: expected one of {', '.join(EXECUTORS)}")
    if executor == "dask" and not scheduler:
        raise UsageError("--executor dask needs --scheduler ADDRESS (tcp://host:8786)")
    if executor == "local" and scheduler:
        raise UsageError(f"--scheduler {scheduler}: only with --executor dask")
    if executor == "dask" and jobs is not None:
        raise UsageError(
            f"--jobs {jobs}: only for local processes; a dask cluster runs as many runs at "
            "once as its workers have threads"
        )
    if jobs is not None and jobs < 1:
        raise UsageError(f"--jobs {jobs}: expected at least 1 process")

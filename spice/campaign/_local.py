"""Local processes: the default executor, needing nothing beyond SPICE itself."""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path

from spice.campaign._work import die_with_parent, failure, simulate_into
from spice.campaign.plan import PlannedRun

__all__ = ["run_local"]

#: Called with a run's file name, its wall seconds and the invariants it broke, as each
#: run finishes.
Done = Callable[[str, float, list[str]], None]


def run_local(todo: list[PlannedRun], out: Path, jobs: int, done: Done, scene: bool = True) -> None:
    """Run `todo` into `out` in `jobs` processes (1: in this one), with the logs' viewer
    channels unless `scene` is False; the first failure stops the queued runs and is
    raised as a CampaignError naming the run."""
    if jobs == 1:
        for run in todo:
            try:
                wall, broken = simulate_into(run.config, str(out / run.file_name), scene)
            except Exception as err:
                raise failure(run, err) from err
            done(run.file_name, wall, broken)
        return
    pool = ProcessPoolExecutor(jobs, initializer=die_with_parent, initargs=(os.getpid(),))
    with pool:
        futures: dict[Future[tuple[float, list[str]]], PlannedRun] = {
            pool.submit(simulate_into, run.config, str(out / run.file_name), scene): run
            for run in todo
        }
        pending = set(futures)
        try:
            while pending:
                # Each run as it finishes, so the progress bar moves with the campaign.
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    run = futures[future]
                    error = future.exception()
                    if error is not None:
                        raise failure(run, error) from error
                    done(run.file_name, *future.result())
        except BaseException:
            # Ctrl-C or a failed run: do not start the queued runs; finished logs stay.
            pool.shutdown(wait=True, cancel_futures=True)
            raise

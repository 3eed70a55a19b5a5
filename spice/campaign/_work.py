"""What a worker does for one run, on whichever executor: simulate into a temporary
file and rename it into place.

The temporary name is hidden, does not end in `.mcap` (so neither `spice ingest`
nor a resume picks it up) and is unique per attempt: a worker orphaned by a
killed campaign (a dask task keeps running when its client dies) and the
restarted campaign never write the same file. `os.replace` is atomic, and
either attempt renames a complete log of the same config into place.
"""

from __future__ import annotations

import os
import signal
import sys
import uuid
from pathlib import Path

from spice.campaign.errors import CampaignError
from spice.campaign.plan import PlannedRun
from spice.checks import check_log
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate

__all__ = ["PART_SUFFIX", "die_with_parent", "failure", "partials_of", "simulate_into"]

PART_SUFFIX = ".part"


def partials_of(path: Path) -> list[Path]:
    """The temporary files of earlier attempts at the log `path`, in name order: the
    attempts' own, and those the writer keeps beside each (its partial file and claim,
    `spice.runtime.record`), which a killed attempt leaves behind."""
    parent, name = path.parent, path.name
    found = {*parent.glob(f".{name}.*{PART_SUFFIX}"), *parent.glob(f"..{name}.*")}
    return sorted(found)


def simulate_into(config: RunConfig, path: str, scene: bool = True) -> tuple[float, list[str]]:
    """Run `config` into the log `path` via a temporary file (with its viewer channels
    unless `scene` is False); the wall seconds it took and the invariants it broke
    (`spice.checks`: a run that breaks one is kept and reported)."""
    final = Path(path)
    part = final.with_name(f".{final.name}.{uuid.uuid4().hex[:12]}{PART_SUFFIX}")
    try:
        result = simulate(config, part, overwrite=True, scene=scene)
        broken = [str(v) for v in check_log(part)]
        os.replace(part, final)
    except BaseException:
        part.unlink(missing_ok=True)
        raise
    return result.wall_s, broken


def failure(run: PlannedRun, err: BaseException, where: str = "") -> CampaignError:
    """The one-line error for a run that raised `err` (on `where`, a dask worker)."""
    on = f" on {where}" if where else ""
    return CampaignError(
        f"run {run.file_name} failed{on}: {type(err).__name__}: {_one_line(err)} "
        f"(config {run.config.canonical()})"
    )


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or "no message"


def die_with_parent(parent: int) -> None:
    """Initialise a pool process so that it dies with the campaign that started it.

    Without this a campaign killed with SIGKILL leaves its pool processes running:
    each finishes its run and then waits forever for the next one. Linux only
    (`prctl(PR_SET_PDEATHSIG)`); elsewhere an orphan finishes its current run,
    which, by the unique temporary names, does no harm.
    """
    if sys.platform == "linux":
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # 1: PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)

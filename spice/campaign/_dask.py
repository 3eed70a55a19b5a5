"""A dask.distributed cluster as the executor: the same runs, submitted to workers that
write their logs into a folder they share with this process.

dask is an optional extra (`pip install 'spice[dask]'`) and imported only here,
only when asked for. The client checks before submitting anything that every
worker sees the output folder (a probe file written here must be readable
there) and runs the same SPICE version, since the logs depend on the code.
"""

from __future__ import annotations

import asyncio
import importlib
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

from spice import __version__
from spice.campaign._work import failure, simulate_into
from spice.campaign.errors import CampaignError
from spice.campaign.plan import PlannedRun

__all__ = ["INSTALL_HINT", "connect", "require_dask", "run_dask"]

INSTALL_HINT = "pip install 'spice[dask]' (or pip install 'dask[distributed]')"

Done = Callable[[str, float, list[str]], None]


def require_dask() -> Any:
    """The `distributed` module, or a one-line CampaignError saying how to install it.

    Typed as Any: distributed's API is not annotated for mypy's strict mode.
    """
    try:
        return importlib.import_module("distributed")
    except ImportError:
        raise CampaignError(f"--executor dask needs dask.distributed: {INSTALL_HINT}") from None


def connect(scheduler: str, out: Path, *, timeout_s: float = 10.0) -> Any:
    """A `distributed.Client` of the scheduler at `scheduler`, checked to have workers that
    all see the folder `out` and run this SPICE; a one-line CampaignError otherwise."""
    distributed = require_dask()
    _reach(distributed, scheduler, timeout_s)
    client = distributed.Client(scheduler, timeout=timeout_s, set_as_default=False)
    try:
        _check_workers(client, out, scheduler, timeout_s)
    except BaseException:
        client.close()
        raise
    return client


def run_dask(
    client: Any, todo: list[PlannedRun], out: Path, done: Done, scene: bool = True
) -> None:
    """Run `todo` through `client` (from `connect`), logs into the shared folder `out`; the
    first failure cancels the rest and is raised as a CampaignError naming the run."""
    distributed = require_dask()
    attempt = uuid.uuid4().hex[:8]  # keys unique per call: a rerun is not a cached result
    futures = {
        client.submit(
            simulate_into,
            run.config,
            str(out / run.file_name),
            scene,
            key=f"spice-{run.file_name}-{attempt}",
            pure=False,
        ): run
        for run in todo
    }
    try:
        for future in distributed.as_completed(futures, loop=client.loop):
            run = futures[future]
            if future.status != "finished":
                err = future.exception()
                raise failure(run, err, f"the dask cluster at {client.scheduler.address}") from err
            wall, broken = future.result()
            if not (out / run.file_name).is_file():
                raise CampaignError(
                    f"run {run.file_name} finished on a dask worker but {out / run.file_name} "
                    "is not there: -o must be a folder the workers share with this machine"
                )
            done(run.file_name, wall, broken)
    except BaseException:
        client.cancel(list(futures))  # Ctrl-C or a failure: do not run the rest
        raise


def _reach(distributed: Any, scheduler: str, timeout_s: float) -> None:
    """A one-line CampaignError if nothing answers at `scheduler`.

    Checked with a bare connection first: a `Client` that fails to connect prints
    tracebacks from its destructor and waits out its timeout a second time.
    """

    async def knock() -> None:
        comm = await distributed.comm.connect(scheduler, timeout=timeout_s)
        await comm.close()

    try:
        asyncio.run(knock())
    except (OSError, ValueError, TimeoutError) as err:
        raise CampaignError(
            f"--scheduler {scheduler}: cannot reach a dask scheduler there ({err})"
        ) from None


def _check_workers(client: Any, out: Path, scheduler: str, timeout_s: float) -> None:
    """CampaignError unless the cluster has workers, all seeing `out` and running this SPICE."""
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        raise CampaignError(
            f"--scheduler {scheduler}: the dask cluster has no workers (waited {timeout_s:g} s)"
        ) from None
    token = uuid.uuid4().hex
    probe = out / f".spice-probe-{token}"
    probe.write_text(token)
    try:
        seen: dict[str, tuple[str, str]] = client.run(_probe, str(probe))
    finally:
        probe.unlink()
    blind = sorted(worker for worker, (text, _) in seen.items() if text != token)
    if blind:
        raise CampaignError(
            f"-o {out}: dask workers {', '.join(blind)} cannot see this folder; "
            "--executor dask needs an output folder shared with every worker, at the same path"
        )
    other = sorted(f"{w} ({v})" for w, (_, v) in seen.items() if v != __version__)
    if other:
        raise CampaignError(
            f"--scheduler {scheduler}: dask workers {', '.join(other)} run another SPICE "
            f"version than this {__version__}; their logs would differ"
        )


def _probe(path: str) -> tuple[str, str]:
    """On a worker: the probe file's text ('' if it cannot be read) and SPICE's version."""
    from spice import __version__ as version

    try:
        return Path(path).read_text(), version
    except OSError:
        return "", version

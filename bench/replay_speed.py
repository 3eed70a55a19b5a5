"""Replay speed against the simulation that made the run, in the same process.

    .venv/bin/python bench/replay_speed.py [--carriers 5 50] [--duration 600] [--jobs 2]

For each size, in --repeat rounds (after a short warm-up run that pays imports
and first-use caches): simulate a run (the `spice run` path, log written),
then replay it (read the log, re-derive and check every event) in both scopes -
`all` re-simulates the world too, `control` takes the simulator's events as
recorded and checks the control system's decisions - and seek to its middle
and its end: folding from the start, and as `spice state` does, from
snapshots (the first seek takes them: "snap take"; "snap end" is a later
seek to the end). Replay times include reading the log; simulation and replay
times are each the best of the rounds. `control/N` is
the control scope checked in N time segments at once, one per core, each
process reading its own part of the log (`spice replay -j N`; --jobs picks N,
default the machine's cores). Prints events
per second of each and the ratio of simulation time to replay time. Targets
(issue 5): replay at least 5x faster than the simulation took, and at least
100,000 events/s.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from spice.kernel.choices import SCOPES
from spice.kernel.config import RunConfig
from spice.runtime.recording import load_recording
from spice.runtime.replay import replay
from spice.runtime.segments import ByChunks
from spice.runtime.simulation import simulate
from spice.runtime.state import state_at, system_state

T = TypeVar("T")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--carriers", type=int, nargs="+", default=[5, 50])
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument(
        "--jobs",
        type=int,
        nargs="*",
        default=[os.cpu_count() or 1],
        help="also replay the control scope in this many segments at once (default: cores)",
    )
    parser.add_argument(
        "--repeat",
        type=int,
        default=7,
        help="rounds, each a simulation and then every replay; the best of each is shown",
    )
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    head = f"{'carriers':>8} {'scope':>10} {'events':>8} {'sim s':>7} {'replay s':>8} "
    print(
        head + f"{'replay ev/s':>12} {'sim/replay':>10} {'state mid s':>11} {'end s':>6} "
        f"{'snap take s':>11} {'snap end s':>10}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        # Imports and first-use caches are paid here, by neither side of the ratio.
        simulate(RunConfig(carriers=2, duration_s=10.0), Path(tmp) / "warm.mcap")
        for n in args.carriers:
            path = Path(tmp) / f"stap-{n}.mcap"
            config = RunConfig(carriers=n, duration_s=args.duration)
            # Both sides are timed as whole calls: the simulation from its config
            # (the scenario loaded, the components built) to its log closed, the
            # replay from the log's path to its verdict. Each round simulates and
            # then replays, so a slow spell of this shared machine hits both sides.
            runs = [(scope, 1) for scope in SCOPES]
            runs += [("control", jobs) for jobs in args.jobs if jobs > 1]
            sims: list[float] = []
            times: dict[tuple[str, int], list[float]] = {run: [] for run in runs}
            results = {}
            for _ in range(args.repeat):
                sim_s, made = _timed(simulate, config, path, overwrite=True)
                sims.append(sim_s)
                for scope, jobs in runs:
                    # What `spice replay` does: with jobs > 1 each process reads its part.
                    segmenter = ByChunks(jobs) if jobs > 1 else None
                    replay_s, results[scope, jobs] = _timed(
                        replay, path, scope, segmenter=segmenter
                    )
                    times[scope, jobs].append(replay_s)
            sim_s = min(sims)
            seek = []
            for at_ns in (made.end_ns // 2, made.end_ns):
                # What `spice state --at T` does: read up to T, fold, describe.
                started = time.perf_counter()
                system_state(load_recording(path, until_ns=at_ns + 1), at_ns)
                seek.append(time.perf_counter() - started)
            # With snapshots (spice state): the first seek takes them, later ones use them.
            os.environ["SPICE_CACHE_DIR"] = str(Path(tmp) / "cache")
            for at_ns in (made.end_ns // 2, made.end_ns):
                started = time.perf_counter()
                state_at(path, at_ns)
                seek.append(time.perf_counter() - started)
            for run in runs:
                result, replay_s = results[run], min(times[run])
                label = run[0] if result.segments == 1 else f"{run[0]}/{result.segments}"
                print(
                    f"{n:>8} {label:>10} {result.events:>8} {sim_s:>7.2f} {replay_s:>8.2f} "
                    f"{result.events / replay_s:>12,.0f} {sim_s / replay_s:>10.2f} "
                    f"{seek[0]:>11.2f} {seek[1]:>6.2f} {seek[2]:>11.2f} {seek[3]:>10.2f}"
                )


def _timed(f: Callable[..., T], *args: Any, **kwargs: Any) -> tuple[float, T]:
    started = time.perf_counter()
    out = f(*args, **kwargs)
    return time.perf_counter() - started, out


if __name__ == "__main__":
    main()

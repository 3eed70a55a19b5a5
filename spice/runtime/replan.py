"""Counterfactual runs: keep a recorded run's inputs, swap a strategy (`spice replan`).

Everything external stays as recorded: the floor, the workstations, the
carriers and the times they were switched on, the faults, the noise seed (so
the order stream, task k being variant k mod 4, is the same). With a fork
time the recorded history up to it is kept verbatim and the swapped system,
with that history folded in, goes on from there; without one the swapped
system runs from the start. The new log's metadata names its parent, the
parent's decision digest, the fork time and what was swapped.

`replan_log` takes a log of either origin: an imported recording has no
simulator config to keep, and `spice.runtime.replan_real` derives one.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from pathlib import Path

import msgspec

from spice.analysis.schema import run_origin
from spice.errors import UsageError
from spice.events import Event, RunEnded, RunStarted
from spice.log import LogReader, LogWriter
from spice.runtime.loop import Loop
from spice.runtime.replay import (
    Recording,
    continue_as,
    decision_digest,
    load_recording,
    system,
)
from spice.runtime.simulation import INPUT_SOURCES, RunConfig, RunResult, run_header
from spice.scenario import load_scenario

__all__ = ["RUN_METADATA", "check_swap", "child_id", "replan", "replan_log", "run_metadata"]

RUN_METADATA = "spice.run"


def replan(
    recording: Recording,
    out: str | os.PathLike[str],
    *,
    swap: dict[str, str],
    from_s: float | None = None,
    overwrite: bool = False,
) -> RunResult:
    """Write the counterfactual of `recording` with the `swap`ped settings to `out`."""
    check_swap(swap)
    parent = recording.config
    changes = dict(swap)
    if "strategy" in swap and "queues" not in swap:
        changes["queues"] = ""  # the new strategy's own queue points
    config = dataclasses.replace(parent, **changes)  # type: ignore[arg-type]
    config.check()
    ended = next((e for e in recording.events if isinstance(e, RunEnded)), None)
    end_ns = (ended or recording.events[-1]).t_ns
    fork_ns = 0 if from_s is None else round(from_s * 1e9)
    if not 0 <= fork_ns <= end_ns:
        raise UsageError(f"--from {from_s}: expected a time between 0 and {end_ns / 1e9:.1f} s")
    scenario = load_scenario(config.scenario)
    header = run_header(config, scenario, recording.header.carriers)
    header = msgspec.structs.replace(header, run_id=child_id(recording.header.run_id, swap, from_s))
    history: list[Event] = [header] + [e for e in recording.events[1:] if e.t_ns < fork_ns]
    inputs = [
        e for e in recording.events[1:] if recording.is_input(e) and not isinstance(e, RunEnded)
    ]
    metadata = run_metadata(config, header, scenario.name) | {
        "parent_run": recording.header.run_id,
        "parent_digest": decision_digest(recording),
        "parent_file": str(recording.path),
        "swapped": json.dumps(swap, sort_keys=True),
    }
    if from_s is not None:
        metadata |= {"fork_ns": str(fork_ns), "parent_config": parent.canonical()}
    if from_s is None:
        return simulate(out, metadata, header, end_ns, overwrite,
                        lambda sink: system(config, inputs, sink, counterfactual=True))  # fmt: skip
    return simulate(out, metadata, header, end_ns, overwrite,
                    lambda sink: continue_as(config, history, inputs, sink, counterfactual=True),
                    history)  # fmt: skip


def run_metadata(config: RunConfig, header: RunStarted, scenario: str) -> dict[str, str]:
    """The `spice.run` metadata every run has."""
    return {
        "run_id": header.run_id,
        "scenario": scenario,
        "strategy": config.strategy,
        "queues": config.queues,
        "allocator": config.allocator,
        "carriers": str(header.carriers),
        "seed": str(config.seed),
        "duration_s": repr(config.duration_s),
        "inputs": ",".join(INPUT_SOURCES),
        "config": config.canonical(),
        "created_at": datetime.now(UTC).isoformat(timespec="seconds"),  # wall clock
    }


def simulate(
    out: str | os.PathLike[str],
    metadata: dict[str, str],
    header: RunStarted,
    end_ns: int,
    overwrite: bool,
    make_loop: Callable[[Callable[[Event], None]], Loop],
    history: Sequence[Event] | None = None,
    notes: Callable[[], dict[str, str]] | None = None,
) -> RunResult:
    """Run a counterfactual's loop (`make_loop(sink)`) up to `end_ns` into `out`.

    Without `history` the loop starts with `header`; with it, `history` is
    written first and the loop goes on after it. `notes`, if given, is called
    after the run for a `spice.replan` metadata record (what the run did with
    its inputs).
    """
    started = time.perf_counter()
    with LogWriter(out, overwrite=overwrite, metadata=metadata, flush_wall_s=None) as log:
        if history is not None:
            log.write_all(history)
        loop = make_loop(log.write)
        if history is None:
            loop.emit([header])
        loop.run(lambda: end_ns)
        loop.emit(
            [RunEnded(t_ns=loop.now_ns, source="runtime", reason="completed", detail="replan")]
        )
        if notes is not None:
            log.add_metadata("spice.replan", notes())
        wall = time.perf_counter() - started
        log.add_metadata("spice.run.end", {"wall_s": f"{wall:012.3f}"})  # wall clock, fixed width
        count = log.message_count
    return RunResult(Path(out), count, loop.now_ns, wall)


def child_id(parent: str, swap: dict[str, str], from_s: float | None) -> str:
    """The run id of a counterfactual: its parent's, the swap and the fork."""
    what = "-".join(f"{k}={v}" for k, v in sorted(swap.items())) or "same"
    return f"{parent}+{what}" + ("" if from_s is None else f"@{from_s:g}s")


def check_swap(swap: dict[str, str]) -> None:
    """UsageError for a setting a counterfactual cannot swap."""
    unknown = set(swap) - {"strategy", "queues", "allocator", "priority"}
    if unknown:
        raise UsageError(
            f"cannot swap {', '.join(sorted(unknown))}; "
            "swap strategy, queues, allocator or priority"
        )


def replan_log(
    path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    swap: dict[str, str],
    from_s: float | None = None,
    overwrite: bool = False,
) -> RunResult:
    """`spice replan`: the counterfactual of the log at `path`, a simulated or an imported run."""
    with LogReader(path) as log:
        meta = log.metadata().get(RUN_METADATA, {})
    if run_origin(path, meta) == "sim":
        return replan(load_recording(path), out, swap=swap, from_s=from_s, overwrite=overwrite)
    if from_s is not None:
        raise UsageError(
            f"--from {from_s:g}: {path} is an imported recording, with no simulator state "
            "to fork from; replan it from the start (without --from)"
        )
    from spice.runtime.replan_real import replan_imported  # it imports this module

    return replan_imported(path, out, swap=swap, overwrite=overwrite)

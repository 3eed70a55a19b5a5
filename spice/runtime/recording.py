"""A run's log read back: its config, its inputs, every event and the decision digest.

A log's inputs are the events of the sources its metadata names as inputs
(the operator's joins, faults) and the run's first and last events; its
decisions are all the others. The decision digest is the SHA-256 over the
decisions' topics and JSON payloads, in order, as recorded.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from operator import attrgetter
from pathlib import Path

from spice.errors import LogError
from spice.events import Event, RunEnded, RunStarted
from spice.kernel.config import RunConfig
from spice.log import LogReader, ReadReport, RunMetadata
from spice.scenario.embedded import scenario_path

__all__ = [
    "Recording",
    "check_readable",
    "decision_bytes",
    "load_recording",
]


@dataclass(frozen=True)
class Recording:
    """A run's log read back: its config, inputs and every event in order."""

    path: Path
    config: RunConfig
    inputs: frozenset[str]
    events: tuple[Event, ...]
    metadata: dict[str, dict[str, str]]
    """Every metadata record by name, as read."""
    run: RunMetadata
    """The `spice.run` record, typed."""
    clean: bool
    end_reason: str
    digest: str
    """The decision digest of the events read, over their payloads as recorded."""
    decisions: int
    """How many of the events are decisions (not inputs)."""

    @property
    def header(self) -> RunStarted:
        """The run's first event."""
        first = self.events[0]
        assert isinstance(first, RunStarted)
        return first

    def fork(self) -> tuple[int, RunConfig | None]:
        """Where this run was forked from its parent, and the parent's config (or None)."""
        run = self.run
        if run.fork_ns is None:
            return 0, None
        if run.parent_config is None:
            raise LogError(f"{self.path}: metadata names a fork but no parent_config")
        parent = RunConfig.from_json(run.parent_config, self.path)
        # The parent ran with the same values unless the fork swapped the profile.
        same = parent.profile == self.config.profile
        return run.fork_ns, parent.pinned(run.profile_params) if same else parent

    def is_input(self, event: Event) -> bool:
        """Whether the event came from outside the system in this run."""
        return event.source in self.inputs or type(event) in _FRAME


def load_recording(
    path: str | os.PathLike[str],
    until_ns: int | None = None,
    *,
    hasher: hashlib._Hash | None = None,
) -> Recording:
    """Read a run's log (its events before `until_ns`, or all) and the config it was made with.

    The decisions are hashed into `hasher` when one is given (a SHA-256 to
    go on with the decisions after `until_ns`), else into a new one.
    LogError if the log cannot be replayed.
    """
    with LogReader(path) as log:
        metadata = log.metadata()
        run = log.run_metadata()
        inputs = run.source_inputs
        events: list[Event] = []
        digest = hashlib.sha256() if hasher is None else hasher
        topics: dict[type[Event], bytes] = {}
        decisions = 0
        for batch, payloads in log.event_batches(end_ns=until_ns):
            events += batch
            parts = decision_bytes(batch, payloads, inputs, topics)
            decisions += len(parts) // 2
            digest.update(b"".join(parts))
        report = log.report
    check_readable(path, report)
    if not events or not isinstance(events[0], RunStarted):
        raise LogError(f"{path}: the log has no RunStarted header; it is not a simulated run")
    config = RunConfig.from_json(events[0].config, f"{path}: RunStarted.config")
    config = config.pinned(run.profile_params)
    # A scenario file's run is rebuilt from the copy its log carries, wherever it is read.
    scenario = scenario_path(config.scenario, metadata)
    if scenario != config.scenario:
        config = dataclasses.replace(config, scenario=scenario)
    return Recording(
        Path(path),
        config,
        inputs,
        tuple(events),
        metadata,
        run,
        report.clean,
        report.end_reason,
        digest.copy().hexdigest(),
        decisions,
    )


def check_readable(path: str | os.PathLike[str], report: ReadReport) -> None:
    """LogError if the reader met events it could not decode: a replay cannot check them."""
    if report.unknown or report.unreadable:
        counts = {**report.unknown, **report.unreadable}
        raise LogError(f"{path}: events that cannot be checked: {counts}")


def decision_bytes(
    events: Sequence[Event],
    payloads: Sequence[bytes],
    inputs: frozenset[str],
    topics: dict[type[Event], bytes],
) -> list[bytes]:
    """Topic and payload of each decision among `events`: what the digest covers.

    `topics` caches each event type's topic as bytes, across calls.
    """
    kinds: list[type[Event]] = list(map(type, events))
    for kind in set(kinds).difference(topics):
        topics[kind] = kind.topic.encode()
    if inputs.isdisjoint(map(_SOURCE, events)) and not _FRAME.intersection(kinds):
        # The usual batch, decisions only: interleave topics and payloads at C speed.
        parts: list[bytes] = [b""] * (2 * len(events))
        parts[::2] = map(topics.__getitem__, kinds)
        parts[1::2] = payloads
        return parts
    parts = []
    for event, kind, payload in zip(events, kinds, payloads, strict=True):
        if event.source in inputs or kind in _FRAME:
            continue
        parts += (topics[kind], payload)
    return parts


_SOURCE = attrgetter("source")
_FRAME = frozenset({RunStarted, RunEnded})
"""The run's first and last events: inputs whatever their source."""

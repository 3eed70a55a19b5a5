"""One run log in a notebook: its topics, its events as DataFrames, metrics, state, replay.

`spice.open(path)` checks the file at once (it exists, it is MCAP) and keeps what
`spice info` knows of it; every method opens the log again for what it reads, so a
`Run` holds no file open between cells.
"""

from __future__ import annotations

import contextlib
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd  # type: ignore[import-untyped]  # no stubs installed

from spice.errors import UsageError
from spice.events import Event, EventType, event_type
from spice.kernel.choices import SCOPES, ReplayScope
from spice.log import LogReader, RunMetadata
from spice.notebook._frames import frame_of
from spice.progress import progress

__all__ = ["ReplayCheck", "Run", "open"]

_S = 1_000_000_000


@dataclass(frozen=True, slots=True)
class ReplayCheck:
    """What `Run.replay` found, as `spice replay` reports it.

    `ok` is False when a re-derived event differs from the recorded one; then
    `divergence` says which (the line `spice replay` prints) and `digest` is None.
    """

    ok: bool
    events: int
    """Events checked (up to the divergent one when not `ok`)."""
    decisions: int
    digest: str | None
    """SHA-256 over the decision events, hex, as `spice replay` prints it."""
    complete: bool
    """False when the log ends before the run did (a crashed run, checked up to its end)."""
    scope: ReplayScope
    divergence: str | None = None


class Run:
    """An MCAP run log opened for reading; made by `spice.open`."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        """The path as given, for messages; the file is read by its absolute path, so a
        notebook that changes its folder keeps its runs."""
        self._file = self.path.absolute()
        with LogReader(self.path) as log:
            self._topics = log.topics()
            self._types = _typed_topics(log)
            self._schemas = {c.topic: c.schema_name for c in log.channels.values()}
            self.metadata: RunMetadata = log.run_metadata()
            """The run's typed `spice.run` metadata record (`run_id` "" when it has none)."""
            span = log.time_range()
            self.clean: bool = log.clean
            """Whether the file was closed cleanly (a crashed run's log is read up to its end)."""
        self.end_s: float = 0.0 if span is None else span[1] / _S
        """Run time of the log's last message, seconds."""

    def __repr__(self) -> str:
        run_id = self.metadata.run_id or "no run id"
        return (
            f"<spice.Run {str(self.path)!r}: {run_id}, {self.end_s:.1f} s, "
            f"{sum(self._topics.values())} messages on {len(self._topics)} topics>"
        )

    @property
    def topics(self) -> dict[str, int]:
        """Message count per topic, in channel order, as `spice info` lists them."""
        return dict(self._topics)

    def events(
        self,
        topic: str | None = None,
        *,
        since_s: float | None = None,
        until_s: float | None = None,
    ) -> pd.DataFrame | dict[str, pd.DataFrame]:
        """The events of `topic` as a DataFrame (`spice.notebook._frames` has the columns).

        Without a topic, a dict of one DataFrame per topic that has an event type, in
        channel order. `since_s` and `until_s` bound the run time, [since, until), as
        `spice events --since --until` does. A topic the log lacks, or one without a
        SPICE event type (a Foxglove channel under `/scene/`, a raw imported topic), is
        a UsageError.
        """
        start, end = self._window(since_s, until_s)
        if topic is None:
            wanted = [t for t in self._topics if t in self._types]
        else:
            wanted = [self._typed(topic)]
        frames = self._read(wanted, start, end)
        return frames[topic] if topic is not None else frames

    def metrics(self, last_s: float | None = 600.0) -> dict[str, Any]:
        """The report's metrics over the last `last_s` seconds (0 or None: the whole run).

        The object `spice metrics --last S --json` prints: the eight metrics,
        `window_s`, `per_workstation` and, for a log with a scenario, the
        `errors_by_category` of report 5.2.2. `pandas.Series(run.metrics())` is a row.
        """
        from spice.analysis import metrics_of_reader
        from spice.analysis.taxonomy import NoFloor, errors_of

        if last_s is not None and not last_s >= 0:  # also refuses NaN
            raise UsageError(
                f"last_s={last_s!r}: expected seconds of 0 or more (0 or None: the whole run)"
            )
        with LogReader(self._file) as log:
            metrics = metrics_of_reader(log, last_s or None)
            out = metrics.to_json()
            window = (round(metrics.window_s[0] * _S), round(metrics.window_s[1] * _S))
            # A log without a scenario has no simulated gantries to judge errors by.
            with contextlib.suppress(NoFloor):
                out["errors_by_category"] = errors_of(log, window)
        return out

    def state(self, at_s: float) -> dict[str, Any]:
        """The whole system state at run time `at_s` (what `spice state --at --json` prints)."""
        from spice.runtime.state import state_at

        if not 0 <= at_s <= self.end_s:  # also refuses NaN
            raise UsageError(
                f"{self.path}: at_s={at_s!r}: expected a time between 0 and {self.end_s:.1f} s"
            )
        return state_at(self._file, round(at_s * _S))

    def replay(self, scope: ReplayScope = "all", jobs: int = 1) -> ReplayCheck:
        """Re-derive every decision of the run from its inputs and check it (`spice replay`).

        `scope` `control` takes the simulator's events as recorded; `jobs` above 1
        checks a control replay in that many time segments at once.
        """
        from spice.runtime.checking import Divergence
        from spice.runtime.replay import replay
        from spice.runtime.segments import ByChunks

        if scope not in SCOPES:
            raise UsageError(f"scope={scope!r}: expected one of {', '.join(SCOPES)}")
        if jobs < 1:
            raise UsageError(f"jobs={jobs!r}: expected a number of processes, 1 or more")
        try:
            result = replay(self._file, scope, segmenter=ByChunks(jobs) if jobs > 1 else None)
        except Divergence as err:
            return ReplayCheck(False, err.index, 0, None, False, scope, f"diverges at {err}")
        return ReplayCheck(
            True, result.events, result.decisions, result.digest, result.complete, scope
        )

    def _typed(self, topic: str) -> str:
        if topic not in self._topics:
            with LogReader(self._file) as log:
                log.require_topics([topic])
        if topic not in self._types:
            raise UsageError(
                f"{self.path}: topic {topic} ({self._schemas[topic]}) has no SPICE event type, "
                f"so no columns; `spice events {self.path} --topic {topic}` prints its messages"
            )
        return topic

    def _window(self, since_s: float | None, until_s: float | None) -> list[int | None]:
        """[since, until) in ns; a UsageError for a bound that is no run time."""
        bounds: list[int | None] = []
        for name, value in (("since_s", since_s), ("until_s", until_s)):
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise UsageError(f"{name}={value!r}: expected run time in seconds, 0 or more")
            bounds.append(None if value is None else round(value * _S))
        return bounds

    def _read(self, topics: list[str], start: int | None, end: int | None) -> dict[str, Any]:
        """One frame per topic, read in one pass over the log (a bar for a long read)."""
        buckets: dict[EventType, list[Event]] = {self._types[t]: [] for t in topics}
        total = sum(self._topics[t] for t in topics)
        with (
            LogReader(self._file) as log,
            progress(total=total, desc="events", unit="event") as bar,
        ):
            for batch, _ in log.event_batches(topics, start, end):
                if len(buckets) == 1:
                    next(iter(buckets.values())).extend(batch)
                else:
                    for event in batch:
                        buckets[type(event)].append(event)
                bar.update(len(batch))
        return {t: frame_of(self._types[t], buckets[self._types[t]]) for t in topics}


def open(path: str | os.PathLike[str]) -> Run:
    """Open the run log at `path`: a LogError now if it is missing or not MCAP."""
    return Run(path)


def _typed_topics(log: LogReader) -> dict[str, EventType]:
    """The topics whose messages decode to an event type, and that type."""
    types: dict[str, EventType] = {}
    for channel in log.channels.values():
        cls = channel.event_type
        if cls is not None and event_type(channel.topic) is cls:
            types[channel.topic] = cls
    return types

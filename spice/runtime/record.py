"""Recording a run: one log written the same way whether simulated, re-planned or imported.

`record` opens the log with the run's metadata, lets the run write its
events (a loop whose sink is the log, or an import's stream), writes any
further metadata records the run produced, then the wall time it took
(`spice.run.end`, the one thing in a log that depends on the machine).

A run in virtual time is written to a hidden file beside the output and
renamed onto it once closed: a run that fails (a bad state, an error, an
interrupt) leaves nothing at the output path, and a file that is there is
always a whole log. A live run writes the output itself, so a crash keeps
what was written (at most the last 0.1 s is lost), as does an output that is
no regular file (a device, a pipe: it is written to, never replaced). While
a process writes a path it holds a claim on it (`.NAME.lock`): a second
`spice` writing the same path at the same time is refused in one line,
instead of two writers leaving one file whose index points at no chunk.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from spice.errors import LogError
from spice.floor import load_map
from spice.log import RUN_END, LogObserver, LogWriter, RunMetadata, observers
from spice.scenario import Scenario
from spice.scene import ScenePainter

if TYPE_CHECKING:
    from spice.live import LiveServer

__all__ = ["RunResult", "record"]

_S = 1_000_000_000
#: Run time a chunk of the viewer channels spans in virtual time.
_SCENE_CHUNK_S = 60


@dataclass(frozen=True)
class RunResult:
    """What a finished run wrote."""

    path: Path
    events: int
    end_ns: int
    wall_s: float


def record(
    out: str | os.PathLike[str],
    metadata: RunMetadata,
    run: Callable[[LogWriter], int],
    *,
    overwrite: bool = False,
    live: bool = False,
    chunk_s: int = 10,
    records: Callable[[], dict[str, dict[str, str]]] | None = None,
    timed: bool = True,
    scene: bool = True,
    scenario: Scenario | None = None,
    serve: LiveServer | None = None,
) -> RunResult:
    """Write a run's log to `out`: `run(log)` writes its events and returns the run's end.

    `live` (a run paced to the wall clock) finishes a chunk every second of
    run time and every 0.1 s of wall time, so a crash loses at most that;
    otherwise chunks hold `chunk_s` of run time, which a run in virtual time
    passes in milliseconds (fewer, larger chunks write, read and compress
    better, and their boundaries do not depend on the machine's speed).
    `records()`, called after the run, gives further metadata records by
    name; `timed` adds the wall time. `scene` adds the viewer channels
    (`spice.scene`), drawn on `scenario`'s floor when one is given. `serve`
    sends the events and the scene to a live server as they are written (the
    log is written as ever), stamped with the log's times.
    """
    started = time.perf_counter()
    final = Path(out)
    watch = _observers(scenario, scene, serve)
    if final.exists() and not final.is_file():
        # A device or a pipe is written as it is, never replaced.
        return _write(final, final, metadata, run, overwrite, live, chunk_s, records, timed,
                      started, watch)  # fmt: skip
    with _claim(final):
        if final.exists() and not overwrite:
            raise LogError(f"{final}: file exists; choose another name, or replace it (--force)")
        path = final if live else final.with_name(f".{final.name}.{os.getpid()}.partial")
        return _write(final, path, metadata, run, overwrite, live, chunk_s, records, timed,
                      started, watch)  # fmt: skip


def _write(
    final: Path,
    path: Path,
    metadata: RunMetadata,
    run: Callable[[LogWriter], int],
    overwrite: bool,
    live: bool,
    chunk_s: int,
    records: Callable[[], dict[str, dict[str, str]]] | None,
    timed: bool,
    started: float,
    watch: Callable[[LogWriter], LogObserver | None] | None,
) -> RunResult:
    try:
        with LogWriter(
            path,
            overwrite=overwrite or not live,
            metadata=metadata,
            flush_wall_s=0.1 if live else None,
            flush_run_ns=_S if live else chunk_s * _S,
            # The viewer's chunks: a minute's transforms compress a fifth smaller than 10 s's
            # (`bench/scene_cost.py`); nothing replays from them.
            side_run_ns=_S if live else max(chunk_s, _SCENE_CHUNK_S) * _S,
        ) as log:
            if watch is not None:
                # In virtual time the scene is drawn a thousand events at a time, in one tight
                # loop, which halves what it costs (`bench/scene_cost.py`); live, each at once.
                log.observe(watch(log), batch=1 if live else 1024)
            end_ns = run(log)
            for name, extra in (records() if records is not None else {}).items():
                log.add_metadata(name, extra)
            wall = time.perf_counter() - started
            if timed:
                log.add_metadata(RUN_END, {"wall_s": f"{wall:012.3f}"})  # fixed width
            count = log.event_count
    except BaseException:
        if path != final:
            path.unlink(missing_ok=True)
        raise
    if path != final:
        os.replace(path, final)
    return RunResult(final, count, end_ns, wall)


def _observers(
    scenario: Scenario | None, scene: bool, serve: LiveServer | None
) -> Callable[[LogWriter], LogObserver | None] | None:
    """What observes the log: its own painter (`scene`), the live view (`serve`), both."""
    if not scene and serve is None:
        return None
    omap = None if scenario is None else load_map(scenario.floor)

    def attach(log: LogWriter) -> LogObserver | None:
        live = None
        if serve is not None:
            from spice.live import LiveObserver  # foxglove-sdk, only for a live view

            live = LiveObserver(serve, log.clock_origin_ns, scenario, omap)
        return observers(ScenePainter(log, scenario, omap) if scene else None, live)

    return attach


@contextlib.contextmanager
def _claim(final: Path) -> Iterator[None]:
    """Hold `final` for this process while it writes it: a second writer of the same path
    is refused (LogError naming the first's pid) instead of both finishing one file.

    The claim is a lock file beside it (`.NAME.lock`, holding the writer's pid), made
    exclusively; one whose process is gone (a killed run) is taken over.
    """
    lock = final.with_name(f".{final.name}.lock")
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            holder = _holder(lock)
            if holder is not None and holder != os.getpid() and _alive(holder):
                raise LogError(
                    f"{final}: another spice process (pid {holder}) is writing it; wait for it "
                    "to finish, or choose another name"
                ) from None
            lock.unlink(missing_ok=True)  # its writer is gone
            continue
        except OSError:
            yield  # no lock where the folder is missing or read-only: the writer says why
            return
        with os.fdopen(fd, "w") as f:
            f.write(str(os.getpid()))
        try:
            yield
        finally:
            lock.unlink(missing_ok=True)
        return
    raise LogError(f"{final}: cannot claim it for writing ({lock} keeps coming back)")


def _holder(lock: Path) -> int | None:
    try:
        return int(lock.read_text(encoding="ascii").strip())
    except (OSError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's live process
    return True

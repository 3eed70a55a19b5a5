"""Periodic snapshots of a run's folded state, so `spice state --at T` need not fold from 0.

Seeking folds the recorded events into the run's components. From the start,
that costs what came before T (about 1 s at the end of a 10-minute 50-carrier
run). The first seek in a log folds it once to its end and keeps the
components every `EVERY_S` seconds of run time; later seeks start from the
snapshot at or before T and fold only the events after it.

Snapshots are pickles of the components, so they live in a local cache that
only this machine's SPICE writes, never in the log itself (a log is shared
with others, and unpickling a stranger's file runs their code). A cache entry
is named by the SHA-256 of the log's bytes and a fingerprint of SPICE's own
source, so a changed log or changed reducers never meet an old snapshot.
`SPICE_CACHE_DIR` chooses the folder (default `$XDG_CACHE_HOME/spice` or
`~/.cache/spice`); set to an empty string it turns the cache off.
"""

from __future__ import annotations

import copyreg
import hashlib
import io
import os
import pickle
import tempfile
from bisect import bisect_left, bisect_right
from collections.abc import Callable
from functools import cache
from operator import attrgetter
from pathlib import Path
from types import MappingProxyType
from typing import Any

import zstandard

from spice.kernel.component import Component
from spice.kernel.config import RunConfig
from spice.kernel.fold import Projection
from spice.log import LogReader
from spice.runtime.assemble import System, assemble
from spice.runtime.recording import Recording

__all__ = ["EVERY_S", "Snapshots", "cache_dir", "fold_from_snapshots", "snapshots_of"]

#: Run time between snapshots.
EVERY_S = 30
_T_NS = attrgetter("t_ns")
_NS = 1_000_000_000
_FORMAT = 1


def cache_dir() -> Path | None:
    """The snapshot cache folder, or None when `SPICE_CACHE_DIR` is set empty."""
    chosen = os.environ.get("SPICE_CACHE_DIR")
    if chosen is not None:
        return Path(chosen) if chosen else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "spice"


@cache
def code_fingerprint() -> str:
    """SHA-256 over SPICE's Python sources: snapshots are only valid for the same reducers."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _read_only(mapping: dict[Any, Any]) -> MappingProxyType[Any, Any]:
    return MappingProxyType(mapping)


#: An attribute of a component whose pickle is larger than this may be a static part.
_LARGE = 16 * 1024

Part = tuple[int, str]
"""A static part: (index of the component, name of its attribute)."""


class _Pickler(pickle.Pickler):
    # Read-only mappings (frozen scenario parts) pickle as the mapping they wrap.
    dispatch_table = copyreg.dispatch_table.copy()
    dispatch_table[MappingProxyType] = lambda m: (_read_only, (dict(m),))

    def __init__(self, file: io.BytesIO, static: dict[int, Part]) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.static = static

    def persistent_id(self, obj: Any) -> Part | None:
        return self.static.get(id(obj))


class _Unpickler(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, fresh: list[Component]) -> None:
        super().__init__(file)
        self.fresh = fresh

    def persistent_load(self, pid: Any) -> Any:
        index, name = pid
        return getattr(self.fresh[index], name)


def _dump(obj: Any, static: dict[int, Part] | None = None) -> bytes:
    buffer = io.BytesIO()
    _Pickler(buffer, static or {}).dump(obj)
    return buffer.getvalue()


def _large_parts(components: list[Component]) -> dict[Part, str]:
    """Every large attribute of the components, with the SHA-256 of its pickle."""
    parts: dict[Part, str] = {}
    for i, component in enumerate(components):
        for name, value in sorted(vars(component).items()):
            data = _dump(value)
            if len(data) > _LARGE:
                parts[(i, name)] = hashlib.sha256(data).hexdigest()
    return parts


class Snapshots:
    """A run's components at `times` (each after every event before that time)."""

    def __init__(self, times: list[int], blobs: list[bytes]) -> None:
        self.times, self._blobs = times, blobs

    def before(self, until_ns: int, config: RunConfig) -> tuple[int, System] | None:
        """The latest snapshot at or before `until_ns`, unpickled: (its time, the system)."""
        i = bisect_right(self.times, until_ns) - 1
        if i < 0:
            return None
        raw = zstandard.ZstdDecompressor().decompress(self._blobs[i])
        fresh = assemble(config)
        # Our own cache only (see the module docstring), never a file from elsewhere.
        components: list[Component] = _Unpickler(io.BytesIO(raw), fresh.components).load()
        return self.times[i], fresh.with_components(components)

    @classmethod
    def take(cls, recording: Recording) -> Snapshots:
        """Fold the whole recording, keeping the components every `EVERY_S` seconds."""
        config = recording.config
        components = assemble(config).components
        parts = _large_parts(components)
        while True:
            static = {id(getattr(components[i], name)): (i, name) for i, name in parts}
            snapshots = cls._take(recording, components, static)
            after = _large_parts(components)
            changed = {p for p, digest in parts.items() if after.get(p) != digest}
            if not changed:
                return snapshots
            # A part the fold changed is state, not floor: take them again with it inside.
            parts = {p: d for p, d in parts.items() if p not in changed}
            components = assemble(config).components

    @classmethod
    def _take(
        cls, recording: Recording, components: list[Component], static: dict[int, Part]
    ) -> Snapshots:
        fold = Projection(components).fold
        compress = zstandard.ZstdCompressor(level=3).compress
        times: list[int] = []
        blobs: list[bytes] = []
        every = EVERY_S * _NS
        next_ns = every
        events, start = recording.events, 0
        while True:
            stop = bisect_left(events, next_ns, start, key=_T_NS)
            fold(events[start:stop])
            if stop == len(events):
                return cls(times, blobs)
            while events[stop].t_ns >= next_ns:  # a snapshot before every event past it
                times.append(next_ns)
                blobs.append(compress(_dump(components, static)))
                next_ns += every
            start = stop


def _entry(log: Path) -> Path | None:
    folder = cache_dir()
    if folder is None:
        return None
    digest = hashlib.sha256(log.read_bytes()).hexdigest()
    return folder / f"{digest}-{code_fingerprint()[:16]}.snapshots"


def snapshots_of(log: Path, load: Callable[[], Recording]) -> Snapshots | None:
    """The cached snapshots of `log`, taking them (with `load()`) when there are none yet.

    None when the cache is off or cannot be written.
    """
    entry = _entry(log)
    if entry is None:
        return None
    try:
        with entry.open("rb") as f:
            version, times, blobs = pickle.load(f)
        if version == _FORMAT:
            return Snapshots(times, blobs)
    except (OSError, pickle.UnpicklingError, EOFError, ValueError, TypeError):
        pass  # missing or unusable: take them anew
    snapshots = Snapshots.take(load())
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=entry.parent, delete=False) as out:
            pickle.dump((_FORMAT, snapshots.times, snapshots._blobs), out)
        os.replace(out.name, entry)
    except OSError:
        pass  # a read-only cache still gives this call its snapshots
    return snapshots


def fold_from_snapshots(
    log: Path, config: RunConfig, snapshots: Snapshots, until_ns: int
) -> System | None:
    """The system with every event before `until_ns` applied, from the nearest snapshot.

    None when no snapshot lies at or before `until_ns` (fold from the start instead).
    """
    found = snapshots.before(until_ns, config)
    if found is None:
        return None
    start_ns, system = found
    with LogReader(log) as reader:
        Projection(system.components).fold(reader.events(start_ns=start_ns, end_ns=until_ns))
    return system

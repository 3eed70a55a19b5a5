"""A run's own scenario, kept in its log: replay, plot and re-plan it anywhere.

A run of a scenario file (not a shipped one) names it by the path it was
given, often relative (`my_floor.toml`), which means nothing on another
machine or in another folder, and the file may have changed since. So the
log carries the scenario itself, in a metadata record `spice.scenario`: the
TOML, its floor map's YAML and image, and how they lie relative to each
other. Reading a log, `scenario_path` gives the scenario to rebuild the run
from: the record's files, written once under SPICE's cache folder (by their
SHA-256), or the name the config gives where there is no record.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path, PurePosixPath

from spice.errors import ConfigError
from spice.floor._yaml import parse_flat_yaml
from spice.scenario.model import Scenario

__all__ = ["RECORD", "embed", "scenario_path"]

#: The metadata record holding a run's scenario files.
RECORD = "spice.scenario"
_SHIPPED = Path(__file__).resolve().parent.parent / "data"


def embed(scenario: Scenario) -> dict[str, str] | None:
    """The `spice.scenario` record of a scenario file's run (None for a shipped scenario:
    every installation has it)."""
    source = scenario.source.resolve() if scenario.source else None
    if source is None or source.is_relative_to(_SHIPPED):
        return None
    floor = scenario.floor.resolve()
    fields = parse_flat_yaml(floor, floor.read_text(encoding="utf-8"))
    image = floor.parent / str(fields["image"])
    files = {
        "scenario": source,
        "floor": floor,
        "image": image,
    }
    record = {
        "name": source.name,
        "floor_from_scenario": os.path.relpath(floor, source.parent),
        "image_from_floor": os.path.relpath(image, floor.parent),
    }
    for key, path in files.items():
        record[key] = base64.b64encode(path.read_bytes()).decode("ascii")
    record["sha256"] = hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()
    return record


def scenario_path(config_scenario: str, metadata: Mapping[str, Mapping[str, str]]) -> str:
    """The scenario a logged run is rebuilt from: its embedded copy, else `config_scenario`."""
    record = metadata.get(RECORD)
    if not record:
        return config_scenario
    try:
        return str(_materialise(record))
    except (KeyError, ValueError, OSError) as err:
        raise ConfigError(f"the log's {RECORD} record cannot be read back: {err}") from err


def _materialise(record: Mapping[str, str]) -> Path:
    """The record's files under the cache, laid out as they were; the scenario's path."""
    floor_rel = PurePosixPath(record["floor_from_scenario"].replace(os.sep, "/"))
    image_rel = PurePosixPath(record["image_from_floor"].replace(os.sep, "/"))
    up = sum(part == ".." for part in floor_rel.parts)  # how far above the scenario its map is
    root = _cache() / record["sha256"]
    scenario_dir = root.joinpath(*(f"d{i}" for i in range(up)))
    scenario = scenario_dir / record["name"]
    floor = Path(os.path.normpath(scenario_dir / floor_rel))
    image = Path(os.path.normpath(floor.parent / image_rel))
    for path in (scenario, floor, image):
        if root not in path.parents:
            raise ValueError(f"{path} lies outside the record's folder")
    for key, path in (("scenario", scenario), ("floor", floor), ("image", image)):
        data = base64.b64decode(record[key], validate=True)
        if path.exists() and path.read_bytes() == data:
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
        partial.write_bytes(data)
        os.replace(partial, path)  # whole or not there, if two readers race
    return scenario


def _cache() -> Path:
    """SPICE's cache folder, as the snapshots' (`SPICE_CACHE_DIR`, else
    `$XDG_CACHE_HOME/spice` or `~/.cache/spice`); with caching off (`SPICE_CACHE_DIR`
    empty) the system's temporary folder, since the files must exist to be read."""
    chosen = os.environ.get("SPICE_CACHE_DIR")
    if chosen:
        return Path(chosen) / "scenarios"
    if chosen is not None:
        return Path(tempfile.gettempdir()) / "spice-scenarios"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "spice" / "scenarios"

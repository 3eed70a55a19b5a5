"""What an import's log says about the run: its `RunStarted`, `spice.run` and records.

The import itself (`spice.ros2._run`) decides the window, the carriers and
t0; this module turns them into the header event, the `spice.run` metadata
and the `spice.import` and `spice.ros2.types` metadata records (the fields
are listed in `spice.ros2.importer`). Nothing here reads the wall clock: the
same bag gives the same log.
"""

from __future__ import annotations

import json
import platform
from collections.abc import Mapping
from datetime import UTC, datetime
from functools import cache
from pathlib import Path

from spice import __version__
from spice.events import RunStarted, Version
from spice.kernel.config import RunConfig
from spice.kernel.strategies import strategy_names
from spice.log import RunMetadata
from spice.ros2.bag import Bag
from spice.ros2.definitions import BagTypes
from spice.ros2.report import ImportReport
from spice.ros2.states import CARRIER

__all__ = [
    "created_at",
    "import_record",
    "recorded_strategy",
    "run_header",
    "run_metadata",
    "types_record",
]

_NS = 1_000_000_000


def recorded_strategy(bag: Bag) -> str:
    """The strategy a bag names (`spice export` writes `spice.strategy`), else `unknown`."""
    named = bag.custom_data.get("spice.strategy", "")
    return named if named in strategy_names() else "unknown"


def run_header(
    bag: Bag, *, strategy: str, last_s: float | None, carriers: int, duration_ns: int
) -> RunStarted:
    """The `RunStarted` at time 0 of an import of `bag` with `carriers` over `duration_ns`."""
    config = RunConfig(
        scenario="lab",
        strategy=strategy,
        carriers=carriers,
        duration_s=duration_ns / _NS,
        seed=0,
    )
    return RunStarted(
        t_ns=0,
        source="import",
        run_id=_run_id(bag, last_s),
        scenario="lab",
        floor=str(_lab_floor()),
        strategy=strategy,
        queues=config.queues if strategy != "unknown" else "",
        allocator="nearest",
        carriers=carriers,
        seed=0,
        duration_ns=duration_ns,
        config=config.canonical(),
        versions=(
            Version(name="spice", version=__version__),
            Version(name="python", version=platform.python_version()),
            Version(name="rosbags", version=_rosbags_version()),
        ),
    )


def run_metadata(
    bag: Bag,
    header: RunStarted,
    *,
    kinds: Mapping[str, str],
    wanted: set[str] | None,
    last_s: float | None,
    t0: int,
    start: int,
) -> RunMetadata:
    """The `spice.run` metadata: `header`'s settings, where the run came from, the window.

    `kinds` is every agent's kind, `wanted` the carriers `--robots` keeps (None: all),
    `t0` the bag time of run time 0 and `start` the bag time the window starts at.
    """
    agents = sorted(a for a in kinds if wanted is None or kinds[a] != CARRIER or a in wanted)
    return RunMetadata(
        run_id=header.run_id,
        origin="real",
        imported_from=str(bag.path.resolve()),
        t0_unix_ns=t0,
        window="whole bag" if last_s is None else f"last {last_s:g} s",
        window_start_ns=start - t0,
        robots="" if wanted is None else ",".join(sorted(wanted)),
        storage=bag.storage,
        scenario=header.scenario,
        strategy=header.strategy,
        queues=header.queues,
        allocator=header.allocator,
        carriers=header.carriers,
        seed=0,
        duration_s=header.duration_ns / _NS,
        inputs=("tf", *agents),
        config=header.config,
        spice_version=__version__,
        created_at=created_at(t0),
        clock_origin_ns=t0,
    )


def import_record(report: ImportReport) -> dict[str, str]:
    """The `spice.import` metadata record: the per-topic counts, unknown types and states, notes."""
    return {
        "topics": report.as_json(),
        "unknown_types": json.dumps(report.unknown_types, sort_keys=True),
        "unknown_states": json.dumps(dict(sorted(report.unknown_states.items()))),
        "notes": json.dumps(report.notes),
    }


def types_record(types: BagTypes, msgtypes: set[str]) -> dict[str, str]:
    """The `spice.ros2.types` record: the `.msg` definition of each type kept raw."""
    out: dict[str, str] = {}
    for msgtype in sorted(msgtypes):
        try:
            out[msgtype] = types.store.generate_msgdef(msgtype, ros_version=2)[0]
        except Exception:  # a type the store cannot describe: its bytes stay as they are
            continue
    return out


def created_at(t0_unix_ns: int) -> str:
    """The recording's start as an ISO 8601 UTC time, for the `created_at` metadata."""
    return datetime.fromtimestamp(t0_unix_ns // _NS, UTC).isoformat(timespec="seconds")


def _run_id(bag: Bag, last_s: float | None) -> str:
    name = bag.path.resolve().name.removesuffix(".db3").removesuffix(".mcap")
    suffix = "" if last_s is None else f"-last{last_s:g}"
    return f"real-{name}{suffix}"


@cache
def _lab_floor() -> Path:
    """The floor map of the shipped lab scenario, read from its TOML without loading the map
    (`load_scenario` validates the whole floor, most of a short import's time)."""
    import tomllib

    import spice

    path = Path(spice.__file__).parent / "data" / "scenarios" / "lab.toml"
    floor: str = tomllib.loads(path.read_text())["floor"]
    return (path.parent / floor).resolve()


def _rosbags_version() -> str:
    from importlib.metadata import version

    return version("rosbags")

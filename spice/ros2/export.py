"""Write a run log as a ROS 2 bag (rosbag2, MCAP storage, CDR): `spice export --rosbag2`.

The bag holds what the PolyBot stack published in the lab
(`spice.ros2.export_events` has the table), plus the floor and the
workstations: `/map` (`nav_msgs/msg/OccupancyGrid`) and `/tf_static` (each
workstation a frame under `map`), both transient local so a late subscriber
(RViz) still gets them, and what only a simulated run knows (contacts, faults
and the operator's rescues, the planners' refusals) on SPICE's own topics
(`spice.ros2.sim_topics`). Every message type's definition is embedded in the
MCAP file's schemas, the `spice_msgs` and `spice_sim_msgs` ones included, so
`ros2 bag play` and `spice import` need nothing else.

Bag time is the run clock plus the run's clock origin (its wall-clock start,
`clock_origin_ns`, or `created_at` in a log older than origins; 0 if it has
neither), the log's own log times: a bag starts where its run
started, and the same log always gives the same bag, byte for byte. The bag
is written to a temporary folder next to the target and renamed at the end,
so the target never holds half a bag.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any, Literal

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime as _T
from rosbags.rosbag2 import StoragePlugin, Writer

from spice.errors import ConfigError, UsageError
from spice.events import Event, RunEnded, RunStarted, event_type
from spice.log import RUN, LogReader
from spice.progress import progress as progress_bar
from spice.ros2 import export_messages as m
from spice.ros2.export_events import Message, Translator
from spice.ros2.types import typestore
from spice.scenario import Scenario, load_scenario

__all__ = ["ExportReport", "export_rosbag2"]

#: rosbag2 metadata version: 8 is the older of the two rosbags writes.
BAG_VERSION: Literal[8] = 8
_LATCHED = frozenset({"/map", "/tf_static"})
_EPOCH = datetime(1970, 1, 1, tzinfo=UTC)


def _qos(latched: bool, depth: int) -> Qos:
    """Reliable QoS; latched topics transient local with depth 1, as map_server and tf do."""
    zero = _T(0, 0)  # RMW_DURATION_UNSPECIFIED: the middleware's default (no deadline)
    return Qos(
        QosHistory.KEEP_LAST,
        1 if latched else depth,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        zero,
        zero,
        QosLiveliness.AUTOMATIC,
        zero,
        False,
    )


@dataclass
class ExportReport:
    """What an export wrote and what it could not."""

    bag: Path
    topics: dict[str, int] = field(default_factory=dict)
    """Messages per topic, in the order the topics first appear."""
    not_exported: dict[str, int] = field(default_factory=dict)
    """Event type -> events that have no message in the real recordings."""
    lost_fields: dict[str, int] = field(default_factory=dict)
    """`Type.field` -> events whose value the message has no field for."""
    wrapped_task_ids: int = 0
    """Tasks whose id did not fit TaskData's uint8 (sent modulo 256)."""
    scenario: str | None = None
    """The scenario whose floor and workstations are in `/map` and `/tf_static`; None if
    the run names no scenario this installation has."""
    clean: bool = True
    end_reason: str = ""

    @property
    def messages(self) -> int:
        """Messages written."""
        return sum(self.topics.values())


def export_rosbag2(
    log_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    progress: bool = False,
) -> ExportReport:
    """Write the run log at `log_path` as a rosbag2 folder `out`; see the module docstring.

    An existing `out` is a UsageError unless `overwrite`, and even then only a
    rosbag2 folder (one with `metadata.yaml`) or an empty folder is replaced.
    """
    target = Path(out)
    _check_target(target, overwrite)
    report = ExportReport(target)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        staged = tmp / target.name
        with LogReader(log_path) as log:
            _write(log, staged, report, progress)
        _replace(staged, target, tmp / "replaced")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return report


def _replace(staged: Path, target: Path, old: Path) -> None:
    """Move `staged` to `target`; an existing `target` goes to `old` (back, if that fails)."""
    if not target.exists():
        staged.rename(target)
        return
    target.rename(old)
    try:
        staged.rename(target)
    except OSError:
        old.rename(target)
        raise


def _check_target(target: Path, overwrite: bool) -> None:
    if not target.parent.is_dir():
        raise UsageError(f"--rosbag2 {target}: the folder {target.parent} does not exist")
    if not target.exists() and not target.is_symlink():
        return
    if not overwrite:
        raise UsageError(f"--rosbag2 {target}: already exists; give --force to replace it")
    if not target.is_dir() or target.is_symlink():
        raise UsageError(f"--rosbag2 {target}: is not a folder; refusing to replace it")
    if not (target / "metadata.yaml").is_file() and any(target.iterdir()):
        raise UsageError(
            f"--rosbag2 {target}: is a folder but not a rosbag2 bag (no metadata.yaml); "
            "refusing to replace it even with --force"
        )


def _write(log: LogReader, bag: Path, report: ExportReport, progress: bool) -> None:
    meta = log.metadata().get(RUN, {})  # as recorded: copied into the bag verbatim
    base = log.clock_origin_ns or _start_ns(meta.get("created_at", ""))
    total = sum(n for topic, n in log.topics().items() if event_type(topic) is not None)
    events: Iterator[Event] = progress_bar(
        log.events(), total=total, desc="export", unit="event", file=sys.stderr,
        disable=not progress, leave=False,
    )  # fmt: skip
    writer = Writer(bag, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    for key in ("run_id", "strategy", "carriers", "seed", "config"):
        if key in meta:
            writer.set_custom_data(f"spice.{key}", meta[key])
    writer.set_custom_data("spice.exported_from", str(log.path))
    writer.open()
    sink = _Sink(writer, report)
    try:
        translator = Translator(base)
        end_ns = 0
        for event in events:
            if isinstance(event, RunStarted):
                scenario = _scenario(event)
                if scenario is not None:
                    report.scenario = scenario.name
                    translator.kinds.update(_kinds(scenario))
                    sink.put(_floor(base + event.t_ns, scenario))
            for message in translator.messages(event):
                sink.put(message)
            end_ns = event.t_ns
            if isinstance(event, RunEnded):
                break  # anything after the end (none in a clean log) is not part of the run
        for message in translator.closing(end_ns):
            sink.put(message)
    except BaseException:
        writer.abort()
        raise
    writer.close()
    report.not_exported = dict(sorted(translator.not_exported.items()))
    report.lost_fields = dict(sorted(translator.lost_fields.items()))
    report.wrapped_task_ids = translator.wrapped_task_ids
    report.clean = log.report.clean
    report.end_reason = log.report.end_reason


class _Sink:
    """Serializes messages into the bag, adding each topic's connection when it first appears."""

    def __init__(self, writer: Writer, report: ExportReport) -> None:
        self.writer = writer
        self.report = report
        self.store = typestore()
        self.connections: dict[str, Any] = {}
        self.counts: Counter[str] = Counter()

    def put(self, messages: Message | list[Message]) -> None:
        for message in messages if isinstance(messages, list) else [messages]:
            connection = self.connections.get(message.topic)
            if connection is None:
                depth = 100 if message.topic == "/tf" else 10
                connection = self.connections[message.topic] = self.writer.add_connection(
                    message.topic,
                    message.msgtype,
                    typestore=self.store,
                    offered_qos_profiles=[_qos(message.topic in _LATCHED, depth)],
                )
            data = self.store.serialize_cdr(message.body, message.msgtype)
            self.writer.write(connection, message.t_ns, data)
            self.report.topics[message.topic] = self.report.topics.get(message.topic, 0) + 1


def _start_ns(created_at: str) -> int:
    """The run's wall-clock start in ns since the epoch (UTC if no zone); 0 if the log does
    not say."""
    try:
        start = datetime.fromisoformat(created_at)
    except ValueError:
        return 0
    if start.tzinfo is None:
        start = start.replace(tzinfo=UTC)
    return (start - _EPOCH) // timedelta(microseconds=1) * 1000


def _scenario(header: RunStarted) -> Scenario | None:
    """The run's scenario, or None where this installation does not have it."""
    try:
        name = json.loads(header.config).get("scenario", header.scenario)
        return load_scenario(name)
    except (ConfigError, ValueError, AttributeError, TypeError):
        return None


def _kinds(scenario: Scenario) -> dict[str, str]:
    return {ws.id: ws.type for ws in scenario.workstations}


def _floor(t_ns: int, scenario: Scenario) -> list[Message]:
    """`/map` and `/tf_static` (the workstations as frames) of a scenario, at bag time `t_ns`."""
    omap = scenario.floor_map()
    grid = m.occupancy_grid(t_ns, omap.data, omap.resolution, omap.origin)
    frames = [(ws.id, ws.x, ws.y, ws.heading) for ws in scenario.workstations]
    static = m.tf_message(t_ns, frames)
    return [
        Message("/map", "nav_msgs/msg/OccupancyGrid", t_ns, grid),
        Message("/tf_static", "tf2_msgs/msg/TFMessage", t_ns, static),
    ]

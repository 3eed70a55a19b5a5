"""One import, step by step: the control topics first, then every other message in order.

The control topics (state transitions and task data, a few messages per
second) are read first and whole, because which workstation a carrier was at
needs the whole sequence (`spice.ros2.control`). The rest (tf, plans,
costmaps, everything kept raw) is then streamed once in bag order and merged
with the control events by time, control events first at equal times. What
the log says about the run (its header and metadata) is `spice.ros2._run_metadata`.
"""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path

import msgspec

from spice.errors import ConfigError, UsageError
from spice.events import (
    CarrierArrived,
    CarrierCalled,
    Event,
    RecordedTaskData,
    RecordedTransition,
    RunEnded,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
)
from spice.kernel.strategies import strategy, strategy_names
from spice.log import LogWriter
from spice.ros2._run_metadata import (
    import_record,
    recorded_strategy,
    run_header,
    run_metadata,
    types_record,
)
from spice.ros2._stream import Stream
from spice.ros2.bag import Bag
from spice.ros2.control import Control, ControlMessage, build_control, has_control_fields
from spice.ros2.definitions import bag_types
from spice.ros2.markers import standard_markers
from spice.ros2.report import ImportReport, TopicCounts
from spice.ros2.sim_topics import ROLES as SIM_ROLES
from spice.ros2.states import CARRIER
from spice.ros2.tf import base_robot, decode_tf, standard_tf
from spice.runtime.record import record
from spice.scenario import Scenario, load_scenario

__all__ = ["ImportRun"]

_NS = 1_000_000_000
_TF = "tf2_msgs/msg/TFMessage"
_MARKERS = "visualization_msgs/msg/MarkerArray"
_CARRIER_EVENTS = (
    CarrierArrived,
    CarrierCalled,
    TaskAssigned,
    TaskCompleted,
    TaskAborted,
    RecordedTaskData,
)


class ImportRun:
    """The state of one import: the bag, its type store, the counts and the agents."""

    def __init__(
        self,
        bag: Bag,
        *,
        robots: Collection[str] | None,
        last_s: float | None,
        strategy: str | None,
    ) -> None:
        self.bag = bag
        self.types = bag_types((t.msgtype, t.definition_format, t.definition) for t in bag.topics)
        self.strategy = strategy or recorded_strategy(bag)
        self.last_s = last_s
        self.counts = [TopicCounts(t.msgtype, declared=t.declared) for t in bag.topics]
        self.roles = [self._role(i) for i in range(len(bag.topics))]
        self.report = ImportReport(bag.path, Path(), bag.storage, notes=[*bag.notes])
        self.report.notes += self.types.notes
        for i, t in enumerate(bag.topics):
            if self.roles[i] == "unknown":
                self.report.unknown_types[t.name] = t.msgtype
        self.wanted = None if robots is None else {r.strip() for r in robots if r.strip()}
        self.kinds: dict[str, str] = {}
        self.raw_types: set[str] = set()

    def _role(self, i: int) -> str:
        topic = self.bag.topics[i]
        if not self.types.knows(topic.msgtype):
            return "unknown"
        if topic.msgtype == "spice_msgs/msg/RobotStateTransition":
            return "state"
        if topic.msgtype == "spice_msgs/msg/TaskData":
            return "task"
        if topic.msgtype == _TF:
            return "tf_static" if topic.name.rstrip("/").endswith("tf_static") else "tf"
        if topic.msgtype == _MARKERS and topic.name.rstrip("/").endswith("planned_paths"):
            return "paths"
        return SIM_ROLES.get(topic.msgtype, "raw")  # SPICE's own topics, where a bag has them

    # -- the control topics --------------------------------------------------

    def _control(self) -> tuple[Control, list[int], list[tuple[int, int, bytes]]]:
        """Pass 1: the control events, each control message's topic, and the messages of
        the control topics and of `/tf_static` that are not control events (undecodable
        ones, the static frames) as (bag time, topic, bytes)."""
        roles = self.roles
        wanted = [i for i, r in enumerate(roles) if r in ("state", "task", "tf_static")]
        store, topics = self.types.store, self.bag.topics
        messages: list[ControlMessage] = []
        topic_of: list[int] = []
        others: list[tuple[int, int, bytes]] = []
        for i, t, data in self.bag.messages(wanted) if wanted else ():
            if roles[i] == "tf_static":
                others.append((t, i, data))
                continue
            try:
                body = store.deserialize_cdr(data, topics[i].msgtype)
            except Exception:  # rosbags' SerdeError and whatever the bytes make it raise
                others.append((t, i, data))
                continue
            if not has_control_fields(body, roles[i] == "task"):
                others.append((t, i, data))  # another definition of the type: kept raw
                continue
            messages.append(
                ControlMessage(t, len(topic_of), topics[i].name, body, roles[i] == "task")
            )
            topic_of.append(i)
        return build_control(messages), topic_of, others

    def _carriers(self, control: Control) -> list[str]:
        seen = [a for a, k in control.kinds.items() if k == CARRIER]
        if self.wanted is None:
            return seen
        by_name = {a.lower(): a for a in seen}
        missing = sorted(r for r in self.wanted if r.lower() not in by_name and seen)
        if missing:
            raise UsageError(
                f"--robots: {', '.join(missing)} not in the bag; its carriers are "
                f"{', '.join(sorted(seen))}"
            )
        self.wanted = {by_name.get(r.lower(), r) for r in self.wanted}
        return [a for a in seen if a in self.wanted]

    def _excluded(self, event: Event) -> bool:
        """Whether an event belongs to a carrier `--robots` leaves out."""
        if self.wanted is None:
            return False
        owner = getattr(event, "carrier", None)
        if isinstance(event, RecordedTransition | StateChanged):
            owner = event.source if self.kinds.get(event.source) == CARRIER else None
        elif not isinstance(event, _CARRIER_EVENTS):
            owner = None
        return owner is not None and owner not in self.wanted

    def _keep(self, control: Control, start: int) -> set[int]:
        """The control messages to keep: those in the window, and the carry-in before it."""
        latest_state: dict[str, int] = {}
        task: dict[str, int | None] = {}
        called: dict[str, int | None] = {}
        inside: set[int] = set()
        for t, index, e in control.events:
            if self._excluded(e):
                continue
            if t >= start:
                inside.add(index)
            elif isinstance(e, StateChanged):
                latest_state[e.source] = index
            elif isinstance(e, TaskAssigned):
                task[e.carrier] = index
            elif isinstance(e, TaskCompleted | TaskAborted):
                task[e.carrier] = None
            elif isinstance(e, CarrierCalled):
                called[e.carrier] = index
            elif isinstance(e, CarrierArrived) and e.at == "exit":
                called[e.carrier] = None
        carry = set(latest_state.values()) | {i for i in task.values() if i is not None}
        return inside | carry | {i for i in called.values() if i is not None}

    # -- writing ---------------------------------------------------------------

    def write(
        self, out: Path, *, overwrite: bool, progress: bool, scene: bool = True
    ) -> ImportReport:
        """Read the bag, write the log `out` (with its viewer channels unless `scene` is
        False), and return what became of every message."""
        report = self.report
        report.out = out
        control, topic_of, others = self._control()
        self.kinds = dict(control.kinds)
        report.unknown_states = control.unknown_states
        carriers = self._carriers(control)
        span = self.bag.span()
        first, last = span if span is not None else (0, 0)
        start = first if self.last_s is None else max(first, last - round(self.last_s * _NS))
        keep = self._keep(control, start)
        events = [(t, e) for t, i, e in control.events if i in keep and not self._excluded(e)]
        kept_messages = {i for t, i, e in control.events if i in keep and not self._excluded(e)}
        for n, i in enumerate(topic_of):
            if n in kept_messages:
                self.counts[i].mapped += 1
            else:
                self.counts[i].skipped += 1
        statics = [(t, i, d) for t, i, d in others if self.roles[i] == "tf_static"]
        bad = [(t, i, d) for t, i, d in others if self.roles[i] != "tf_static" and t >= start]
        for t, i, _ in others:
            if self.roles[i] != "tf_static" and t < start:
                self.counts[i].skipped += 1
        t0 = min([start, *(t for t, _ in events[:1]), *(t for t, _, _ in statics[:1])])
        if not carriers:
            carriers = self._tf_robots()
        report.carriers = tuple(carriers)
        report.workstations = tuple(a for a, k in self.kinds.items() if k != CARRIER)
        report.window_s = ((start - t0) / _NS, (last - t0) / _NS)
        header = run_header(
            self.bag,
            strategy=self.strategy,
            last_s=self.last_s,
            carriers=len(carriers),
            duration_ns=last - start,
        )
        metadata = run_metadata(
            self.bag,
            header,
            kinds=self.kinds,
            wanted=self.wanted,
            last_s=self.last_s,
            t0=t0,
            start=start,
        )

        def run(log: LogWriter) -> int:
            log.write(header)
            stream = Stream(
                log,
                self.bag,
                self.types.store,
                self.roles,
                self.counts,
                t0=t0,
                kinds=self.kinds,
                wanted=self.wanted,
                fast_tf=standard_tf(self.types.store),
                fast_markers=standard_markers(self.types.store),
                planner=self._planner(),
            )
            pending: list[Event] = [_at(e, t - t0) for t, e in events]
            for t, i, data in statics:
                readable = stream.load_static(data)
                self.counts[i].raw += readable
                self.counts[i].unreadable += not readable
                reason = "unmapped" if readable else "undecodable"
                pending.append(stream.raw(t - t0, i, data, reason))
            for t, i, data in bad:
                self.counts[i].unreadable += 1
                pending.append(stream.raw(t - t0, i, data, "undecodable"))
            pending.sort(key=lambda e: e.t_ns)  # stable: control order kept at equal times
            stream.run(pending, start, progress=progress)
            log.write(RunEnded(t_ns=last - t0, source="import", reason="completed", detail=""))
            report.events = log.event_count
            self._finish_report()
            raw_types.update(stream.raw_types)
            return last - t0

        raw_types: set[str] = set()
        # Chunks of 10 s of bag time: an import is redone, not resumed, so fewer, larger
        # chunks (each with its indexes) cost less than the 1 s a live run needs. An
        # import's log has no wall time: the same bag gives the same log.
        record(
            out,
            metadata,
            run,
            overwrite=overwrite,
            records=lambda: {
                "spice.import": import_record(report),
                "spice.ros2.types": types_record(self.types, raw_types),
            },
            timed=False,
            scene=scene,
            scenario=_floor_of(header.scenario),
        )
        return report

    def _planner(self) -> str:
        """The planner the recorded plans are said to come from: the strategy's own."""
        if self.strategy not in strategy_names():
            return "recorded"
        return strategy(self.strategy).planner

    def _finish_report(self) -> None:
        topics = self.report.topics
        for topic, counts in zip(self.bag.topics, self.counts, strict=True):
            name = topic.name if topic.name not in topics else f"{topic.name} [{topic.msgtype}]"
            topics[name] = counts

    def _tf_robots(self) -> list[str]:
        """Carriers from the base frames on `/tf`, for a bag without control topics."""
        found: dict[str, None] = {}
        wanted = [i for i, r in enumerate(self.roles) if r == "tf"]
        for _, _, data in self.bag.messages(wanted) if wanted else ():
            try:
                transforms = decode_tf(data)
            except ValueError:
                continue
            for tf in transforms:
                robot = base_robot(tf[1])
                if robot is not None and (self.wanted is None or robot in self.wanted):
                    found.setdefault(robot)
        return list(found)


def _at(event: Event, t_ns: int) -> Event:
    return msgspec.structs.replace(event, t_ns=t_ns)


def _floor_of(name: str) -> Scenario | None:
    """The scenario an imported run names, for its viewer channels' floor (None: unknown)."""
    try:
        return load_scenario(name)
    except ConfigError:
        return None

"""`spice import`: a ROS 2 recording of the PolyBot lab as a SPICE run log.

`import_bag(bag, out)` reads a rosbag2 bag (sqlite3 `.db3` as Humble records,
or MCAP storage; `spice.ros2.bag` also reads one without `metadata.yaml` or
cut short) and writes one MCAP log that every other command accepts. Types
are deserialized with the bag's own type store (`spice.ros2.definitions`: the
bag's definitions first, then `spice_msgs` from `spice.ros2.types`).

What the log holds (times: bag time minus `t0_unix_ns`, integer ns):

- `RunStarted` at 0 and `RunEnded` (`completed`) at the bag's last message;
  source `import`.
- every `spice_msgs/msg/RobotStateTransition` (`/<agent>/...` topics): a
  `RecordedTransition` (the message as it was) and a `StateChanged` with
  SPICE's state names (`spice.ros2.states`); source: the agent.
- every `spice_msgs/msg/TaskData` (`/task_data`): a `RecordedTaskData` and
  `TaskAssigned`, `CarrierCalled`, `TaskCompleted` or `TaskAborted`
  (`spice.ros2.control`); source `task_data`.
- from both, a carrier's visits matched with the workstations' cycles:
  `CarrierArrived`, `ProcessingStarted`, `ProcessingDone`; source `import`.
- before an agent's first event, `Registered` (`kind`: `carrier` or the
  workstation type of its `RobotType`); source `import`.
- `/tf`, a robot's base frame: `Pose` (`spice.ros2.tf`; `v` and `omega` stay
  0, a transform has no velocity), and before a carrier's first pose a
  `CarrierJoined` at it; sources `tf` and `import`.
- `/planned_paths`: `PlanEmitted` per changed plan (`spice.ros2.paths`);
  source `planned_paths`.
- SPICE's own `spice_sim_msgs` (`spice.ros2.sim_topics`), which only a bag of
  `spice export` has, found by type: `Contact` (`/spice/contacts`) a `Contact`,
  `PlanFailed` (`/spice/plan_failed`) a `PlanFailed`, `Fault` (`/spice/faults`)
  a `FaultInjected`, and with `has_pose` (the operator's lift) the `Pose` it set
  right after it; sources as the message names them (`sim`, `operator`, the
  planner), so the error taxonomy reads them as it read the simulated run. The
  lift's own `/tf` (same carrier, same time, next) maps to nothing: the `Fault`
  gave the pose. `--robots` skips those about a carrier it leaves out. A real
  recording has none of these topics and imports without them.
- everything else (`/tf_static`, costmaps, `/system_performance`, `/clock`,
  `nav_msgs/msg/Path` plans such as the `/<carrier>/plan` that `spice export`
  writes beside `/planned_paths` (the same plans again: mapping both would
  emit each twice), types without a definition, a `/tf` message with frames besides the
  robots', undecodable messages): `RawMessage` with topic, type, CDR bytes
  and why; source `rosbag2`. `/tf_static` is kept whole (it is the floor's
  frames) whatever the window.

No message is dropped unseen: each is counted as mapped, kept raw,
unreadable (kept raw as `undecodable`) or skipped on request, per topic
(`ImportReport`), and a cut bag's losses are counted against its metadata.

The window: the whole bag by default. With `last_s` the log keeps the
messages of the last `last_s` seconds before the bag's last message, plus the
control messages that set the state at the window's start (each agent's
latest transition, each carrier's task and call still open): so the metrics
of the window are those of the whole bag over the same window. `--robots`
keeps only the named carriers (workstations are always kept).

Metadata record `spice.run`: `run_id` (`real-<bag name>`, `-last<L>` with a
window), `origin=real`, `imported_from` (the bag's absolute path),
`t0_unix_ns` (bag time of run time 0), `inputs` (`tf` and every agent with
state reports: the robots' poses and state reports), `scenario=lab`,
`strategy` (`--strategy`, else the `spice.strategy` of the bag's custom data, as
`spice export` writes it, else `unknown`), `queues`, `allocator=nearest`
(report 4.4.3), `carriers`, `seed=0`, `duration_s` (the window), `config`
(a `RunConfig` as canonical JSON), `created_at` (t0 as a UTC time),
`window`, `robots`, `storage`, `spice_version`. Record `spice.import`: the
per-topic counts as JSON (`topics`), `unknown_types`, `notes`. Record
`spice.ros2.types`: the `.msg` definition of every type kept raw that the
store knows, so the raw bytes can be decoded or written back to a bag.
"""

from __future__ import annotations

import os
from collections.abc import Collection
from pathlib import Path

from spice.errors import UsageError
from spice.kernel.strategies import strategy as registered
from spice.ros2._run import ImportRun
from spice.ros2.bag import open_bag
from spice.ros2.errors import BagError
from spice.ros2.report import ImportReport

__all__ = ["STATE_TYPE", "TASK_TYPE", "import_bag"]

STATE_TYPE = "spice_msgs/msg/RobotStateTransition"
TASK_TYPE = "spice_msgs/msg/TaskData"
_NS = 1_000_000_000


def import_bag(
    bag: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    robots: Collection[str] | None = None,
    last_s: float | None = None,
    strategy: str | None = None,
    overwrite: bool = False,
    progress: bool = False,
    scene: bool = True,
) -> ImportReport:
    """Import the recording at `bag` into the log `out` (with the viewer channels of
    `spice.scene` unless `scene` is False); see the module docstring.

    Raises BagError when the path is no bag or nothing in it could be imported.
    """
    if strategy is not None:
        registered(strategy)  # UsageError naming the known ones
    if last_s is not None and not last_s > 0:
        raise UsageError(f"--last {last_s}: expected a window of more than 0 seconds")
    with open_bag(Path(bag)) as opened:
        run = ImportRun(opened, robots=robots, last_s=last_s, strategy=strategy)
        report = run.write(Path(out), overwrite=overwrite, progress=progress, scene=scene)
    if report.events <= 2:  # the header and the end alone
        Path(out).unlink(missing_ok=True)
        raise BagError(f"{bag}: nothing could be imported: {_why(report)}")
    return report


def _why(report: ImportReport) -> str:
    totals = report.totals()
    if not report.topics or totals.read == 0:
        return "the bag holds no readable messages" + (
            f" ({'; '.join(report.notes)})" if report.notes else ""
        )
    return f"all {totals.read} messages were skipped by --robots or --last"

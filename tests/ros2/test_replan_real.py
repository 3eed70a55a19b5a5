"""`spice replan IMPORTED.mcap --strategy S`: a real run's carriers and joins re-run in the
simulator; the imported run here is a log of the importer's event types."""

from __future__ import annotations

import json
import math
from pathlib import Path

import msgspec
import pytest

from spice.errors import UsageError
from spice.events import (
    CarrierJoined,
    Event,
    Pose,
    RecordedTransition,
    StateChanged,
    TaskAssigned,
    TaskCompleted,
)
from spice.log import LogReader, LogWriter, read_events
from spice.runtime.replan import replan_log
from spice.runtime.replay import load_recording, replay
from spice.runtime.simulation import RunConfig, simulate

_MS = 1_000_000
#: The recording's clock is not the simulator's: every time is 37 ms off a control period.
_SKEW = 37 * _MS
RENAME = {"polybot01": "polybot04", "polybot02": "polybot05", "polybot03": "polybot07"}


def as_imported(source: Path, path: Path, rename: dict[str, str], off_floor: str = "") -> Path:
    """A log as `spice import` would write it for a recording of the run at `source`.

    The robots' transitions (as recorded and as `StateChanged`), poses and task
    milestones, renamed carriers, times skewed; `off_floor` has its poses moved
    outside the room.
    """

    def name(agent: str) -> str:
        return rename.get(agent, agent)

    events: list[Event] = []
    for e in read_events(source):
        t = e.t_ns + _SKEW
        if isinstance(e, StateChanged):
            agent = name(e.source)
            kind = 3 if agent.endswith("_cell") else 5
            topic = f"/{agent}/robot_state_transition_event"
            events.append(
                RecordedTransition(t_ns=t, source=agent, ros_topic=topic, agent=agent,
                                   robot_type=kind, old_state=1, old_internal=e.old,
                                   new_state=1, new_internal=e.new)
            )  # fmt: skip
            events.append(msgspec.structs.replace(e, t_ns=t, source=agent))
        elif isinstance(e, Pose) and e.source == "sim":
            x = -5.0 if name(e.carrier) == off_floor else e.x
            events.append(
                Pose(t_ns=t, source=name(e.carrier), carrier=name(e.carrier), x=x, y=e.y,
                     theta=e.theta)
            )  # fmt: skip
        elif isinstance(e, TaskAssigned | TaskCompleted):
            events.append(msgspec.structs.replace(e, t_ns=t, carrier=name(e.carrier)))
    meta = {"run_id": "lab-2023-05-04-run3", "imported_from": "/lab/bags/run3", "origin": "real"}
    with LogWriter(path, metadata=meta, flush_wall_s=None) as log:
        for event in sorted(events, key=lambda e: e.t_ns):
            log.write(event)
    return path


@pytest.fixture(scope="module")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("real") / "sim.mcap"
    simulate(RunConfig(strategy="fpsp-sq", carriers=3, duration_s=240.0, seed=5), path)
    return path


@pytest.fixture(scope="module")
def imported(simulated: Path) -> Path:
    return as_imported(simulated, simulated.with_name("imported.mcap"), RENAME)


def first_transitions(path: Path) -> dict[str, int]:
    first: dict[str, int] = {}
    for e in read_events(path, ["/fleet/state_changed"]):
        if not e.source.endswith("_cell"):
            first.setdefault(e.source, e.t_ns)
    return first


@pytest.mark.parametrize("strategy", ["stap", "fpsp-sq"])
def test_the_real_carriers_join_as_recorded_and_finish_tasks(
    imported: Path, tmp_path: Path, strategy: str
) -> None:
    out = tmp_path / "replanned.mcap"
    replan_log(imported, out, swap={"strategy": strategy})
    events = read_events(out)
    joins = [e for e in events if isinstance(e, CarrierJoined)]
    first = first_transitions(imported)
    # Each carrier under its recorded id, at its first transition rounded up to a period.
    expected = sorted((math.ceil(t / (100 * _MS)) * 100 * _MS, c) for c, t in first.items())
    assert sorted((j.t_ns, j.carrier) for j in joins) == expected
    assert {j.carrier for j in joins} == set(RENAME.values())
    assert sum(isinstance(e, TaskCompleted) for e in events) > 0
    with LogReader(out) as log:
        meta = log.metadata()["spice.run"]
        end = log.time_range()
    with LogReader(imported) as log:
        recorded = log.time_range()
    assert end is not None and recorded is not None
    assert end == (0, math.ceil(recorded[1] / (100 * _MS)) * 100 * _MS)  # the first period after
    assert meta["parent_run"] == "lab-2023-05-04-run3" and meta["parent_origin"] == "real"
    assert json.loads(meta["swapped"]) == {"strategy": strategy}
    derived = json.loads(meta["derived"])
    assert derived["floor"] == "lab" and "variant" in derived["orders"]
    assert {c: j["pose"] for c, j in derived["joins"].items()} == dict.fromkeys(first, "recorded")
    assert meta["carriers"] == "3"
    # The counterfactual is a simulated run like any other: it replays.
    assert replay(load_recording(out)).complete


def test_ids_the_floor_cannot_name_are_renamed_and_off_floor_poses_start_at_start(
    simulated: Path, tmp_path: Path
) -> None:
    odd = {"polybot01": "alpha", "polybot02": "bravo", "polybot03": "charlie"}
    imported = as_imported(simulated, tmp_path / "odd.mcap", odd, off_floor="bravo")
    out = tmp_path / "replanned.mcap"
    replan_log(imported, out, swap={"strategy": "stap"})
    joins = {e.carrier: e for e in read_events(out, ["/fleet/carrier_joined"])}
    assert isinstance(joins["polybot02"], CarrierJoined)
    with LogReader(out) as log:
        derived = json.loads(log.metadata()["spice.run"]["derived"])["joins"]
    assert {c: j["recorded_as"] for c, j in derived.items()} == {
        "polybot01": "alpha",
        "polybot02": "bravo",
        "polybot03": "charlie",
    }
    assert derived["polybot02"]["pose"] == "start"
    assert (joins["polybot02"].x, joins["polybot02"].y) == (4.25, 1.25)  # the lab's start
    assert derived["polybot01"]["pose"] == "recorded"


def test_an_imported_run_needs_a_strategy_and_cannot_be_forked(
    imported: Path, tmp_path: Path
) -> None:
    with pytest.raises(UsageError, match="give --strategy"):
        replan_log(imported, tmp_path / "a.mcap", swap={"allocator": "shortest-wait"})
    with pytest.raises(UsageError, match="no simulator state to fork from"):
        replan_log(imported, tmp_path / "b.mcap", swap={"strategy": "stap"}, from_s=30.0)
    assert not list(tmp_path.iterdir())

"""`spice replan IMPORTED.mcap --strategy S`: a real run's carriers and joins re-run in the
simulator. Imported runs: the import fixtures' Humble bag, a simulated run through a bag,
and hand-made logs of the importer's event types (renamed carriers, odd ids, skewed clocks)."""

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
from spice.fleets.operator import CLEAR_DISTANCE
from spice.kernel.config import RunConfig
from spice.log import LogReader, LogWriter, read_events
from spice.ros2.export import export_rosbag2
from spice.ros2.importer import import_bag
from spice.runtime.recording import load_recording
from spice.runtime.replan import replan_log
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate
from tests.ros2.bags import Fixture

_MS = 1_000_000
_PERIOD = 100 * _MS
#: The recording's clock is not the simulator's: every time is 37 ms off a control period.
_SKEW = 37 * _MS
RENAME = {"polybot01": "polybot04", "polybot02": "polybot05", "polybot03": "polybot07"}


@pytest.fixture(scope="module")
def imported(simulated: Path) -> Path:
    return as_imported(simulated, simulated.with_name("imported.mcap"), RENAME)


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
def exported(simulated: Path) -> Path:
    """The simulated run through a bag and `spice import`: a real run as the importer makes it."""
    export_rosbag2(simulated, simulated.with_name("bag"))
    path = simulated.with_name("exported.mcap")
    import_bag(simulated.with_name("bag"), path)
    return path


@pytest.fixture(scope="module")
def lab_bag(short_bag: Fixture, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The import fixtures' Humble bag (six carriers, polybot03 to 08), imported."""
    path = tmp_path_factory.mktemp("lab") / "lab.mcap"
    import_bag(short_bag.path, path)
    return path


def first_transitions(path: Path) -> dict[str, int]:
    """Each carrier's first state transition in an imported log."""
    kinds = {e.agent: e.robot_type for e in read_events(path, ["/ros/transition"])}
    first: dict[str, int] = {}
    for e in read_events(path, ["/fleet/state_changed"]):
        if kinds.get(e.source) == 5:  # CARRIER_ROBOT
            first.setdefault(e.source, e.t_ns)
    return first


def check_joins(imported: Path, out: Path) -> dict[str, int]:
    """The replanned run's carriers are the recording's, each joined at its first transition
    (rounded up to a period) or later while its spot was taken, never within 1 m of another."""
    events = read_events(out)
    first = {c: math.ceil(t / _PERIOD) * _PERIOD for c, t in first_transitions(imported).items()}
    joins = {e.carrier: e for e in events if isinstance(e, CarrierJoined)}
    assert set(joins) == set(first)
    assert sorted(joins, key=lambda c: joins[c].t_ns) == sorted(first, key=lambda c: first[c])
    with LogReader(out) as log:
        notes = log.metadata()["spice.replan"]
    delays = json.loads(notes["join_delay_s"])
    assert notes["not_joined"] == ""
    for carrier, join in joins.items():
        assert join.t_ns >= first[carrier]
        assert delays[carrier] == pytest.approx((join.t_ns - first[carrier]) / 1e9)
    assert min(delays.values()) == 0.0  # the first carrier is never kept waiting
    where: dict[str, tuple[float, float]] = {}
    for e in events:
        if isinstance(e, Pose):
            where[e.carrier] = (e.x, e.y)
        elif isinstance(e, CarrierJoined):
            assert all(math.dist((e.x, e.y), xy) >= CLEAR_DISTANCE for xy in where.values())
    return {c: j.t_ns for c, j in joins.items()}


@pytest.mark.parametrize("strategy", ["stap", "fpsp-sq", "fpsp-dq"])
def test_a_recorded_lab_run_in_the_simulator(lab_bag: Path, tmp_path: Path, strategy: str) -> None:
    out = tmp_path / "replanned.mcap"
    replan_log(lab_bag, out, swap={"strategy": strategy})
    joined = check_joins(lab_bag, out)
    assert sorted(joined) == [f"polybot0{n}" for n in range(3, 9)]
    assert sum(isinstance(e, TaskCompleted) for e in read_events(out)) > 0
    with LogReader(out) as log:
        meta = log.metadata()["spice.run"]
    assert meta["parent_run"] == "real-short" and meta["parent_origin"] == "real"
    assert meta["carriers"] == "6" and meta["strategy"] == strategy
    assert json.loads(meta["swapped"]) == {"strategy": strategy}
    assert replay(load_recording(out)).complete  # a simulated run like any other


def test_an_exported_run_replans_with_its_own_joins(
    simulated: Path, exported: Path, tmp_path: Path
) -> None:
    out = tmp_path / "replanned.mcap"
    replan_log(exported, out, swap={"strategy": "fpsp-sq"})
    joined = check_joins(exported, out)
    # The same strategy on the same floor: the joins of the original run, to the tick.
    original = {e.carrier: e.t_ns for e in read_events(simulated, ["/fleet/carrier_joined"])}
    assert joined == original
    assert sum(isinstance(e, TaskCompleted) for e in read_events(out)) > 0


def test_the_metadata_says_what_was_derived(imported: Path, tmp_path: Path) -> None:
    out = tmp_path / "replanned.mcap"
    replan_log(imported, out, swap={"strategy": "stap", "allocator": "shortest-wait"})
    check_joins(imported, out)
    with LogReader(out) as log:
        meta = log.metadata()["spice.run"]
        end = log.time_range()
    with LogReader(imported) as log:
        recorded = log.time_range()
    assert end is not None and recorded is not None
    assert end == (0, math.ceil(recorded[1] / _PERIOD) * _PERIOD)  # the first period after
    assert meta["parent_run"] == "lab-2023-05-04-run3" and meta["parent_origin"] == "real"
    assert json.loads(meta["swapped"]) == {"strategy": "stap", "allocator": "shortest-wait"}
    assert meta["allocator"] == "shortest-wait"
    derived = json.loads(meta["derived"])
    assert derived["floor"] == "lab" and "variant" in derived["orders"]
    first = first_transitions(imported)
    assert {c: j["pose"] for c, j in derived["joins"].items()} == dict.fromkeys(first, "recorded")
    assert {c: j["t_s"] for c, j in derived["joins"].items()} == {
        c: math.ceil(t / _PERIOD) * _PERIOD / 1e9 for c, t in first.items()
    }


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


def test_an_imported_run_needs_a_strategy(imported: Path, tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="give --strategy"):
        replan_log(imported, tmp_path / "a.mcap", swap={"allocator": "shortest-wait"})
    with pytest.raises(UsageError, match="before the recording's end"):
        replan_log(imported, tmp_path / "b.mcap", swap={"strategy": "stap"}, from_s=1e6)
    assert not list(tmp_path.iterdir())

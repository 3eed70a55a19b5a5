"""The invariants of `spice.checks`: every strategy's runs keep them, a planted break is found."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import msgspec
import pytest

from spice.checks import check_events, check_log
from spice.events import (
    Event,
    PlanEmitted,
    Pose,
    QueueAssigned,
    QueueReleased,
    TaskAssigned,
    TaskCompleted,
)
from spice.kernel.config import RunConfig
from spice.kernel.strategies import strategy_names
from spice.runtime.recording import load_recording
from spice.runtime.simulation import simulate
from spice.scenario import load_scenario
from spice.traffic.stap import stap_layout
from tests.logs import copy_with


@pytest.fixture(scope="module", params=strategy_names())
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("checks") / f"{request.param}.mcap"
    simulate(RunConfig(strategy=request.param, carriers=5, duration_s=150.0, seed=2), path)
    return path


def test_every_strategys_run_keeps_every_invariant(run: Path) -> None:
    assert check_log(run) == []


def _events(run: Path) -> list[Event]:
    return list(load_recording(run).events)


def _first(events: list[Event], kind: type[Event], after: int = 0) -> int:
    return next(i for i, e in enumerate(events) if isinstance(e, kind) and i >= after)


def test_a_task_assigned_twice_is_found(run: Path) -> None:
    events = _events(run)
    a = _first(events, TaskAssigned)
    first = events[a]
    assert isinstance(first, TaskAssigned)
    b = next(
        i
        for i, e in enumerate(events)
        if isinstance(e, TaskAssigned) and i > a and e.carrier != first.carrier
    )
    events[b] = msgspec.structs.replace(events[b], task_id=first.task_id)
    found = check_events(events)
    assert [v.invariant for v in found] == ["tasks"] * len(found) and found
    assert f"task {first.task_id} assigned again" in found[0].detail


def test_a_task_completed_by_a_carrier_without_it_is_found(run: Path) -> None:
    events = _events(run)
    i = _first(events, TaskCompleted)
    done = events[i]
    assert isinstance(done, TaskCompleted)
    events[i] = msgspec.structs.replace(done, task_id=done.task_id + 1000)
    found = check_events(events)
    assert found and {v.invariant for v in found} == {"tasks"}


def test_a_queue_point_given_twice_is_found(run: Path) -> None:
    events = _events(run)
    i = _first(events, QueueAssigned)
    first = events[i]
    assert isinstance(first, QueueAssigned)
    released = next(
        k
        for k, e in enumerate(events)
        if isinstance(e, QueueReleased) and e.carrier == first.carrier and k > i
    )
    # Another carrier given the same point while the first still holds it.
    k = next(
        k
        for k, e in enumerate(events)
        if isinstance(e, QueueAssigned) and i < k < released and e.carrier != first.carrier
    )
    events[k] = msgspec.structs.replace(events[k], workstation=first.workstation, slot=first.slot)
    found = check_events(events)
    assert any(v.invariant == "queue points" and "while" in v.detail for v in found)


def test_a_carrier_faster_than_a_polybot_is_found(run: Path, tmp_path: Path) -> None:
    events = _events(run)
    i = _first(events, Pose, after=len(events) // 2)
    pose = events[i]
    assert isinstance(pose, Pose)
    bad = tmp_path / "teleport.mcap"
    copy_with(run, bad, i, {"x": pose.x + 0.5})
    found = check_log(bad)
    assert [v.invariant for v in found] == ["motion", "motion"]  # away, and back
    assert found[0].t_ns == pose.t_ns and pose.carrier in found[0].detail


def test_two_stap_plans_through_one_cell_at_one_step_are_found(tmp_path: Path) -> None:
    path = tmp_path / "stap.mcap"
    simulate(RunConfig(strategy="stap", carriers=3, duration_s=60.0, seed=1), path)
    events = _events(path)
    plans = [i for i, e in enumerate(events) if isinstance(e, PlanEmitted) and e.planner == "stap"]
    a = events[plans[0]]
    assert isinstance(a, PlanEmitted)
    other = next(i for i in plans if events[i].carrier != a.carrier)  # type: ignore[attr-defined]
    b = events[other]
    assert isinstance(b, PlanEmitted)
    # The second carrier's plan taking the first's waypoints at the first's steps.
    events[other] = msgspec.structs.replace(b, start_step=a.start_step, waypoints=a.waypoints)
    layout = stap_layout(load_scenario("lab"))
    assert check_events(_events(path), layout=layout) == []
    found = check_events(events, layout=layout)
    assert found and {v.invariant for v in found} == {"plans"}


def test_spice_check_exits_1_on_a_broken_run(run: Path, tmp_path: Path) -> None:
    events = _events(run)
    i = _first(events, Pose, after=len(events) // 2)
    bad = tmp_path / "teleport.mcap"
    copy_with(run, bad, i, {"y": 99.0})
    command = [sys.executable, "-m", "spice", "check"]
    done = subprocess.run([*command, str(run), str(bad)], capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert f"{run}: ok" in done.stdout and "2 violation(s)" in done.stdout
    assert subprocess.run([*command, str(run)], capture_output=True).returncode == 0


def test_an_aborted_task_may_be_handed_on_once() -> None:
    from spice.events import TaskAborted

    def given(t: int, carrier: str) -> TaskAssigned:
        return TaskAssigned(t_ns=t, source="task_allocator", carrier=carrier, task_id=7,
                            variant="lid_only", stages=(("lid",),))  # fmt: skip

    lost = TaskAborted(t_ns=2, source="task_allocator", carrier="c1", task_id=7,
                       variant="lid_only", reason="carrier lost")  # fmt: skip
    assert check_events([given(1, "c1"), lost, given(3, "c2")]) == []
    found = check_events([given(1, "c1"), lost, given(3, "c2"), given(4, "c3")])
    assert [v.detail for v in found] == ["task 7 assigned again, to c3"]

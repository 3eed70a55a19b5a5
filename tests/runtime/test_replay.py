"""Replay, fold, fork and counterfactual runs (issue 5)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spice.cli import main
from spice.events import CarrierJoined, Pose, TaskAssigned, WorkstationAssigned
from spice.kernel.config import RunConfig
from spice.log import read_events
from spice.runtime.recording import load_recording
from spice.runtime.replan import replan
from spice.runtime.replay import Divergence, replay
from spice.runtime.simulation import simulate
from tests.logs import copy_with

_S = 1_000_000_000


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("replay") / "stap-5.mcap"
    simulate(RunConfig(carriers=5, duration_s=600, seed=1), path)
    return path


def spice(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "spice", *args], capture_output=True, text=True)


def test_a_recorded_run_replays_with_the_same_digest_twice(run: Path) -> None:
    first, second = spice("replay", str(run)), spice("replay", str(run))
    assert first.returncode == 0, first.stderr
    digest = [line for line in first.stdout.splitlines() if line.startswith("decision digest")]
    assert digest and digest[0] in second.stdout
    assert digest[0].split()[-1] == load_recording(run).digest


@pytest.mark.parametrize("kind", [WorkstationAssigned, Pose])
def test_flipping_one_recorded_decision_fails_replay_at_exactly_that_event(
    run: Path, tmp_path: Path, kind: type
) -> None:
    events = read_events(run)
    index = [i for i, e in enumerate(events) if isinstance(e, kind)][7]
    event = events[index]
    change = (
        {"workstation": "drill_cell" if event.workstation != "drill_cell" else "lid_cell"}
        if kind is WorkstationAssigned
        else {"x": event.x + 1e-9}
    )
    bad = tmp_path / "flipped.mcap"
    copy_with(run, bad, index, change)
    with pytest.raises(Divergence) as caught:
        replay(load_recording(bad))
    assert caught.value.index == index
    result = spice("replay", str(bad))
    assert result.returncode == 1
    line = result.stderr.strip()
    assert len(line.splitlines()) == 1 and f"event {index} at t=" in line and event.topic in line


def test_control_scope_gives_the_same_digest_and_checks_the_control_decisions(
    run: Path, tmp_path: Path
) -> None:
    recording = load_recording(run)
    control = replay(recording, "control")
    assert control.digest == replay(recording).digest == recording.digest
    assert control.events == len(recording.events) and control.scope == "control"
    events = read_events(run)
    index = [i for i, e in enumerate(events) if isinstance(e, WorkstationAssigned)][7]
    event = events[index]
    other = "drill_cell" if event.workstation != "drill_cell" else "lid_cell"
    bad = tmp_path / "flipped.mcap"
    copy_with(run, bad, index, {"workstation": other})
    with pytest.raises(Divergence) as caught:
        replay(load_recording(bad), "control")
    assert caught.value.index == index
    result = spice("replay", str(bad), "--scope", "control")
    assert result.returncode == 1 and f"event {index} at t=" in result.stderr
    ok = spice("replay", str(run), "--scope", "control")
    assert ok.returncode == 0 and control.digest in ok.stdout
    assert "taken as recorded" in ok.stdout


def test_control_scope_takes_the_simulators_events_as_recorded(run: Path, tmp_path: Path) -> None:
    """A changed pose is the world's word in scope control; scope all re-derives and rejects it."""
    events = read_events(run)
    index = [i for i, e in enumerate(events) if isinstance(e, Pose)][-1]
    bad = tmp_path / "moved.mcap"
    copy_with(run, bad, index, {"x": events[index].x + 1e-9})
    assert replay(load_recording(bad), "control").events == len(events)
    with pytest.raises(Divergence) as caught:
        replay(load_recording(bad))
    assert caught.value.index == index


def test_a_crashed_log_replays_up_to_its_last_complete_event(run: Path, tmp_path: Path) -> None:
    cut = tmp_path / "crashed.mcap"
    cut.write_bytes(run.read_bytes()[: run.stat().st_size // 3])
    result = replay(load_recording(cut))
    assert not result.complete
    assert result.events == len(read_events(cut))


def test_replan_with_the_original_settings_reproduces_every_decision(
    run: Path, tmp_path: Path
) -> None:
    same = tmp_path / "same.mcap"
    replan(load_recording(run), same, swap={})
    assert load_recording(same).digest == load_recording(run).digest


def test_replan_with_another_allocator_keeps_the_inputs_and_changes_decisions(
    run: Path, tmp_path: Path
) -> None:
    other = tmp_path / "shortest-wait.mcap"
    assert main(["replan", str(run), "--allocator", "shortest-wait", "-o", str(other)]) == 0
    a, b = read_events(run), read_events(other)
    joins = [e for e in a if isinstance(e, CarrierJoined)]
    assert joins and joins == [e for e in b if isinstance(e, CarrierJoined)]
    orders_a = [(e.task_id, e.variant) for e in a if isinstance(e, TaskAssigned)]
    orders_b = [(e.task_id, e.variant) for e in b if isinstance(e, TaskAssigned)]
    n = min(len(orders_a), len(orders_b))
    assert n > 10 and orders_a[:n] == orders_b[:n]  # the same order stream
    assert load_recording(other).digest != load_recording(run).digest
    meta = load_recording(other).metadata["spice.run"]
    assert meta["parent_run"] == "lab-stap-5-s1"
    assert meta["parent_digest"] == load_recording(run).digest
    assert json.loads(meta["swapped"]) == {"allocator": "shortest-wait"}
    assert spice("replay", str(other)).returncode == 0


def test_a_fork_keeps_its_parents_decisions_up_to_the_fork(run: Path, tmp_path: Path) -> None:
    fork = tmp_path / "fork.mcap"
    replan(load_recording(run), fork, swap={"allocator": "shortest-wait"}, from_s=300)
    parent, child = load_recording(run), load_recording(fork)
    before = [e for e in parent.events[1:] if e.t_ns < 300 * _S]
    assert list(child.events[1 : len(before) + 1]) == before
    assert child.metadata["spice.run"]["fork_ns"] == str(300 * _S)
    assert replay(child).complete  # a fork replays: parent config up to 300 s, its own after
    result = spice("diff", str(run), str(fork))
    assert result.returncode == 0 and "forked at 300.0 s" in result.stdout


def test_state_at_a_time_is_the_fold_of_the_log(
    run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    started = time.perf_counter()
    assert main(["state", str(run), "--at", "300", "--json"]) == 0
    assert time.perf_counter() - started < 2.0  # generous: the machine is shared
    state = json.loads(capsys.readouterr().out)
    assert set(state["carriers"]) == {f"polybot0{i}" for i in range(1, 6)}
    assert set(state["workstations"]) == {"lid_cell", "fuses_cell", "drill_cell", "back_cover_cell"}
    poses = {e.carrier: e for e in read_events(run, ["/fleet/pose"]) if e.t_ns <= 300 * _S}
    for cid, c in state["carriers"].items():
        assert c["pose"]["x"] == poses[cid].x and c["pose"]["y"] == poses[cid].y
    busy = [s for s in state["workstations"].values() if s["carrier"]]
    assert all(s["state"] != "READY_FOR_ROBOT" for s in busy)


def test_state_outside_the_run_is_one_line(run: Path) -> None:
    result = spice("state", str(run), "--at", "100000")
    assert result.returncode == 2 and "--at 100000" in result.stderr


def test_replan_of_a_stap_run_with_fpsp_keeps_orders_and_joins(run: Path, tmp_path: Path) -> None:
    other = tmp_path / "fpsp.mcap"
    assert main(["replan", str(run), "--strategy", "fpsp-sq", "-o", str(other)]) == 0
    a, b = read_events(run), read_events(other)
    assert [e for e in a if isinstance(e, CarrierJoined)] == [
        e for e in b if isinstance(e, CarrierJoined)
    ]
    orders_a = [(e.task_id, e.variant) for e in a if isinstance(e, TaskAssigned)]
    orders_b = [(e.task_id, e.variant) for e in b if isinstance(e, TaskAssigned)]
    n = min(len(orders_a), len(orders_b))
    assert n > 10 and orders_a[:n] == orders_b[:n]
    planners = {e.planner for e in b if type(e).__name__ == "PlanEmitted"}  # type: ignore[attr-defined]
    assert planners == {"fpsp", "straight"}
    assert load_recording(other).digest != load_recording(run).digest
    assert replay(load_recording(other)).complete

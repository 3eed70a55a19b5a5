"""FPSP with static queues on the lab floor: 10-minute runs with 3, 4 and 5 carriers (issue 4)."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.analysis import metrics_of_log
from spice.events import FaultInjected, PlanEmitted, QueueMoved
from spice.kernel.config import RunConfig
from spice.log import read_events
from spice.runtime.recording import load_recording
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    out = tmp_path_factory.mktemp("fpsp")
    paths = {}
    for n in (3, 4, 5):
        paths[n] = out / f"fpsp-sq-{n}.mcap"
        simulate(RunConfig(strategy="fpsp-sq", carriers=n, duration_s=600, seed=1), paths[n])
    return paths


@pytest.fixture(scope="module")
def dq_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    out = tmp_path_factory.mktemp("fpsp-dq")
    paths = {}
    for n in (3, 4, 5):
        paths[n] = out / f"fpsp-dq-{n}.mcap"
        simulate(RunConfig(strategy="fpsp-dq", carriers=n, duration_s=600, seed=1), paths[n])
    return paths


@pytest.mark.parametrize("carriers", [3, 4, 5])
def test_dynamic_queue_runs_complete_tasks_and_move_their_points(
    dq_runs: dict[int, Path], carriers: int
) -> None:
    assert metrics_of_log(dq_runs[carriers]).tasks_completed > 0
    moves = read_events(dq_runs[carriers], ["/production/queue_moved"])
    by_point: dict[tuple[str, int], list[tuple[float, float]]] = {}
    for e in moves:
        assert isinstance(e, QueueMoved)
        by_point.setdefault((e.workstation, e.slot), []).append((e.x, e.y))
    assert len(by_point) == 12  # 4 workstations x 3 points, all announced
    assert sum(len(v) > 1 for v in by_point.values()) >= 6  # and most of them moved


def test_a_dynamic_queue_run_replays(dq_runs: dict[int, Path]) -> None:
    assert replay(load_recording(dq_runs[3])).complete


@pytest.mark.parametrize("carriers", [3, 4, 5])
def test_fpsp_runs_ten_minutes_and_completes_tasks(runs: dict[int, Path], carriers: int) -> None:
    metrics = metrics_of_log(runs[carriers])
    assert metrics.window_s[1] - metrics.window_s[0] == pytest.approx(600.0)
    assert metrics.tasks_completed > 0
    planners = {
        e.planner
        for e in read_events(runs[carriers], ["/traffic/plan"])
        if isinstance(e, PlanEmitted)
    }
    assert planners == {"fpsp", "straight"}  # A* between workstations, lines through them


def test_stuck_carriers_are_moved_clear_and_logged_as_interventions(runs: dict[int, Path]) -> None:
    lifts = [
        e
        for e in read_events(runs[5], ["/faults/injected"])
        if isinstance(e, FaultInjected) and e.kind == "moved_clear"
    ]
    assert lifts and all(e.source == "operator" for e in lifts)


def test_an_fpsp_run_replays(runs: dict[int, Path]) -> None:
    assert replay(load_recording(runs[3])).complete

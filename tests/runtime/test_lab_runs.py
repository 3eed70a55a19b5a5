"""The report's lab test, simulated: 10-minute STAP runs with 3, 4 and 5 carriers."""

from __future__ import annotations

import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from spice.analysis import metrics_of_log
from spice.events import Event, ProcessingStarted, TaskCompleted
from spice.kernel.config import RunConfig
from spice.log import LogReader, read_events
from spice.production.products import VARIANTS
from spice.runtime.simulation import simulate
from spice.scenario import load_scenario
from spice.traffic import conflicts
from spice.traffic.stap.component import plans_of
from spice.traffic.stap.layout import stap_layout


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    out = tmp_path_factory.mktemp("runs")
    paths = {}
    for n in (3, 4, 5):
        paths[n] = out / f"stap-{n}.mcap"
        simulate(RunConfig(carriers=n, duration_s=600, seed=1), paths[n])
    return paths


@pytest.mark.parametrize("carriers", [3, 4, 5])
def test_a_ten_minute_run_makes_every_variant_at_every_workstation(
    runs: dict[int, Path], carriers: int
) -> None:
    events = read_events(runs[carriers])
    metrics = metrics_of_log(runs[carriers])
    assert metrics.tasks_completed >= 5
    done = Counter(e.variant for e in events if isinstance(e, TaskCompleted))
    assert set(done) == set(VARIANTS)
    steps = {e.variant: e.steps for e in events if isinstance(e, TaskCompleted)}
    assert len(steps["lid+fuses+drill+back_cover"]) == 4  # not the report's 3-step bug
    used = {e.workstation for e in events if isinstance(e, ProcessingStarted)}
    assert used == {"lid_cell", "fuses_cell", "drill_cell", "back_cover_cell"}
    assert metrics.mean_occupancy_pct is not None and metrics.mean_occupancy_pct > 10


@pytest.mark.parametrize("carriers", [3, 4, 5])
def test_no_two_stap_plans_conflict(runs: dict[int, Path], carriers: int) -> None:
    layout = stap_layout(load_scenario("lab"))
    plans = plans_of(layout, read_events(runs[carriers], ["/traffic/plan"]))
    assert len(plans) > 50
    assert conflicts(plans, blocked=layout.token_grid.blocked) == []


def test_more_carriers_finish_more_tasks(runs: dict[int, Path]) -> None:
    done = {n: metrics_of_log(p).tasks_completed for n, p in runs.items()}
    assert done[5] > done[3]


def _differences_outside_metadata(a: Path, b: Path) -> list[int]:
    """Byte offsets where two logs differ, except inside their metadata records."""
    data_a, data_b = a.read_bytes(), b.read_bytes()
    assert len(data_a) == len(data_b)
    with LogReader(a) as reader:
        spans = [(m.offset, m.offset + m.length) for m in reader._metadata_indexes]
    return [
        i
        for i, (x, y) in enumerate(zip(data_a, data_b, strict=True))
        if x != y and not any(lo <= i < hi for lo, hi in spans)
    ]


def test_same_config_and_seed_give_the_same_bytes(tmp_path: Path) -> None:
    config = RunConfig(carriers=4, duration_s=120, seed=7)
    simulate(config, tmp_path / "a.mcap")
    simulate(config, tmp_path / "b.mcap")
    assert _differences_outside_metadata(tmp_path / "a.mcap", tmp_path / "b.mcap") == []


def test_another_seed_changes_the_noise_and_the_log(tmp_path: Path) -> None:
    simulate(RunConfig(carriers=3, duration_s=60, seed=1), tmp_path / "a.mcap")
    simulate(RunConfig(carriers=3, duration_s=60, seed=2), tmp_path / "b.mcap")
    poses_a = [e for e in read_events(tmp_path / "a.mcap", ["/fleet/pose"])]
    poses_b = [e for e in read_events(tmp_path / "b.mcap", ["/fleet/pose"])]
    assert poses_a[:5] != poses_b[:5] or poses_a[100:105] != poses_b[100:105]


def test_identical_under_another_pythonhashseed(tmp_path: Path) -> None:
    def run(seed: str, out: Path) -> None:
        env = {**os.environ, "PYTHONHASHSEED": seed}
        args = ["run", "--carriers", "4", "--duration", "60", "--seed", "3", "-o", str(out)]
        subprocess.run([sys.executable, "-m", "spice", *args], env=env, check=True)

    run("0", tmp_path / "a.mcap")
    run("4242", tmp_path / "b.mcap")
    assert _differences_outside_metadata(tmp_path / "a.mcap", tmp_path / "b.mcap") == []


def _kinds(events: list[Event]) -> set[str]:
    return {type(e).__name__ for e in events}

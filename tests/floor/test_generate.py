"""Generated warehouse floors: the layout, the shipped `warehouse` scenario, runs on it."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from spice.analysis.metrics import metrics_of_log
from spice.errors import ConfigError
from spice.events import CarrierJoined
from spice.floor.generate import WarehouseSpec, warehouse, write_floor
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate
from spice.scenario import WORKSTATION_TYPES, load_scenario
from spice.scenario.reader import _DATA as SCENARIOS

_MAPS = SCENARIOS.parent / "maps"


def test_the_shipped_warehouse_is_what_the_generator_writes(tmp_path: Path) -> None:
    write_floor(warehouse(), tmp_path / "scenarios", tmp_path / "maps")
    for name, folder in (
        ("warehouse.toml", SCENARIOS),
        ("warehouse.yaml", _MAPS),
        ("warehouse.pgm", _MAPS),
    ):
        sub = "scenarios" if name.endswith(".toml") else "maps"
        assert (tmp_path / sub / name).read_bytes() == (folder / name).read_bytes(), name


@pytest.mark.parametrize("stations", [1, 3, 7])
def test_every_type_has_its_workstations_and_every_carrier_a_start(
    tmp_path: Path, stations: int
) -> None:
    floor = warehouse(WarehouseSpec(width_m=24.0, stations_per_type=stations, carriers=10))
    scenario = load_scenario(str(write_floor(floor, tmp_path)))  # passes the layout checks
    kinds = [ws.type for ws in scenario.workstations]
    assert sorted(set(kinds)) == sorted(WORKSTATION_TYPES)
    assert all(kinds.count(k) == stations for k in WORKSTATION_TYPES)
    assert len(scenario.starts) == floor.capacity >= 60
    assert scenario.carriers.count == 10
    assert scenario.start_poses() == scenario.starts[:10]
    for a in scenario.starts:  # the operator needs 1 m round a start pose clear
        near = [b for b in scenario.starts if b != a and math.hypot(a.x - b.x, a.y - b.y) < 1.0]
        assert not near


@pytest.mark.parametrize("strategy", ["stap", "fpsp-sq"])
def test_a_fleet_on_the_warehouse_completes_tasks_and_replays(
    tmp_path: Path, strategy: str
) -> None:
    config = RunConfig(scenario="warehouse", strategy=strategy, carriers=12, duration_s=240.0)
    simulate(config, tmp_path / "run.mcap", scene=False)
    assert metrics_of_log(tmp_path / "run.mcap", last_s=None).tasks_completed >= 3
    assert replay(tmp_path / "run.mcap").complete  # every decision again (else Divergence)


def test_more_carriers_than_start_poses_is_one_line(tmp_path: Path) -> None:
    config = RunConfig(scenario="warehouse", carriers=121, duration_s=10.0)
    with pytest.raises(ConfigError, match=r"holds at most 120 carriers \(one per start pose\)"):
        simulate(config, tmp_path / "run.mcap")


def test_two_starts_in_one_cell_and_a_start_on_a_wall_are_named(tmp_path: Path) -> None:
    path = write_floor(warehouse(WarehouseSpec(width_m=24.0, carriers=4)), tmp_path)
    text = path.read_text()
    first = text.index("\n[[starts]]\n") + 1
    doubled = text + "\n[[starts]]\nx = 1.3\ny = 4.3\ntheta = 0.0\n"
    path.write_text(doubled)
    with pytest.raises(ConfigError, match=r"starts\[\d+\]: shares a 0.5 m cell with starts\[0\]"):
        load_scenario(str(path))
    on_wall = text[:first] + "[[starts]]\nx = 0.25\ny = 0.25\ntheta = 0.0\n" + text[first:]
    path.write_text(on_wall)
    with pytest.raises(ConfigError, match=r"starts\[0\]: start pose \(0.25, 0.25\) is within"):
        load_scenario(str(path))


def test_spice_floor_generate_writes_a_runnable_scenario(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "spice", "floor", "generate", "-o", str(tmp_path), "--width", "20",
         "--stations", "2", "--carriers", "8", "--name", "small"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "8 workstations" in done.stdout and "the scenario runs 8" in done.stdout
    assert load_scenario(str(tmp_path / "small.toml")).carriers.count == 8
    bad = subprocess.run(
        [sys.executable, "-m", "spice", "floor", "generate", "-o", str(tmp_path), "--width", "7"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert bad.returncode == 2
    assert bad.stderr.strip() == "spice: error: --width 7: expected 12 to 500 m, in 0.5 m steps"


def test_a_fleet_with_start_poses_of_its_own_is_switched_on_in_seconds(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    simulate(RunConfig(scenario="warehouse", strategy="fpsp-sq", carriers=60, duration_s=5.0),
             path, scene=False)  # fmt: skip
    with LogReader(path) as log:
        joins = [e.t_ns for e in log.events() if isinstance(e, CarrierJoined)]
    assert len(joins) == 60
    assert max(joins) <= 10_000_000_000  # one a period or so, not one per carrier gone

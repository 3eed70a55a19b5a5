"""A scenario file's run carries its scenario (issue 17): replay, plot and re-plan work
after the scenario's folder is gone, from any working directory."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from spice.cli import main
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.runtime.simulation import simulate
from spice.scenario.embedded import RECORD

_DATA = Path(__file__).resolve().parents[2] / "spice" / "data"


def test_a_scenario_files_run_replays_and_plots_where_the_file_is_not(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("SPICE_CACHE_DIR", str(tmp_path / "cache"))
    mine = tmp_path / "mine"
    (mine / "scenarios").mkdir(parents=True)
    shutil.copytree(_DATA / "maps", mine / "maps")
    text = (_DATA / "scenarios" / "lab.toml").read_text(encoding="utf-8")
    (mine / "scenarios" / "floor.toml").write_text(
        text.replace('name = "lab"', 'name = "mine"'), encoding="utf-8"
    )
    monkeypatch.chdir(mine / "scenarios")
    log = tmp_path / "run.mcap"
    simulate(RunConfig(scenario="floor.toml", carriers=3, duration_s=30.0), log)
    with LogReader(log) as reader:
        record = reader.metadata()[RECORD]
    assert record["name"] == "floor.toml" and record["floor_from_scenario"] == "../maps/a4_lab.yaml"
    # Elsewhere, the scenario's folder gone: the log alone is enough.
    shutil.rmtree(mine)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert main(["replay", str(log)]) == 0
    assert main(["plot", str(log), "-o", str(elsewhere / "run.png")]) == 0
    assert (elsewhere / "run.png").stat().st_size > 10_000
    cf = elsewhere / "cf.mcap"
    assert main(["replan", str(log), "--allocator", "shortest-wait", "-o", str(cf)]) == 0
    assert main(["replay", str(cf)]) == 0  # and the counterfactual carries it on
    with LogReader(cf) as reader:
        assert reader.metadata()[RECORD]["sha256"] == record["sha256"]
    assert (tmp_path / "cache" / "scenarios" / record["sha256"] / "d0" / "floor.toml").is_file()
    capsys.readouterr()


def test_a_shipped_scenarios_run_carries_nothing_extra(tmp_path: Path) -> None:
    log = tmp_path / "run.mcap"
    simulate(RunConfig(carriers=2, duration_s=5.0), log)
    with LogReader(log) as reader:
        assert RECORD not in reader.metadata()

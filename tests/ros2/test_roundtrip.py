"""A simulated run exported to rosbag2 and imported back gives the same `spice metrics`.

What cannot survive, because no topic of the real recordings carries it: the
simulator's contacts (so `contacts` is 0 after the trip, and the collision
categories of the error taxonomy with it) and the operator's rescues (a lift
is a jump of the carrier's `/tf`, nothing says why; so the taxonomy's
rescue-based categories are 0 too). Everything else the metrics read is
compared exactly, in Python and in SQL.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import duckdb
import pytest

from spice.analysis.ingest import ingest_runs
from spice.cli import main
from spice.ros2.export import export_rosbag2
from spice.ros2.importer import import_bag
from spice.runtime.simulation import RunConfig, simulate

#: (strategy, carriers, duration, seed): STAP longer than the 600 s window.
CASES = (("stap", 5, 620.0, 3), ("fpsp-sq", 4, 300.0, 2), ("fpsp-dq", 4, 300.0, 3))
#: What the recordings have no message for, and so what the trip loses.
LOST = ("contacts",)
LOST_CATEGORIES = (
    "fatal collision",  # from contacts
    "small collision",
    "stuck in workstation",  # from the operator's rescues
    "deadlock (no collision)",
    "unable to move",
)


@pytest.fixture(scope="module", params=CASES, ids=[c[0] for c in CASES])
def trip(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, Path]:
    strategy, carriers, duration, seed = request.param
    folder = tmp_path_factory.mktemp(f"trip-{strategy}")
    sim = folder / "sim.mcap"
    simulate(RunConfig(strategy=strategy, carriers=carriers, duration_s=duration, seed=seed), sim)
    export_rosbag2(sim, folder / "bag")
    imported = folder / "imported.mcap"
    import_bag(folder / "bag", imported)  # the bag names its strategy in its custom data
    return sim, imported


def metrics(log: Path, args: list[str], capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    """What `spice metrics --json` prints."""
    assert main(["metrics", str(log), "--json", *args]) == 0
    result: dict[str, Any] = json.loads(capsys.readouterr().out)
    return result


@pytest.mark.parametrize("window", [[], ["--last", "0"], ["--last", "120"]])
def test_the_metrics_survive_the_trip(
    trip: tuple[Path, Path], window: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    simulated, imported = (metrics(log, window, capsys) for log in trip)
    assert simulated["tasks_completed"] > 0 and simulated["errors_by_category"]
    for key in LOST:
        assert imported.pop(key) == 0
        simulated.pop(key)
    sim_categories = simulated.pop("errors_by_category")
    real_categories = imported.pop("errors_by_category")
    assert imported == simulated  # the five metrics, errors, window, per workstation: exactly
    for category in LOST_CATEGORIES:
        assert real_categories.pop(category) == 0
        sim_categories.pop(category)
    assert real_categories == sim_categories  # system errors, straight-line planner


def test_sql_sees_both_runs_by_origin(trip: tuple[Path, Path], tmp_path: Path) -> None:
    db = tmp_path / "runs.duckdb"
    report = ingest_runs(list(trip), db)
    assert not report.failed and len(report.added) == 2
    con = duckdb.connect(str(db), read_only=True)
    rows = con.execute(
        "SELECT r.origin, m.* EXCLUDE (run_id, contacts) FROM run_metrics AS m "
        "JOIN runs AS r USING (run_id) ORDER BY r.origin"
    ).fetchall()
    con.close()
    (real, *real_metrics), (sim, *sim_metrics) = rows
    assert (real, sim) == ("real", "sim")
    assert real_metrics == sim_metrics


def test_the_strategy_comes_back_from_the_bags_custom_data(trip: tuple[Path, Path]) -> None:
    simulated, imported = (load_metadata(log) for log in trip)
    assert imported["strategy"] == simulated["strategy"] != "unknown"


def load_metadata(log: Path) -> dict[str, str]:
    """The `spice.run` metadata record of a log."""
    from spice.log import LogReader

    with LogReader(log) as reader:
        return reader.metadata()["spice.run"]

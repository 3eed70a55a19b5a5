"""A simulated run exported to rosbag2 and imported back gives the same `spice metrics`.

Every key, exactly, in Python and in SQL: the lab's topics carry the tasks,
states, poses and plans, and SPICE's own `spice_sim_msgs` topics what the lab
recorded nowhere (the contacts, the operator's rescues, the planners' waits),
which the error taxonomy reads. A real-style bag, without those topics,
imports with no contacts and no faults.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import duckdb
import pytest

from spice.analysis.ingest import ingest_runs
from spice.cli import main
from spice.events import Contact, Event, FaultInjected, PlanFailed, Pose
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.ros2.export import export_rosbag2
from spice.ros2.importer import import_bag
from spice.runtime.simulation import simulate
from tests.ros2.bags import Fixture

#: (strategy, carriers, duration, seed): STAP longer than the 600 s window.
CASES = (("stap", 5, 620.0, 3), ("fpsp-sq", 4, 300.0, 2), ("fpsp-dq", 4, 300.0, 3))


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
    assert imported == simulated  # every key, contacts and errors_by_category included


def test_contacts_faults_and_waits_come_back_as_the_simulator_logged_them(
    trip: tuple[Path, Path],
) -> None:
    simulated, imported = (sim_only(log) for log in trip)
    assert simulated["Contact"]  # every case has contacts to carry
    assert imported == simulated


def test_a_lift_is_its_fault_then_the_operators_pose(trip: tuple[Path, Path]) -> None:
    simulated, imported = (lifts(log) for log in trip)
    assert imported == simulated


def test_robots_keeps_only_what_is_about_the_named_carriers(
    trip: tuple[Path, Path], tmp_path: Path
) -> None:
    simulated = sim_only(trip[0])
    contacts = simulated["Contact"]
    keep = contacts[0].a  # a carrier with at least one contact
    cut = tmp_path / "one.mcap"
    report = import_bag(trip[1].parent / "bag", cut, robots=[keep])
    carriers = {e.carrier for e in read_events(trip[0]) if isinstance(e, Pose)}

    def about(e: Event) -> set[str]:
        names = {getattr(e, n) for n in ("a", "b", "target", "carrier") if hasattr(e, n)}
        return names & carriers

    expected = {k: [e for e in es if about(e) <= {keep}] for k, es in simulated.items()}
    assert sim_only(cut) == expected
    counts = report.topics["/spice/contacts"]
    assert (counts.mapped, counts.skipped) == (
        len(expected["Contact"]),
        len(contacts) - len(expected["Contact"]),
    )


def sim_only(log: Path) -> dict[str, list[Event]]:
    """The events of the types only SPICE's own topics carry, and the operator's poses."""
    kinds = (Contact, FaultInjected, PlanFailed)
    events = read_events(log)
    out: dict[str, list[Event]] = {
        k.__name__: [e for e in events if isinstance(e, k)] for k in kinds
    }
    out["Pose"] = [e for e in events if isinstance(e, Pose) and e.source == "operator"]
    return out


def lifts(log: Path) -> list[tuple[Event, Event]]:
    """Each `FaultInjected` with the event logged right after it."""
    events = read_events(log)
    return [(e, events[i + 1]) for i, e in enumerate(events) if isinstance(e, FaultInjected)]


def read_events(log: Path) -> list[Event]:
    with LogReader(log) as reader:
        return list(reader.events())


def test_sql_sees_both_runs_by_origin(trip: tuple[Path, Path], tmp_path: Path) -> None:
    db = tmp_path / "runs.duckdb"
    report = ingest_runs(list(trip), db)
    assert not report.failed and len(report.added) == 2
    con = duckdb.connect(str(db), read_only=True)
    rows = con.execute(
        "SELECT r.origin, m.* EXCLUDE (run_id) FROM run_metrics AS m "
        "JOIN runs AS r USING (run_id) ORDER BY r.origin"
    ).fetchall()
    con.close()
    (real, *real_metrics), (sim, *sim_metrics) = rows
    assert (real, sim) == ("real", "sim")
    assert real_metrics == sim_metrics


def test_the_strategy_comes_back_from_the_bags_custom_data(trip: tuple[Path, Path]) -> None:
    simulated, imported = (load_metadata(log) for log in trip)
    assert imported["strategy"] == simulated["strategy"] != "unknown"


@pytest.mark.parametrize("which", ["short_bag", "mcap_bag"])
def test_a_real_style_bag_imports_with_no_contacts_and_no_faults(
    which: str,
    request: pytest.FixtureRequest,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    fixture: Fixture = request.getfixturevalue(which)
    log = tmp_path / "real.mcap"
    report = import_bag(fixture.path, log)
    assert set(report.topics) == set(fixture.counts)  # no topic of SPICE's own
    assert all(not found for found in sim_only(log).values())
    assert {e.source for e in read_events(log) if isinstance(e, Pose)} == {"tf"}
    result = metrics(log, [], capsys)
    assert result["tasks_completed"] > 0
    assert result["contacts"] == 0
    rescues = ("fatal collision", "small collision", "stuck in workstation")
    rescues += ("deadlock (no collision)", "unable to move")
    assert all(result["errors_by_category"][c] == 0 for c in rescues)


def load_metadata(log: Path) -> dict[str, str]:
    """The `spice.run` metadata record of a log."""
    with LogReader(log) as reader:
        return reader.metadata()["spice.run"]

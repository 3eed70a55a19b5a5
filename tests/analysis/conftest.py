"""Fixture runs for the SQL tests: simulated runs of 3, 4 and 5 carriers, a hand-made run
with every corner of the metrics contract, and a crashed (truncated) run; and a database
ingested from them once per session (tests that change a database copy it)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from spice.analysis.ingest import ingest_runs
from spice.events import CarrierCalled, Contact, Event, StateChanged
from spice.kernel.config import RunConfig
from spice.log import LogWriter
from spice.runtime.simulation import simulate
from tests.analysis.test_metrics import RICH, ns

#: (carriers, duration_s, seed): the 4-carrier run is longer than the 600 s window.
SIMULATED = ((3, 240.0, 2), (4, 620.0, 3), (5, 150.0, 4))


@dataclass(frozen=True)
class Fixtures:
    """The fixture logs and the database made from them."""

    folder: Path
    simulated: tuple[Path, ...]
    hand_made: Path
    crashed: Path
    db: Path

    @property
    def logs(self) -> tuple[Path, ...]:
        return (*self.simulated, self.hand_made, self.crashed)


def write_log(path: Path, events: list[Event], metadata: dict[str, str] | None = None) -> Path:
    """A closed log of `events` (in log order)."""
    with LogWriter(path, metadata=metadata, flush_wall_s=None) as log:
        for event in events:
            log.write(event)
    return path


def truncate(source: Path, target: Path, fraction: float) -> Path:
    """A copy of the first `fraction` of a log's bytes: what a crash leaves."""
    data = source.read_bytes()
    target.write_bytes(data[: int(len(data) * fraction)])
    return target


#: After the RunEnded of RICH: events the metrics must ignore, and a tie in log order
#: (a call and a state change at the same ns as the end).
AFTER_END = [
    CarrierCalled(t_ns=ns(700), source="ws_a", carrier="c1", workstation="ws_a"),
    StateChanged(t_ns=ns(700), source="c1", old="ENQUEUED", new="ERROR"),
    Contact(
        t_ns=ns(710), source="sim", a="c1", b="c2", relative_speed=0.2,
        a_can_escape=False, b_can_escape=True,
    ),
]  # fmt: skip


@pytest.fixture(scope="session")
def fixtures(tmp_path_factory: pytest.TempPathFactory) -> Fixtures:
    folder = tmp_path_factory.mktemp("sql-runs")
    runs = folder / "runs"
    runs.mkdir()
    simulated = []
    for carriers, duration, seed in SIMULATED:
        path = runs / f"stap-{carriers}-s{seed}.mcap"
        simulate(RunConfig(carriers=carriers, duration_s=duration, seed=seed), path)
        simulated.append(path)
    hand_made = write_log(runs / "hand-made.mcap", [*RICH, *AFTER_END])
    full = folder / "crash-source.mcap"
    simulate(RunConfig(carriers=3, duration_s=200.0, seed=9), full)
    crashed = truncate(full, runs / "crashed.mcap", 0.6)
    db = folder / "runs.duckdb"
    report = ingest_runs([runs], db)
    assert not report.failed, report.failed
    return Fixtures(folder, tuple(simulated), hand_made, crashed, db)


@pytest.fixture
def db_copy(fixtures: Fixtures, tmp_path: Path) -> Path:
    """A copy of the session's database that a test may change."""
    return Path(shutil.copy(fixtures.db, tmp_path / "runs.duckdb"))


def spice(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """The `spice` command in a child process."""
    return subprocess.run(
        [sys.executable, "-m", "spice", *args],
        capture_output=True,
        text=True,
        check=False,
        timeout=timeout,
    )

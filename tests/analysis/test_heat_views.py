"""The heat views (views/heat.sql) against the same numbers computed from the events here.

The oracle folds each log in Python by the rules the .sql file's comment states: a pose
stands for the time to its carrier's next pose (the last one to the run's end), the
speed is the distance to that pose over the time to it, waiting is stopped below
0.02 m/s in a state with a task that is not PROCESSING, a contact is in the cell of
carrier a's latest pose. Times are integer ns, so totals must agree exactly.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path

import duckdb
import pytest

from spice.analysis.database import connect_for_queries
from spice.events import Contact, Pose, RunEnded, RunStarted, StateChanged
from spice.log import LogReader
from tests.analysis.conftest import Fixtures

CELL = 0.25
WAITING_STATES = {
    "FIND_WORKSTATION",
    "REGISTER_WORK",
    "ENQUEUED",
    "ENTER_WORKSTATION",
    "EXIT_WORKSTATION",
}
Cells = dict[tuple[int, int], list[int]]  # cell -> [occupied_ns, waiting_ns, contacts]


def cell(x: float, y: float) -> tuple[int, int]:
    return math.floor(x / CELL), math.floor(y / CELL)


def oracle(log_path: Path, last_s: float | None) -> tuple[str, Cells]:
    """The run id and its cells over the last `last_s` s, folded from the log."""
    with LogReader(log_path) as log:
        events = list(log.events())
        span = log.time_range()
    assert span is not None
    ends = [e.t_ns for e in events if isinstance(e, RunEnded)]
    end = ends[0] if ends else span[1]
    start = span[0] if not last_s else max(span[0], end - round(last_s * 1e9))
    state: dict[str, str] = {}
    poses: dict[str, list[tuple[Pose, str | None]]] = defaultdict(list)
    cells: Cells = defaultdict(lambda: [0, 0, 0])
    for event in events:
        if isinstance(event, StateChanged):
            state[event.source] = event.new
        elif isinstance(event, Pose):
            poses[event.carrier].append((event, state.get(event.carrier)))
        elif isinstance(event, Contact) and start <= event.t_ns <= end and poses[event.a]:
            latest = poses[event.a][-1][0]
            cells[cell(latest.x, latest.y)][2] += 1
    for samples in poses.values():
        for k, (pose, now) in enumerate(samples):
            after = samples[k + 1][0] if k + 1 < len(samples) else None
            until = after.t_ns if after is not None else max(pose.t_ns, end)
            ns = max(0, min(until, end) - max(pose.t_ns, start))
            if not (until > start and pose.t_ns < end):
                continue
            stopped = False
            if after is not None and after.t_ns > pose.t_ns:
                step = math.sqrt((after.x - pose.x) ** 2 + (after.y - pose.y) ** 2)
                stopped = step / ((after.t_ns - pose.t_ns) / 1e9) < 0.02
            where = cells[cell(pose.x, pose.y)]
            where[0] += ns
            if stopped and now in WAITING_STATES:
                where[1] += ns
    run_id = next(e.run_id for e in events if isinstance(e, RunStarted))
    return run_id, dict(cells)


def from_sql(con: duckdb.DuckDBPyConnection, run_id: str, last_s: float | None) -> Cells:
    rows = con.execute(
        "SELECT ix, iy, occupied_ns, waiting_ns, contacts FROM heat_cells_over(?) WHERE run_id = ?",
        [last_s, run_id],
    ).fetchall()
    return {(ix, iy): [occ, wait, n] for ix, iy, occ, wait, n in rows}


@pytest.fixture(scope="module")
def con(fixtures: Fixtures) -> duckdb.DuckDBPyConnection:
    connection = connect_for_queries(fixtures.db)
    yield connection
    connection.close()


@pytest.mark.parametrize("last_s", [None, 600.0, 60.0])
def test_cells_equal_the_events_folded_in_python(
    fixtures: Fixtures, con: duckdb.DuckDBPyConnection, last_s: float | None
) -> None:
    for log in fixtures.simulated:
        run_id, expected = oracle(log, last_s)
        found = from_sql(con, run_id, last_s)
        assert found == {k: v for k, v in expected.items() if any(v)}, log.name
        waited = sum(v[1] for v in found.values())
        assert 0 < waited < sum(v[0] for v in found.values())


def test_occupied_time_is_each_carriers_time_from_its_first_pose(
    fixtures: Fixtures, con: duckdb.DuckDBPyConnection
) -> None:
    for log in fixtures.simulated:
        with LogReader(log) as reader:
            first: dict[str, int] = {}
            for event in reader.events([Pose.topic]):
                assert isinstance(event, Pose)
                first.setdefault(event.carrier, event.t_ns)
            ended = [e.t_ns for e in reader.events([RunEnded.topic])]
        assert len(first) >= 3
        (total,) = con.execute(
            "SELECT sum(occupied_ns) FROM heat_cells_over(0) AS h JOIN runs AS r "
            "USING (run_id) WHERE r.file = ?",
            [str(log.resolve())],
        ).fetchone() or (None,)
        assert total == sum(ended[0] - t for t in first.values())


def test_every_located_contact_is_in_one_cell(con: duckdb.DuckDBPyConnection) -> None:
    per_run = dict(
        con.execute(
            "SELECT c.run_id, count(*) FROM contacts AS c JOIN run_window(600) AS w "
            "USING (run_id) WHERE c.x IS NOT NULL AND c.t_ns BETWEEN w.start_ns AND w.end_ns "
            "GROUP BY ALL"
        ).fetchall()
    )
    in_cells = dict(
        con.execute("SELECT run_id, sum(contacts) FROM heat_cells GROUP BY ALL").fetchall()
    )
    assert sum(per_run.values()) > 0, "the fixtures should have contacts"
    assert {r: in_cells.get(r, 0) for r in per_run} == per_run
    assert all(n == per_run.get(r, 0) for r, n in in_cells.items())


def test_groups_are_means_per_run_of_their_runs(
    fixtures: Fixtures, con: duckdb.DuckDBPyConnection
) -> None:
    sums: Counter[tuple[str, int, int, int]] = Counter()
    for strategy, carriers, ix, iy, ns in con.execute(
        "SELECT r.strategy, r.carriers, ix, iy, waiting_ns FROM heat_cells AS h "
        "JOIN runs AS r USING (run_id)"
    ).fetchall():
        sums[(strategy, carriers, ix, iy)] += ns
    runs = Counter(con.execute("SELECT strategy, carriers FROM runs").fetchall())
    groups = con.execute(
        "SELECT strategy, carriers, runs, ix, iy, waiting_s FROM heat_groups"
    ).fetchall()
    assert groups
    for strategy, carriers, n, ix, iy, waiting_s in groups:
        assert n == runs[(strategy, carriers)]
        assert waiting_s == sums[(strategy, carriers, ix, iy)] / (n * 1e9)

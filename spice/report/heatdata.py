"""The numbers of a congestion heat map, read from the SQL views of `views/heat.sql`.

A heat map shows one quantity per 0.25 m floor cell: `occupied` (carrier-seconds in the
cell), `waiting` (carrier-seconds stopped there with a task, not being processed) or
`contacts`. The numbers are always the views' (`heat_cells_over`, `heat_groups_over`),
so `spice plot --heat`, the campaign report and `spice sql` cannot disagree: a single log
is ingested into an in-memory database first, through the same ingest as `spice ingest`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import duckdb

from spice.analysis.ingest import ingest_into
from spice.errors import LogError, UsageError

__all__ = [
    "QUANTITIES",
    "HeatCells",
    "Quantity",
    "has_heat_views",
    "heat_of_groups",
    "heat_of_log",
    "quantity",
]


@dataclass(frozen=True)
class Quantity:
    """One quantity a heat map can show: its column in the views, its name and unit."""

    column: str
    label: str
    unit: str
    """Empty for counts, whose label is their unit."""


#: The quantities by the name `spice plot --heat` takes.
QUANTITIES: dict[str, Quantity] = {
    "occupied": Quantity("occupied_s", "time occupied", "carrier-s"),
    "waiting": Quantity("waiting_s", "time waiting", "carrier-s"),
    "contacts": Quantity("contacts", "contacts", ""),
}


def quantity(name: str) -> Quantity:
    """The quantity called `name`; UsageError naming the choices if there is none."""
    found = QUANTITIES.get(name)
    if found is None:
        raise UsageError(
            f"--heat {name!r}: expected one of {', '.join(QUANTITIES)} "
            "(time in the cell, time stopped there with a task, contacts there)."
        )
    return found


@dataclass(frozen=True)
class HeatCells:
    """One panel's numbers: the cells with a value above 0 and where they came from."""

    title: str
    cells: tuple[tuple[int, int, float], ...]
    """(ix, iy, value): the cell spans [ix, ix + 1) x [iy, iy + 1) times `cell_m`."""
    runs: int
    per_run: bool
    """Values are means per run of a group (else one run's)."""
    window_s: float
    """The longest of the panel's runs' windows, seconds."""
    strategy: str | None = None
    carriers: int | None = None
    file: str | None = None
    """A log of the panel's runs, for its scenario (the floor to draw under it)."""


def heat_of_log(log: str | os.PathLike[str], name: str, last_s: float | None) -> HeatCells:
    """One run's cells for quantity `name` over its last `last_s` s (None or 0: the whole
    run), through an in-memory ingest of the log; LogError if the log cannot be read."""
    path = Path(log)
    q = quantity(name)
    con = duckdb.connect(":memory:", config={"autoinstall_known_extensions": False})
    try:
        report = ingest_into(con, [path.resolve()])
        if report.failed:
            raise LogError(f"{path}: {report.failed[0][1]}")
        (run_id,) = con.execute("SELECT run_id FROM runs").fetchone() or ("?",)
        cells = _cells(con, f"SELECT ix, iy, {q.column} FROM heat_cells_over(?)", [last_s])
        window = _window_s(con, last_s)
        return HeatCells(str(run_id), cells, 1, False, window, file=str(path))
    finally:
        con.close()


def heat_of_groups(
    con: Any,
    name: str,
    last_s: float | None,
    *,
    strategy: str | None = None,
    carriers: int | None = None,
) -> list[HeatCells]:
    """One panel per strategy and carrier count of the database (those picked, if given),
    in strategy then carrier order; UsageError if the picks match no runs."""
    q = quantity(name)
    groups = con.execute(
        "SELECT strategy, carriers, count(*), min(file) FROM runs "
        "WHERE (? IS NULL OR strategy = ?) AND (? IS NULL OR carriers = ?) "
        "GROUP BY ALL ORDER BY strategy NULLS LAST, carriers NULLS LAST",
        [strategy, strategy, carriers, carriers],
    ).fetchall()
    if not groups:
        known = con.execute(
            "SELECT DISTINCT strategy || ' x ' || carriers FROM runs ORDER BY 1"
        ).fetchall()
        picked = " ".join(
            f"{flag} {value}"
            for flag, value in (("--strategy", strategy), ("--carriers", carriers))
            if value is not None
        )
        raise UsageError(
            f"{picked or 'the database'}: no runs; the database has "
            f"{', '.join(str(k) for (k,) in known) or 'no runs'} (strategy x carriers)."
        )
    sql = f"SELECT ix, iy, {q.column} FROM heat_groups_over(?) AS r {_GROUP}"
    panels = []
    for strat, count, runs, file in groups:
        cells = _cells(con, sql, [last_s, strat, count])
        title = f"{strat}, {count} carriers ({runs} run{'s' if runs != 1 else ''})"
        window = _window_s(con, last_s, _GROUP, [strat, count])
        panels.append(HeatCells(title, cells, runs, True, window, strat, count, file))
    return panels


def has_heat_views(con: Any) -> bool:
    """Whether the database has the heat views (one made by an older SPICE has not,
    until it is ingested into again)."""
    found = con.execute(
        "SELECT count(*) FROM duckdb_functions() WHERE function_name = 'heat_groups_over'"
    ).fetchone()
    return bool(found and found[0])


_GROUP = "WHERE r.strategy IS NOT DISTINCT FROM ? AND r.carriers IS NOT DISTINCT FROM ?"


def _cells(con: Any, sql: str, params: Sequence[Any]) -> tuple[tuple[int, int, float], ...]:
    rows = con.execute(sql + " ORDER BY ix, iy", list(params)).fetchall()
    return tuple((int(ix), int(iy), float(v)) for ix, iy, v in rows if v and v > 0)


def _window_s(con: Any, last_s: float | None, where: str = "", params: Sequence[Any] = ()) -> float:
    """The longest window among the runs `where` picks (all of them by default), seconds."""
    row = con.execute(
        "SELECT max(w.end_ns - w.start_ns) FROM run_window(?) AS w JOIN runs AS r "
        f"USING (run_id) {where}",
        [last_s, *params],
    ).fetchone()
    return 0.0 if row is None or row[0] is None else row[0] / 1e9

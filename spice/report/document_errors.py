"""Error counts by the categories of report 5.2.2, per run and in the tables 5.1-5.3.

The categories are rules over a run's events (`spice.analysis.taxonomy`, the
one implementation; the database has no table of them), so each run's log,
named by the database, is folded over the run's metrics window as read from
the database (`run_window`), the window `spice metrics` uses too. A log that
is gone, has changed since it was ingested (another SHA-256), or whose
scenario cannot be loaded (an imported recording has no simulated gantries)
has no counts; such runs are counted and named, never guessed at.

As in the report's tables, a category that does not apply to a column's
strategy (`taxonomy.applies`, by whether the registry says its plans are
stepped) is listed in the column's `not_applicable`; its count stays in
`counts`, so a count there is shown, not dropped.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from spice.analysis.ingest import file_digest
from spice.analysis.taxonomy import CATEGORIES, Gantries, NoFloor, applies, errors_of, stepped
from spice.errors import SpiceError
from spice.progress import progress as progress_bar
from spice.report.document_data import Dataset, Level, Run, level_key

__all__ = ["categories", "error_tables", "fold_errors"]


def fold_errors(
    data: Dataset, *, progress: bool = False
) -> tuple[dict[str, dict[str, int] | None], list[str]]:
    """Counts per category of every run (None where not computable), and why not."""
    from spice.log import LogReader

    floors: dict[tuple[str, bool], Gantries | NoFloor] = {}
    counts: dict[str, dict[str, int] | None] = {}
    why: dict[str, list[str]] = {}
    bar: Iterator[Run] = progress_bar(
        data.runs,
        desc="error categories",
        unit="run",
        file=sys.stderr,
        disable=not progress,
        leave=False,
    )
    for run in bar:
        reason = _unreadable(run)
        if reason is None and run.scenario is None:
            reason = "the run names no scenario (an imported recording has no simulated gantries)"
        if reason is not None:
            counts[run.run_id] = None
            why.setdefault(reason, []).append(run.run_id)
            continue
        assert run.scenario is not None
        try:
            with LogReader(run.file) as log:
                counts[run.run_id] = errors_of(log, run.window_ns, floors)
        except NoFloor as err:
            counts[run.run_id] = None
            why.setdefault(str(err), []).append(run.run_id)
        except SpiceError as err:
            counts[run.run_id] = None
            why.setdefault(f"its log cannot be read ({err})", []).append(run.run_id)
    notes = [
        f"{len(runs)} run(s) have no error counts: {reason}: {', '.join(runs)}."
        for reason, runs in why.items()
    ]
    return counts, notes


def _unreadable(run: Run) -> str | None:
    path = Path(run.file)
    if not path.is_file():
        return "the log the database names is missing"
    try:
        digest, _ = file_digest(path)
    except SpiceError:
        return "the log the database names cannot be read"
    if digest != run.digest:
        return "the log has changed since it was ingested (re-ingest it)"
    return None


def error_tables(data: Dataset, counts: dict[str, dict[str, int] | None]) -> list[dict[str, Any]]:
    """Tables 5.1-5.3: one per level combination of all factors but the first text one.

    Columns are the first text factor's levels (the strategies), rows the
    categories, cells the sums over the runs that have counts; `counted_s` is
    the length of those runs' metrics windows together, what the counts are of.
    """
    names = [f.name for f in data.factors]
    text = [f.name for f in data.factors if not f.numeric]
    column = text[0] if text else None
    tables: dict[tuple[Level, ...], dict[Level, list[Run]]] = {}
    for run in data.runs:
        rest = tuple(run.levels[n] for n in names if n != column)
        tables.setdefault(rest, {}).setdefault(
            None if column is None else run.levels[column], []
        ).append(run)
    out = []
    others = [n for n in names if n != column]
    for rest in sorted(tables, key=lambda k: tuple(level_key(v) for v in k)):
        columns = []
        for level in sorted(tables[rest], key=level_key):
            runs = tables[rest][level]
            counted = [counts[r.run_id] for r in runs if counts.get(r.run_id) is not None]
            sums = {c: sum(int(k[c]) for k in counted if k is not None) for c in CATEGORIES}
            seconds = sum(
                (r.window_ns[1] - r.window_ns[0]) / 1e9
                for r in runs
                if counts.get(r.run_id) is not None
            )
            columns.append(
                {
                    "level": level,
                    "runs": len(runs),
                    "counted": len(counted),
                    "counted_s": seconds,
                    "counts": sums,
                    "not_applicable": not_applicable(runs),
                }
            )
        where = dict(zip(others, rest, strict=True))
        out.append({"where": where, "factor": column, "columns": columns})
    return out


def not_applicable(runs: list[Run]) -> list[str]:
    """The categories that do not apply to the strategy of `runs`, in the report's order.

    None do when the runs' strategies are unknown to the registry or mix stepped
    and path planners: a '-' is only put where the report would put one.
    """
    kinds = {None if r.strategy is None else stepped(r.strategy) for r in runs}
    if len(kinds) != 1:
        return []
    (kind,) = kinds
    return [] if kind is None else [c for c in CATEGORIES if not applies(c, kind)]


def categories() -> list[str]:
    """The categories of report 5.2.2, in its order."""
    return list(CATEGORIES)

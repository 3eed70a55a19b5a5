"""The report's counterfactuals of real runs: each recorded run beside what-ifs of it.

A real run re-planned with another strategy (`spice replan REAL --strategy S
[--from T] --seeds N`) is one sample per seed past its fork: the simulator
draws its own noise. For every real run in the source that has
counterfactuals, and every setting they were made with (strategy, queues,
allocator, priority, fork time), the section sets the real run's metrics
beside the counterfactuals' spread (n, mean, standard deviation, min, median,
max) and says where the real value falls; all over the same window, from the
fork to the end (the whole run when there is no fork), so the history the two
share is not counted. It also counts the poses moved to fit the strategy at
the fork (`moved_to_fit`).
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from typing import Any

from spice.report.document_blocks import Block, Heading, Paragraph, Table, fmt_num

__all__ = ["counterfactual_blocks", "counterfactuals"]

_SETTINGS = ("strategy", "queues", "allocator", "priority")
_HEADER = ["metric", "recorded", "n", "mean", "sd", "min", "median", "max", "recorded's percentile"]


def counterfactuals(con: Any, metrics: Sequence[str]) -> list[dict[str, Any]]:
    """The counterfactual groups of the source's real runs (empty when there are none)."""
    cols = {row[0] for row in con.execute("SELECT column_name FROM (DESCRIBE runs)").fetchall()}
    if not {"origin", "parent_run", "fork_ns"} <= cols:
        return []
    rows = con.execute(
        "SELECT c.run_id, c.parent_run, c.fork_ns, c.seed, c.config::VARCHAR, "
        "p.first_ns, p.last_ns FROM runs AS c JOIN runs AS p ON c.parent_run = p.run_id "
        "WHERE p.origin = 'real' AND c.origin = 'sim' ORDER BY c.parent_run, c.run_id"
    ).fetchall()
    if not rows:
        return []
    moved = dict(
        con.execute(
            "SELECT run_id, count(*) FROM faults_injected WHERE kind = 'moved_to_fit' "
            "GROUP BY run_id"
        ).fetchall()
    )
    groups: dict[tuple[Any, ...], dict[str, Any]] = {}
    for run_id, parent, fork_ns, seed, config, first_ns, last_ns in rows:
        settings = _settings(config)
        key = (parent, fork_ns, *(settings.get(s) for s in _SETTINGS))
        group = groups.setdefault(
            key,
            {
                "real_run": parent,
                "fork_s": None if fork_ns is None else fork_ns / 1e9,
                "settings": settings,
                "window_s": (last_ns - (first_ns if fork_ns is None else fork_ns)) / 1e9,
                "runs": [],
            },
        )
        group["runs"].append({"run_id": run_id, "seed": seed, "moved": moved.get(run_id, 0)})
    out = []
    for group in groups.values():
        window = group["window_s"]
        values = _metrics(con, window, [group["real_run"], *(r["run_id"] for r in group["runs"])])
        group["metrics"] = [
            _spread(m, values.get(group["real_run"], {}).get(m),
                    [values.get(r["run_id"], {}).get(m) for r in group["runs"]])
            for m in metrics
        ]  # fmt: skip
        out.append(group)
    return out


def _settings(config: str | None) -> dict[str, Any]:
    try:
        parsed = json.loads(config) if config else {}
    except ValueError:
        parsed = {}
    return {s: parsed.get(s) for s in _SETTINGS} if isinstance(parsed, dict) else {}


def _metrics(con: Any, window_s: float, run_ids: list[str]) -> dict[str, dict[str, Any]]:
    cursor = con.execute(
        "SELECT * FROM run_metrics_over(?) WHERE run_id IN (SELECT unnest(?))",
        [window_s, run_ids],
    )
    names = [d[0] for d in cursor.description]
    return {row[0]: dict(zip(names, row, strict=True)) for row in cursor.fetchall()}


def _spread(metric: str, real: Any, values: list[Any]) -> dict[str, Any]:
    found = [float(v) for v in values if v is not None]
    row: dict[str, Any] = {"name": metric, "real": None if real is None else float(real)}
    row["n"] = len(found)
    if found:
        row.update(
            mean=statistics.fmean(found),
            sd=statistics.stdev(found) if len(found) > 1 else None,
            min=min(found),
            median=statistics.median(found),
            max=max(found),
        )
    if found and real is not None:
        below = sum(v < float(real) for v in found)
        ties = sum(v == float(real) for v in found)
        row["real_percentile"] = 100.0 * (below + 0.5 * ties) / len(found)
        row["real_is"] = (
            "below every counterfactual"
            if float(real) < min(found)
            else "above every counterfactual"
            if float(real) > max(found)
            else "within the counterfactuals' range"
        )
    return row


def counterfactual_blocks(report: dict[str, Any]) -> list[Block]:
    """The section's blocks: one table per real run and setting."""
    groups = report.get("counterfactuals") or []
    if not groups:
        return []
    out: list[Block] = [
        Heading("Counterfactuals of real runs", 2),
        Paragraph(
            "Each recorded run beside its re-plans in the simulator (spice replan --from T "
            "--seeds N), over the same window: from the fork to the end of the recording. Past "
            "the fork a counterfactual is one sample per seed; the recorded value is set "
            "against their spread, with its percentile among them."
        ),
    ]
    for g in groups:
        s = g["settings"]
        what = ", ".join(f"{k} {v}" for k, v in s.items() if v not in (None, ""))
        fork = "from the start" if g["fork_s"] is None else f"forked at {g['fork_s']:g} s"
        moved = sum(r["moved"] for r in g["runs"])
        rows = [
            [
                m["name"],
                fmt_num(m["real"]),
                str(m["n"]),
                fmt_num(m.get("mean")),
                fmt_num(m.get("sd")),
                fmt_num(m.get("min")),
                fmt_num(m.get("median")),
                fmt_num(m.get("max")),
                "n/a" if m.get("real_percentile") is None else f"{m['real_percentile']:.0f}",
            ]
            for m in g["metrics"]
        ]
        out.append(
            Table(
                f"{g['real_run']} and {len(g['runs'])} counterfactuals ({what}), {fork}; "
                f"window {g['window_s']:.1f} s",
                [_HEADER],
                rows,
                note=f"{moved} poses moved to fit the strategy at the fork, over "
                f"{len(g['runs'])} counterfactuals (FaultInjected moved_to_fit).",
            )
        )
    return out

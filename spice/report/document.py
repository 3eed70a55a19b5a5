"""`spice report`: a campaign's statistics as report.json, report.html and report.pdf.

`build_report` computes every number once into one JSON-ready dict (the
content of report.json: the campaign, its protocol as the runs record it
(`document_protocol`), per metric the groups, assumptions, comparisons (each
naming its test and direction), Holm-adjusted p-values and a finding, the
error tables, the congestion heat map's cells (`heat`, `document_heat`), with a
reference the `replication` of its findings (`replication`), and the per-run
metrics all of it was computed from). The
HTML and PDF are drawn from that dict (`document_model`), so the three files
cannot disagree.

`write_report` writes the three files under temporary names in the output
folder and renames them into place only when all three are complete, so a
failure never leaves a half-written report (nor an output folder it made).
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from spice import __version__
from spice.report.document_counterfactuals import counterfactuals
from spice.report.document_data import Dataset, ReportError, load_dataset, open_source
from spice.report.document_errors import categories, error_tables, fold_errors
from spice.report.document_heat import heat_section
from spice.report.document_html import render_html
from spice.report.document_model import blocks
from spice.report.document_pdf import render_pdf
from spice.report.document_protocol import protocol, read_setups, with_setups
from spice.report.document_stats import analyse_metric
from spice.report.reference import Reference, load_reference
from spice.report.replication import replicate
from spice.report.stats import ALPHA

__all__ = [
    "FILES",
    "SCHEMA_VERSION",
    "build_report",
    "check_output",
    "make_report",
    "to_json",
    "write_report",
]

SCHEMA_VERSION = 2
"""Raised when a key of report.json changes meaning or goes away (2: `protocol`, the
`replication` of `--compare-with`, the error columns' `not_applicable` and `counted_s`,
each comparison's `test` and `direction`)."""

FILES = ("report.json", "report.html", "report.pdf")
TITLE = "SPICE campaign report"


def build_report(
    data: Dataset, *, progress: bool = False, reference: Reference | None = None
) -> dict[str, Any]:
    """Every number of the report, with the per-run metrics they come from; with a
    `reference`, its findings and error tables set beside them (`replication`)."""
    counts, error_notes = fold_errors(data, progress=progress)
    lengths = [(r.window_ns[1] - r.window_ns[0]) / 1e9 for r in data.runs]
    campaign = {
        "runs": len(data.runs),
        "factors": [
            {"name": f.name, "levels": list(f.levels), "numeric": f.numeric} for f in data.factors
        ],
        "constant": data.constant,
        "dropped": data.dropped,
        "durations_s": list(data.durations_s),
        "window": {"last_s": data.last_s, "length_s": {"min": min(lengths), "max": max(lengths)}},
    }
    report: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "generator": f"spice {__version__}",
        "source": {"path": data.source, "kind": data.kind},
        "alpha": ALPHA,
        "campaign": campaign,
        "protocol": protocol(data),
        "metrics": [analyse_metric(data, m) for m in data.metrics],
        "errors": {
            "categories": categories(),
            "tables": error_tables(data, counts),
            "notes": error_notes,
        },
    }
    if reference is not None:
        report["replication"] = replicate(reference, report)
    report["runs"] = [
        {
            "run_id": r.run_id,
            "file": r.file,
            "levels": r.levels,
            "window_s": [r.window_ns[0] / 1e9, r.window_ns[1] / 1e9],
            "seed": r.seed,
            "config": _config(r.config),
            "setup": r.setup,
            "metrics": r.metrics,
            "errors_by_category": counts.get(r.run_id),
        }
        for r in data.runs
    ]
    return report


def _config(text: str | None) -> dict[str, Any] | None:
    """A run's RunConfig JSON as an object (None if it has none or it is not JSON)."""
    try:
        config = json.loads(text) if text else None
    except ValueError:
        return None
    return config if isinstance(config, dict) else None


def to_json(report: dict[str, Any]) -> str:
    """report.json's text: keys in the order built, NaN and infinities as null."""
    return json.dumps(_clean(report), indent=2, allow_nan=False) + "\n"


def _clean(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    if hasattr(value, "item"):  # a numpy scalar
        return _clean(value.item())
    number = float(value)
    return number if math.isfinite(number) else None


def check_output(out_dir: str | os.PathLike[str]) -> Path:
    """`out_dir` as a Path; ReportError if the report's files could not be put there."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ReportError(f"-o {out}: is a file; expected a folder for the report")
    for name in FILES:
        if (out / name).is_dir():
            raise ReportError(f"{out / name}: is a folder; remove it or choose another -o")
    return out


def write_report(report: dict[str, Any], out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the three files into `out_dir` (made if missing) atomically; their paths."""
    out = check_output(out_dir)
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ReportError(f"-o {out}: cannot make the folder: {err.strerror}") from err
    parts = {name: out / f".{name}.part" for name in FILES}
    try:
        text = to_json(report)
        parts["report.json"].write_text(text, encoding="utf-8")
        content = blocks(json.loads(text))  # draw from exactly what the JSON says
        parts["report.html"].write_text(render_html(content, TITLE), encoding="utf-8")
        render_pdf(content, parts["report.pdf"], TITLE)
        for name, part in parts.items():
            os.replace(part, out / name)
    except BaseException as err:
        for part in parts.values():
            part.unlink(missing_ok=True)
        if made:
            shutil.rmtree(out, ignore_errors=True)
        if isinstance(err, OSError):
            raise ReportError(f"{out}: cannot write the report: {err}") from err
        raise
    return [out / name for name in FILES]


def make_report(
    source: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    metrics: Sequence[str] = (),
    last_s: float | None = 600.0,
    progress: bool = False,
    compare_with: str | None = None,
) -> tuple[dict[str, Any], list[Path]]:
    """Read `source`, compute the report and write it; the report dict and the files.

    `compare_with` names a shipped reference (`paper`) or is the path of one.
    """
    check_output(out_dir)  # before minutes of work, not after
    reference = None if compare_with is None else load_reference(compare_with)
    con, kind = open_source(source, progress=progress)
    try:
        data = load_dataset(con, str(Path(source).resolve()), kind, metrics, last_s)
        data = with_setups(data, read_setups(con))
        report = build_report(data, progress=progress, reference=reference)
        runs = report.pop("runs")  # the per-run list stays last
        report["heat"] = heat_section(con, data)
        found = counterfactuals(con, data.metrics)
        if found:
            report["counterfactuals"] = found
        report["runs"] = runs
    finally:
        con.close()
    return report, write_report(report, out_dir)

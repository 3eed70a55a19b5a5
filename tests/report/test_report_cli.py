"""`spice report` as a user runs it: sources, options, one-line errors, nothing half-done."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import duckdb
import pytest

from spice.analysis.database import connect_for_ingest, create_schema
from spice.cli import main
from spice.report.document import FILES


def fails(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """Run `spice ARGS`, expect exit 2 and one line on stderr; that line."""
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("spice: error: ") and "\n" not in err, err
    return err


def test_a_missing_source_is_one_line_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    err = fails(["report", str(tmp_path / "nope"), "-o", str(out)], capsys)
    assert "nope: no such campaign folder" in err
    assert not out.exists()


def test_a_folder_without_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("no runs here")
    err = fails(["report", str(tmp_path / "empty"), "-o", str(tmp_path / "out")], capsys)
    assert "without runs.duckdb or .mcap runs" in err
    assert not (tmp_path / "out").exists()


def test_a_database_without_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "empty.duckdb"
    con = connect_for_ingest(db)
    create_schema(con)
    con.close()
    err = fails(["report", str(db), "-o", str(tmp_path / "out")], capsys)
    assert "has no runs" in err
    other = tmp_path / "other.duckdb"
    duckdb.connect(str(other)).execute("CREATE TABLE t (x INT)").close()
    err = fails(["report", str(other), "-o", str(tmp_path / "out")], capsys)
    assert "not a runs database" in err
    text = tmp_path / "runs.csv"
    text.write_text("a,b\n")
    assert "expected a campaign folder" in fails(["report", str(text), "-o", "x"], capsys)
    assert not (tmp_path / "out").exists()


def test_a_failure_leaves_an_earlier_report_alone(
    campaign: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    for name in FILES:
        (out / name).write_text(f"old {name}")
    fails(["report", str(campaign), "-o", str(out), "--metric", "speed"], capsys)
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)
    assert all((out / n).read_text() == f"old {n}" for n in FILES)


def test_a_report_that_cannot_be_placed_writes_none_of_its_files(
    campaign: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    (out / "report.pdf").mkdir(parents=True)
    err = fails(["report", str(campaign), "-o", str(out), "--no-progress"], capsys)
    assert "report.pdf: is a folder" in err
    assert [p.name for p in out.iterdir()] == ["report.pdf"]
    afile = tmp_path / "afile"
    afile.write_text("")
    assert "is a file" in fails(["report", str(campaign), "-o", str(afile)], capsys)


def test_an_unknown_metric_lists_the_valid_ones(
    campaign: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = fails(["report", str(campaign), "-o", str(tmp_path / "o"), "--metric", "speed"], capsys)
    assert "--metric speed" in err
    for valid in ("contacts", "errors", "mean_task_time_s", "tasks_completed"):
        assert valid in err
    assert "run_id" not in err.split("expected one of")[1]  # not a numeric column
    err = fails(["report", str(campaign), "-o", str(tmp_path / "o"), "--last", "-5"], capsys)
    assert "--last -5" in err


def test_a_folder_of_logs_is_ingested_in_memory(
    campaign: Path, report_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    logs = tmp_path / "logs"
    logs.mkdir()
    chosen = sorted(campaign.glob("*.mcap"))[:6]  # fpsp-sq: 3 and 5 carriers
    for log in chosen:
        shutil.copy(log, logs / log.name)
    out = tmp_path / "out"
    assert main(["report", str(logs), "-o", str(out), "--no-progress"]) == 0
    assert "6 runs" in capsys.readouterr().out
    assert sorted(p.name for p in logs.iterdir()) == sorted(p.name for p in chosen)
    report: dict[str, Any] = json.loads((out / "report.json").read_text())
    assert report["source"]["kind"] == "logs"
    # One strategy: it is constant, not a factor, and no pairwise comparison is made.
    assert [f["name"] for f in report["campaign"]["factors"]] == ["carriers"]
    assert report["campaign"]["constant"]["strategy"] == "fpsp-sq"
    assert all(m["pairs"] == [] for m in report["metrics"])
    full: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    metrics = {r["run_id"]: r["metrics"] for r in full["runs"]}
    for run in report["runs"]:
        five = {k: v for k, v in metrics[run["run_id"]].items() if k in run["metrics"]}
        assert run["metrics"] == five


def test_error_counts_are_those_of_spice_metrics(
    report_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    totals: dict[tuple[int, str], dict[str, int]] = {}
    for run in report["runs"]:
        assert main(["metrics", run["file"], "--json"]) == 0
        counts = json.loads(capsys.readouterr().out)["errors_by_category"]
        assert run["errors_by_category"] == counts
        key = (run["levels"]["carriers"], run["levels"]["strategy"])
        cell = totals.setdefault(key, dict.fromkeys(counts, 0))
        for category, n in counts.items():
            cell[category] += n
    for table in report["errors"]["tables"]:
        for column in table["columns"]:
            key = (table["where"]["carriers"], column["level"])
            assert column["counts"] == totals[key]
            assert column["runs"] == column["counted"] == 3
    assert report["errors"]["notes"] == []

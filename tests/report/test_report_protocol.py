"""The protocol section: what the runs record of how they were made, enough to make one again.

Groups, seeds, the staggered start and the operator's lifts are read from
the database here with this test's own SQL; the command the report gives is
run, and must make the same events as the campaign's log.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path
from typing import Any

import duckdb
import pytest

from spice.cli import main
from spice.kernel.strategies import strategy
from tests.report.test_report_findings import html_text
from tests.report.test_report_render import pdf_text


@pytest.fixture(scope="module")
def report(report_dir: Path) -> dict[str, Any]:
    loaded: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    return loaded


def query(db: Path, sql: str) -> list[tuple[Any, ...]]:
    con = duckdb.connect(str(db), read_only=True)
    try:
        rows: list[tuple[Any, ...]] = con.execute(sql).fetchall()
        return rows
    finally:
        con.close()


def test_groups_seeds_start_and_lifts_are_the_databases(
    report: dict[str, Any], campaign: Path
) -> None:
    db = campaign / "runs.duckdb"
    p = report["protocol"]
    runs = query(db, "SELECT strategy, carriers, seed, run_id FROM runs ORDER BY run_id")
    for group in p["groups"]:
        mine = [r for r in runs if (r[0], r[1]) == tuple(group["levels"].values())]
        assert group["runs"] == len(mine) == 3
        assert group["seeds"] == [r[2] for r in mine]
        lifts = query(
            db,
            "SELECT count(*) FROM faults_injected JOIN runs USING (run_id) WHERE kind = "
            f"'moved_clear' AND strategy = '{mine[0][0]}' AND carriers = {mine[0][1]}",
        )[0][0]
        assert group["rescues"] == lifts
    assert p["runs_per_group"] == {"min": 3, "max": 3}
    assert p["seeds"]["recorded"] == p["seeds"]["distinct"] == len(runs)
    joined = dict(query(db, "SELECT run_id, max(t_ns) / 1e9 FROM fleet_carrier_joined GROUP BY 1"))
    assert p["start"]["last_switched_on_s"]["max"] == max(joined.values())
    assert p["start"]["all_switched_on"] == len(runs)
    for run in report["runs"]:
        assert run["setup"]["last_switched_on_s"] == joined[run["run_id"]]
        assert run["config"]["seed"] == run["seed"]
    # Which strategies the operator rescues is the registry's word.
    assert p["operator"]["rescues"] == {
        name: strategy(name).rescues for name in p["operator"]["rescues"]
    }
    assert p["operator"]["lifts"] == sum(g["rescues"] for g in p["groups"])
    assert p["settings"]["duration_s"] == [60.0] and p["settings"]["scenario"] == ["lab"]


def test_the_html_and_pdf_have_the_protocol(report: dict[str, Any], report_dir: Path) -> None:
    for text in (html_text(report_dir), pdf_text((report_dir / "report.pdf").read_bytes())):
        flat = " ".join(text.split())
        assert "Protocol: how the runs were made" in flat
        assert "Table P.1: the groups of runs" in flat
        assert "spice.campaign.plan.run_seed" in flat
        for group in report["protocol"]["groups"]:
            assert str(group["seeds"][0]) in flat


def test_the_command_it_gives_makes_the_same_run(
    report: dict[str, Any], report_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = " ".join(html_text(report_dir).split())
    command = text.split("To run one again: ", 1)[1].split(" makes the events of run ")[0]
    args = shlex.split(command)
    assert args[:2] == ["spice", "run"]
    out = tmp_path / "again.mcap"
    args[args.index("-o") + 1] = str(out)
    assert main(args[1:]) == 0
    run = report["runs"][0]
    assert f"run {run['run_id']} again" in text
    capsys.readouterr()
    events = []
    for log in (out, Path(run["file"])):
        assert main(["events", str(log)]) == 0
        events.append(capsys.readouterr().out)
    assert events[0] == events[1] and events[0].count("\n") > 100


def test_the_run_profiles_are_listed_with_every_value(
    report: dict[str, Any], campaign: Path, report_dir: Path
) -> None:
    from spice.log import LogReader

    recorded = {}
    for run_id, file, profile in query(
        campaign / "runs.duckdb", "SELECT run_id, file, profile FROM runs"
    ):
        with LogReader(file) as log:
            params = log.run_metadata().profile_params
        assert params is not None and json.loads(profile) == json.loads(params)
        recorded[run_id] = json.loads(params)
    made = report["protocol"]["profiles"]["made"]
    assert report["protocol"]["profiles"]["unrecorded"] == 0
    assert sum(p["runs"] for p in made) == len(recorded)
    for p in made:
        same = [r for r in recorded.values() if r["name"] == p["name"]]
        flat = {
            f"{s}.{k}": v for s, t in same[0].items() if isinstance(t, dict) for k, v in t.items()
        }
        assert p["values"] == flat and len(flat) > 20
    for text in (html_text(report_dir), pdf_text((report_dir / "report.pdf").read_bytes())):
        flat_text = " ".join(text.split())
        assert "Table P.2: the run profiles" in flat_text
        assert (
            "localisation.noise_m" in flat_text and "defects.stap_ready_at_queue_point" in flat_text
        )

"""Issue 17 item 9: runs that differ in any setting get different ids, so `spice ingest`
keeps them all; a run with every default keeps the id it always had."""

from __future__ import annotations

from pathlib import Path

import duckdb
import pytest

from spice.cli import main
from spice.kernel.config import RunConfig
from spice.runtime.simulation import run_id, simulate
from spice.scenario import load_scenario

LAB = load_scenario("lab")


def test_every_setting_that_differs_from_its_default_is_in_the_id() -> None:
    base = RunConfig(strategy="fpsp-sq", seed=3)
    assert run_id(base, LAB, 5) == "lab-fpsp-sq-5-s3"
    variants = [
        RunConfig(strategy="fpsp-sq", seed=3, allocator="shortest-wait"),
        RunConfig(strategy="fpsp-sq", seed=3, priority="promote-on-fail"),
        RunConfig(strategy="fpsp-sq", seed=3, duration_s=300.0),
        RunConfig(strategy="fpsp-sq", seed=3, period_ms=50),
        RunConfig(strategy="fpsp-sq", seed=3, profile="lab"),
    ]
    ids = [run_id(c, LAB, 5) for c in variants]
    assert len(set(ids)) == len(ids) and run_id(base, LAB, 5) not in ids
    assert ids[-1] == "lab-fpsp-sq-5-s3-lab" and ids[2] == "lab-fpsp-sq-5-s3-d300"


def test_runs_differing_only_in_their_profile_are_both_ingested(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for profile in ("ideal", "lab"):
        config = RunConfig(carriers=2, duration_s=20.0, seed=2, profile=profile)
        simulate(config, tmp_path / f"{profile}.mcap")
    db = tmp_path / "runs.duckdb"
    assert main(["ingest", str(tmp_path), "--db", str(db)]) == 0
    capsys.readouterr()
    with duckdb.connect(str(db), read_only=True) as con:
        rows = con.execute("SELECT run_id FROM runs ORDER BY run_id").fetchall()
    assert rows == [("lab-stap-2-s2-d20",), ("lab-stap-2-s2-d20-lab",)]

"""`spice export`: the tables of ingest as Parquet, hive-partitioned by strategy and carriers."""

from __future__ import annotations

from pathlib import Path

import duckdb

from tests.analysis.conftest import Fixtures, spice


def test_the_tables_as_partitioned_parquet(fixtures: Fixtures, tmp_path: Path) -> None:
    out = tmp_path / "parquet"
    result = spice("export", *map(str, fixtures.simulated), "--parquet", str(out))
    assert result.returncode == 0, result.stderr
    assert "of 3 runs" in result.stdout
    parts = sorted(
        p.relative_to(out / "fleet_pose").parent.as_posix()
        for p in out.glob("fleet_pose/**/*.parquet")
    )
    assert parts == [
        "strategy=stap/carriers=3",
        "strategy=stap/carriers=4",
        "strategy=stap/carriers=5",
    ]
    con = duckdb.connect()
    con.execute(f"ATTACH '{fixtures.db}' AS db (READ_ONLY)")
    files = ", ".join(f"'{p}'" for p in fixtures.simulated)
    con.execute(f"CREATE TEMP VIEW chosen AS SELECT * FROM db.runs WHERE file IN ({files})")

    def exported(table: str, columns: str) -> list[tuple[object, ...]]:
        parquet = f"read_parquet('{out}/{table}/**/*.parquet', hive_partitioning = true)"
        return con.execute(f"SELECT {columns} FROM {parquet} GROUP BY ALL ORDER BY ALL").fetchall()

    def ingested(table: str, columns: str) -> list[tuple[object, ...]]:
        rows = f"db.{table} JOIN chosen USING (run_id)" if table != "runs" else "chosen"
        return con.execute(f"SELECT {columns} FROM {rows} GROUP BY ALL ORDER BY ALL").fetchall()

    for table in ("runs", "fleet_pose", "traffic_plan", "production_task_completed"):
        per_part = "strategy, carriers, count(*)"
        assert exported(table, per_part) == ingested(table, per_part), table
    poses = "run_id, seq, t_ns, carrier, x, y, theta"
    assert exported("fleet_pose", poses) == ingested("fleet_pose", poses)
    plans = "run_id, seq, waypoints"
    assert exported("traffic_plan", plans) == ingested("traffic_plan", plans)
    con.close()


def test_an_existing_export_is_kept_unless_forced(fixtures: Fixtures, tmp_path: Path) -> None:
    out = tmp_path / "parquet"
    run = str(fixtures.simulated[2])
    assert spice("export", run, "--parquet", str(out), "--no-progress").returncode == 0
    again = spice("export", run, "--parquet", str(out), "--no-progress")
    assert again.returncode == 2 and "--force" in again.stderr
    assert spice("export", run, "--parquet", str(out), "--force").returncode == 0
    assert len(list(out.glob("fleet_pose/**/*.parquet"))) == 1

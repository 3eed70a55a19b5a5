"""Real and simulated runs side by side in one report: the factor `origin` (issue 8, item 2).

Three lab recordings (`tests.ros2.bags`, six carriers, different seeds,
Humble sqlite3 bags) imported as STAP runs, and three STAP simulations of six
carriers over the same 240 s, in one database. The report must group them by
`origin` alone (the recordings' lengths differ, which is no factor: a
simulated run's duration is a setting, a recording's is not), count each
group right, compare real against sim with p-values that scipy gives again
from the database, and say both levels in its HTML.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

from spice.analysis.ingest import ingest_runs
from spice.cli import main
from spice.kernel.config import RunConfig
from spice.ros2.importer import import_bag
from spice.runtime.simulation import simulate
from tests.report.test_report_pvalues import FIVE, Oracle, Path_, close, p_paths, runs_from_db
from tests.ros2.bags import write_bag

CARRIERS = 6  # the fixtures' default: the lab's six PolyBots
DURATION_S = 240.0
REAL_SEEDS = (11, 12, 13)
SIM_SEEDS = (21, 22, 23)


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(the database, the report folder) of three real and three simulated runs."""
    root = tmp_path_factory.mktemp("origin")
    logs = []
    for seed in REAL_SEEDS:
        bag = write_bag(root / f"bag-{seed}", storage="sqlite3", seed=seed, duration_s=DURATION_S)
        assert bag.counts["/tf"] > 0
        log = root / f"real-{seed}.mcap"
        import_bag(bag.path, log, strategy="stap")
        logs.append(log)
    for seed in SIM_SEEDS:
        log = root / f"sim-{seed}.mcap"
        config = RunConfig(strategy="stap", carriers=CARRIERS, duration_s=DURATION_S, seed=seed)
        simulate(config, log)
        logs.append(log)
    db = root / "runs.duckdb"
    ingested = ingest_runs(logs, db)
    assert not ingested.failed and len(ingested.added) == len(logs)
    out = root / "report"
    assert main(["report", str(db), "-o", str(out), "--no-progress"]) == 0
    return db, out


@pytest.fixture(scope="module")
def report(made: tuple[Path, Path]) -> dict[str, Any]:
    loaded: dict[str, Any] = json.loads((made[1] / "report.json").read_text())
    return loaded


def rows_from_db(db: Path) -> list[dict[str, Any]]:
    """Each run's origin, settings and metrics over the report's window, by this test's SQL."""
    return runs_from_db(db, "r.origin, r.strategy, r.carriers, r.duration_s")


def test_origin_is_the_one_factor_with_both_levels(
    report: dict[str, Any], made: tuple[Path, Path]
) -> None:
    rows = rows_from_db(made[0])
    assert sorted(r["origin"] for r in rows) == ["real"] * 3 + ["sim"] * 3
    # The recordings each last a little longer than the script: their lengths differ.
    assert len({r["duration_s"] for r in rows if r["origin"] == "real"}) > 1
    campaign = report["campaign"]
    assert campaign["runs"] == len(rows)
    assert campaign["factors"] == [{"name": "origin", "levels": ["real", "sim"], "numeric": False}]
    assert campaign["constant"]["strategy"] == "stap"
    assert campaign["constant"]["carriers"] == CARRIERS
    # Settings of simulated runs only (a real run has none) vary with the origin alone.
    assert campaign["dropped"] == {"duration_s": "origin", "profile": "origin"}
    by_id = {r["run_id"]: r for r in rows}
    assert {r["run_id"]: r["levels"] for r in report["runs"]} == {
        run_id: {"origin": r["origin"]} for run_id, r in by_id.items()
    }


def test_each_group_counts_its_runs(report: dict[str, Any], made: tuple[Path, Path]) -> None:
    rows = rows_from_db(made[0])
    assert [m["name"] for m in report["metrics"]] == list(FIVE)
    for metric in report["metrics"]:
        want = {
            origin: sum(r["origin"] == origin and r[metric["name"]] is not None for r in rows)
            for origin in ("real", "sim")
        }
        assert want == {"real": 3, "sim": 3}, metric["name"]
        assert {g["levels"]["origin"]: g["n"] for g in metric["groups"]} == want
        assert [g["levels"] for g in metric["groups"]] == [{"origin": "real"}, {"origin": "sim"}]
    for table in report["errors"]["tables"]:
        assert table["factor"] == "origin"
        assert [(c["level"], c["runs"]) for c in table["columns"]] == [("real", 3), ("sim", 3)]


def test_real_against_sim_with_the_p_values_of_scipy(
    report: dict[str, Any], made: tuple[Path, Path]
) -> None:
    rows = rows_from_db(made[0])
    checked: dict[Path_, float | None] = {}
    for i, metric in enumerate(report["metrics"]):
        ((pair),) = metric["pairs"]
        assert (pair["factor"], pair["a"], pair["b"], pair["where"]) == (
            "origin",
            "real",
            "sim",
            {},
        )
        assert pair["n"] == [3, 3]
        assert metric["omnibus"] == []  # origin is text: compared pair by pair
        oracle = Oracle(rows, metric["name"], ("metrics", i))
        oracle.check(metric)
        checked.update(oracle.checked)
    found = dict(p_paths(report))
    assert set(found) == set(checked), "p-values in report.json that no check covered"
    wrong = {path: (found[path], want) for path, want in checked.items()}
    assert not {k: v for k, v in wrong.items() if not close(*v)}
    applying = [found[("metrics", i, "pairs", 0, "p")] for i in range(len(FIVE))]
    assert all(p is not None for p in applying)  # every metric differs somewhere: all tested


class _Text(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.parts: list[str] = []

    def handle_data(self, data: str) -> None:
        self.parts.append(data)


def test_the_html_names_both_levels(made: tuple[Path, Path]) -> None:
    parser = _Text()
    parser.feed((made[1] / "report.html").read_text(encoding="utf-8"))
    text = re.sub(r"\s+", " ", " ".join(parser.parts))
    assert "factor origin real, sim (compared pairwise)" in text
    # The pair table of each metric and appendix A's table.
    assert text.count("real vs sim") >= len(FIVE) + 1
    assert re.search(r"Table E\.1: errors error category real sim ", text)

"""Every p-value of report.json, recomputed with scipy and statsmodels from the database.

The per-run metrics are read from the campaign's DuckDB file here, with SQL
of this test's own (not from report.json), and each test is run again
directly: Shapiro-Wilk, Bartlett, Student t, Mann-Whitney U with continuity
correction, one-way ANOVA, Kruskal-Wallis, Tukey HSD, Dunn's z with Holm,
and Holm over each metric's family. The replication's p-values are checked
too: SPICE's from the database again, the report's against the shipped
reference file read here with tomllib. A walk over the JSON finds every key
that holds a p-value; each must have been checked, to 1e-9.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import duckdb
import numpy as np
import pytest
from scipy import stats as sps
from statsmodels.stats.multitest import multipletests

import spice
from tests.report.conftest import EXTRA

PAPER = Path(spice.__file__).parent / "data" / "reference" / "paper.toml"

FIVE = (
    "tasks_completed",
    "mean_task_time_s",
    "mean_cycle_time_s",
    "mean_occupancy_pct",
    "mean_enqueued_time_s",
)
ALPHA = 0.05
Path_ = tuple[Any, ...]


def runs_from_db(db: Path, settings: str = "r.strategy, r.carriers") -> list[dict[str, Any]]:
    """Each run's `settings` (columns of `runs AS r`) and metrics over 600 s, by this SQL."""
    con = duckdb.connect(str(db), read_only=True, config={"threads": 1})  # as the report
    try:
        cur = con.execute(
            f"SELECT {settings}, m.* FROM runs AS r "
            "JOIN run_metrics_over(600) AS m USING (run_id) ORDER BY run_id"
        )
        names = [d[0] for d in cur.description]
        return [dict(zip(names, row, strict=True)) for row in cur.fetchall()]
    finally:
        con.close()


def p_paths(node: Any, path: Path_ = ()) -> Iterator[tuple[Path_, Any]]:
    """Every value stored under a key named `p` or `..._p` (dict values included)."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key == "p" or key.endswith("_p"):
                if isinstance(value, dict):
                    for k, v in value.items():
                        yield (*path, key, k), v
                else:
                    yield (*path, key), value
            else:
                yield from p_paths(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from p_paths(value, (*path, i))


def close(got: float | None, want: float | None) -> bool:
    if want is None or (isinstance(want, float) and math.isnan(want)):
        return got is None
    return got is not None and abs(got - want) <= 1e-9


def shapiro(x: np.ndarray) -> float | None:
    # Documented in spice.report.stats: undefined below 3 values or without spread.
    return None if x.size < 3 or np.ptp(x) == 0 else float(sps.shapiro(x).pvalue)


def bartlett(groups: list[np.ndarray]) -> float | None:
    if len(groups) < 2 or any(g.size < 2 or g.var(ddof=1) == 0 for g in groups):
        return None
    return float(sps.bartlett(*groups).pvalue)


def mann_whitney(x: np.ndarray, y: np.ndarray) -> float:
    ties = np.unique(np.concatenate([x, y])).size < x.size + y.size
    method = "exact" if not ties and x.size < 50 and y.size < 50 else "asymptotic"
    res = sps.mannwhitneyu(x, y, use_continuity=True, alternative="two-sided", method=method)
    return float(res.pvalue)


def dunn_holm(groups: list[np.ndarray]) -> list[float]:
    allv = np.concatenate(groups)
    ranks = sps.rankdata(allv)
    n = allv.size
    _, t = np.unique(allv, return_counts=True)
    var = n * (n + 1) / 12 - float((t**3 - t).sum()) / (12 * (n - 1))
    bounds = np.cumsum([0, *[g.size for g in groups]])
    means = [ranks[bounds[i] : bounds[i + 1]].mean() for i in range(len(groups))]
    raw = []
    for i in range(len(groups)):
        for j in range(i + 1, len(groups)):
            z = (means[i] - means[j]) / math.sqrt(var * (1 / groups[i].size + 1 / groups[j].size))
            raw.append(2 * sps.norm.sf(abs(z)))
    return [float(p) for p in multipletests(raw, method="holm")[1]]


class Oracle:
    """Recomputes the p-values of one metric record and notes which paths it checked."""

    def __init__(self, rows: list[dict[str, Any]], metric: str, base: Path_) -> None:
        self.rows, self.metric, self.base = rows, metric, base
        self.checked: dict[Path_, float | None] = {}

    def values(self, levels: dict[str, Any]) -> np.ndarray:
        chosen = [r[self.metric] for r in self.rows if all(r[k] == v for k, v in levels.items())]
        return np.asarray([v for v in chosen if v is not None], dtype=float)

    def want(self, path: Path_, value: float | None) -> None:
        self.checked[(*self.base, *path)] = value

    def check(self, record: dict[str, Any]) -> None:
        for i, g in enumerate(record["groups"]):
            self.want(("groups", i, "shapiro_p"), shapiro(self.values(g["levels"])))
        cells = [self.values(g["levels"]) for g in record["groups"]]
        self.want(("bartlett_p",), bartlett([c for c in cells if c.size]))
        family: list[tuple[Path_, float]] = []
        for i, pair in enumerate(record["pairs"]):
            p = self.pair(("pairs", i), pair)
            if p is not None:
                family.append((("pairs", i, "holm_p"), p))
        for i, omni in enumerate(record["omnibus"]):
            p = self.omnibus(("omnibus", i), omni)
            if p is not None:
                family.append((("omnibus", i, "holm_p"), p))
        adjusted = multipletests([p for _, p in family], method="holm")[1] if family else []
        for (path, _), q in zip(family, adjusted, strict=True):
            self.want(path, float(q))
        assert record["holm_family"] == len(family)

    def pair(self, at: Path_, r: dict[str, Any]) -> float | None:
        x = self.values({**r["where"], r["factor"]: r["a"]})
        y = self.values({**r["where"], r["factor"]: r["b"]})
        assert r["n"] == [x.size, y.size]
        if x.size < 2 or y.size < 2 or np.ptp(np.concatenate([x, y])) == 0:
            assert r["reason"] is not None
            self.want((*at, "p"), None)
            self.want((*at, "holm_p"), None)
            return None
        t_p = None if np.ptp(x) == 0 and np.ptp(y) == 0 else sps.ttest_ind(x, y).pvalue
        u_p = mann_whitney(x, y)
        sw = {str(r["a"]): shapiro(x), str(r["b"]): shapiro(y)}
        bart = bartlett([x, y])
        holds = all(p is not None and p >= ALPHA for p in [*sw.values(), bart])
        assert r["applies"] == ("t" if holds else "mann-whitney")
        assert r["marks"]["t"] == ("" if holds else "*")
        self.want((*at, "t", "p"), None if t_p is None else float(t_p))
        self.want((*at, "mann_whitney", "p"), u_p)
        for k, v in sw.items():
            self.want((*at, "assumptions", "shapiro_p", k), v)
        self.want((*at, "assumptions", "bartlett_p"), bart)
        applying = float(t_p) if holds else u_p
        self.want((*at, "p"), applying)
        return applying

    def omnibus(self, at: Path_, r: dict[str, Any]) -> float | None:
        groups = [self.values({**r["where"], r["factor"]: lv}) for lv in r["levels"]]
        assert r["n"] == [g.size for g in groups]
        if any(g.size < 2 for g in groups) or np.ptp(np.concatenate(groups)) == 0:
            assert r["reason"] is not None
            self.want((*at, "p"), None)
            self.want((*at, "holm_p"), None)
            return None
        constant = all(np.ptp(g) == 0 for g in groups)
        f_p = None if constant else float(sps.f_oneway(*groups).pvalue)
        h_p = float(sps.kruskal(*groups).pvalue)
        sw = {str(lv): shapiro(g) for lv, g in zip(r["levels"], groups, strict=True)}
        bart = bartlett(groups)
        holds = all(p is not None and p >= ALPHA for p in [*sw.values(), bart])
        assert r["applies"] == ("anova" if holds else "kruskal")
        self.want((*at, "anova", "p"), f_p)
        self.want((*at, "kruskal", "p"), h_p)
        for k, v in sw.items():
            self.want((*at, "assumptions", "shapiro_p", k), v)
        self.want((*at, "assumptions", "bartlett_p"), bart)
        applying = f_p if holds else h_p
        assert applying is not None
        self.want((*at, "p"), applying)
        if applying >= ALPHA:
            assert r["posthoc"] == []
        elif holds:
            res = sps.tukey_hsd(*groups)
            pairs = [(i, j) for i in range(len(groups)) for j in range(i + 1, len(groups))]
            for k, (i, j) in enumerate(pairs):
                assert (r["posthoc"][k]["a"], r["posthoc"][k]["b"]) == (
                    r["levels"][i],
                    r["levels"][j],
                )
                self.want((*at, "posthoc", k, "p"), float(res.pvalue[i, j]))
        else:
            for k, p in enumerate(dunn_holm(groups)):
                self.want((*at, "posthoc", k, "p"), p)
        return applying


def applying_p(groups: list[np.ndarray]) -> float:
    """The p of the test whose assumptions hold (t or ANOVA), else Mann-Whitney or Kruskal."""
    holds = all(p is not None and p >= ALPHA for p in [*map(shapiro, groups), bartlett(groups)])
    if len(groups) == 2:
        return float(sps.ttest_ind(*groups).pvalue) if holds else mann_whitney(*groups)
    return float((sps.f_oneway if holds else sps.kruskal)(*groups).pvalue)


def replication_wants(
    report: dict[str, Any], rows: list[dict[str, Any]], checked: dict[Path_, float | None]
) -> dict[Path_, float | None]:
    """The p-values the replication must hold: SPICE's recomputed, the report's as filed."""
    with PAPER.open("rb") as f:
        reference = tomllib.load(f)["finding"]
    findings = report["replication"]["findings"]
    assert [f["id"] for f in findings] == [f["id"] for f in reference]
    names = [m["name"] for m in report["metrics"]]
    out: dict[Path_, float | None] = {}
    for i, (f, filed) in enumerate(zip(findings, reference, strict=True)):
        base: Path_ = ("replication", "findings", i)
        out[(*base, "report", "p")] = float(filed["p"].lstrip("< "))
        if f["spice"] is None:
            continue
        k = names.index(f["metric"])
        metric = report["metrics"][k]

        def values(strategy: Any, carriers: Any, name: str = f["metric"]) -> np.ndarray:
            got = [r[name] for r in rows if (r["strategy"], r["carriers"]) == (strategy, carriers)]
            return np.asarray([v for v in got if v is not None], dtype=float)

        if f["kind"] == "pair":
            groups = [values(s, f["carriers"]) for s in (f["a"], f["b"])]
            at = {"carriers": f["carriers"]}
            (j,) = [
                j
                for j, r in enumerate(metric["pairs"])
                if {r["a"], r["b"]} == {f["a"], f["b"]} and r["where"] == at
            ]
            family: Path_ = ("metrics", k, "pairs", j, "holm_p")
        else:
            groups = [values(f["strategy"], c) for c in (3, 4, 5)]
            at = {"strategy": f["strategy"]}
            (j,) = [j for j, r in enumerate(metric["omnibus"]) if r["where"] == at]
            family = ("metrics", k, "omnibus", j, "holm_p")
        out[(*base, "spice", "p")] = applying_p(groups)
        out[(*base, "spice", "holm_p")] = checked[family]
    return out


@pytest.fixture(scope="module")
def report(report_dir: Path) -> dict[str, Any]:
    loaded: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    return loaded


def test_every_p_value_matches_scipy_and_statsmodels(
    report: dict[str, Any], campaign: Path
) -> None:
    rows = runs_from_db(campaign / "runs.duckdb")
    assert [f["name"] for f in report["campaign"]["factors"]] == ["strategy", "carriers"]
    assert [m["name"] for m in report["metrics"]] == [*FIVE, *EXTRA]
    checked: dict[Path_, float | None] = {}
    for i, metric in enumerate(report["metrics"]):
        oracle = Oracle(rows, metric["name"], ("metrics", i))
        oracle.check(metric)
        checked.update(oracle.checked)
    checked.update(replication_wants(report, rows, checked))
    found = dict(p_paths(report))
    assert set(found) == set(checked), "p-values in report.json that no check covered"
    wrong = {path: (found[path], want) for path, want in checked.items()}
    wrong = {k: v for k, v in wrong.items() if not close(*v)}
    assert not wrong
    numbers = [v for v in found.values() if v is not None]
    # The fixture is varied enough to exercise every kind of test.
    assert len(numbers) > 100
    assert any(p[-2:] == ("t", "p") for p in found) and any("posthoc" in p for p in found)
    methods = {h["method"] for m in report["metrics"] for o in m["omnibus"]
               for h in o.get("posthoc", [])}  # fmt: skip
    assert methods == {"tukey-hsd", "dunn-holm"}
    assert any(p[:2] == ("replication", "findings") and p[-2:] == ("spice", "p") for p in found)


def test_per_run_metrics_are_the_databases(report: dict[str, Any], campaign: Path) -> None:
    rows = {r["run_id"]: r for r in runs_from_db(campaign / "runs.duckdb")}
    assert [r["run_id"] for r in report["runs"]] == sorted(rows)
    for run in report["runs"]:
        row = rows[run["run_id"]]
        assert run["levels"] == {"strategy": row["strategy"], "carriers": row["carriers"]}
        for name, value in run["metrics"].items():
            # Exactly: floats survive JSON, and a metric with nothing to average is None in both.
            assert value == row[name], (run["run_id"], name)
            assert type(value) is type(row[name]), (run["run_id"], name)
        assert set(run["metrics"]) == {*FIVE, *EXTRA}


def test_boxes_count_the_runs_and_use_the_iqr_rule(report: dict[str, Any], campaign: Path) -> None:
    rows = runs_from_db(campaign / "runs.duckdb")
    for metric in report["metrics"]:
        for g in metric["groups"]:
            x = Oracle(rows, metric["name"], ()).values(g["levels"])
            assert g["n"] == x.size
            box = g["box"]
            spread = box["upper_hinge"] - box["lower_hinge"]
            outside = x[
                (x < box["lower_hinge"] - 1.5 * spread) | (x > box["upper_hinge"] + 1.5 * spread)
            ]
            assert sorted(box["outliers"]) == sorted(outside.tolist())
            inside = np.setdiff1d(x, outside)
            assert box["lower_whisker"] == inside.min() and box["upper_whisker"] == inside.max()

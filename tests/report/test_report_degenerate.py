"""Degenerate campaigns make a report that says what it could not compute, never a crash.

Datasets are drawn: one to three strategies, one to three carrier counts,
one to four runs per group, values from a small set (so ties and all-equal
groups are common) or None. Their logs do not exist, so the error tables are
not computable either, which the report must say.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spice.report.document import build_report, to_json
from spice.report.document_data import Dataset, Factor, Run
from spice.report.document_html import render_html
from spice.report.document_model import blocks
from spice.report.document_pdf import render_pdf

METRICS = ("tasks_completed", "mean_task_time_s")
VALUE = st.one_of(st.none(), st.sampled_from([0.0, 1.0, 1.0, 2.0, 3.5, 10.0]))


@st.composite
def datasets(draw: st.DrawFn) -> Dataset:
    strategies = draw(
        st.lists(st.sampled_from(["a", "b", "c"]), min_size=1, max_size=3, unique=True)
    )
    carriers = draw(st.lists(st.sampled_from([3, 4, 5]), min_size=1, max_size=3, unique=True))
    runs = []
    for s in sorted(strategies):
        for c in sorted(carriers):
            # Some groups hold one value repeated: constant groups, equal or not.
            constant = {m: draw(VALUE) for m in METRICS} if draw(st.booleans()) else None
            for rep in range(draw(st.integers(1, 4))):
                values = constant or {m: draw(VALUE) for m in METRICS}
                runs.append(
                    Run(
                        run_id=f"{s}-{c}-{rep}",
                        file=f"/nonexistent/{s}-{c}-{rep}.mcap",
                        digest="0" * 64,
                        levels={"strategy": s, "carriers": c},
                        metrics=values,
                        window_ns=(0, 600_000_000_000),
                        scenario="lab",
                    )
                )
    factors = []
    if len(strategies) > 1:
        factors.append(Factor("strategy", tuple(sorted(strategies)), numeric=False))
    if len(carriers) > 1:
        factors.append(Factor("carriers", tuple(sorted(carriers)), numeric=True))
    names = {f.name for f in factors}
    for r in runs:
        for k in list(r.levels):
            if k not in names:
                del r.levels[k]
    return Dataset("synthetic", "database", 600.0, METRICS, tuple(factors), runs)


def comparisons(metric: dict[str, Any]) -> list[dict[str, Any]]:
    return [*metric["pairs"], *metric["omnibus"]]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(datasets())
def test_any_campaign_gives_a_complete_honest_report(data: Dataset) -> None:
    report = build_report(data)
    text = to_json(report)  # refuses NaN and infinities
    loaded = json.loads(text)
    for metric in loaded["metrics"]:
        missing = [r.run_id for r in data.runs if r.metrics[metric["name"]] is None]
        assert metric["missing"] == {"count": len(missing), "runs": missing}
        if missing:
            assert any(f"{len(missing)} of {len(data.runs)} runs" in n for n in metric["notes"])
        assert sum(g["n"] for g in metric["groups"]) == len(data.runs) - len(missing)
        computed = []
        for r in comparisons(metric):
            # Either a reason, or a p-value and its Holm adjustment in [p, 1].
            assert (r["reason"] is None) == (r["p"] is not None)
            if r["p"] is not None:
                assert 0 <= r["p"] <= r["holm_p"] <= 1
                computed.append(r)
        assert metric["holm_family"] == len(computed)
        assert metric["finding"]
        if not data.factors:
            assert comparisons(metric) == []
    # No log exists: every run's error counts are missing, and the report says so.
    assert all(r["errors_by_category"] is None for r in loaded["runs"])
    assert any("missing" in n and str(len(data.runs)) in n for n in loaded["errors"]["notes"])
    html = render_html(blocks(loaded), "t")
    assert html.count("<img ") == len(METRICS)


def test_small_and_constant_groups_are_named_not_computed(tmp_path: Path) -> None:
    runs = []
    values = {
        ("a", 3): [1.0],
        ("a", 4): [2.0, 2.0],
        ("b", 3): [5.0, 6.0, 7.0],
        ("b", 4): [2.0, 2.0],
    }
    for (s, c), xs in values.items():
        for i, x in enumerate(xs):
            runs.append(
                Run(
                    f"{s}{c}{i}",
                    "/nope.mcap",
                    "",
                    {"strategy": s, "carriers": c},
                    {"m": x},
                    (0, 1),
                    None,
                )
            )
    factors = (Factor("strategy", ("a", "b"), False), Factor("carriers", (3, 4), True))
    report = build_report(Dataset("s", "database", None, ("m",), factors, runs))
    (metric,) = report["metrics"]
    reasons = {
        (r["where"].get("carriers"), r["where"].get("strategy")): r["reason"]
        for r in comparisons(metric)
    }
    assert reasons[(3, None)] == "fewer than 2 values for strategy = a"
    assert reasons[(4, None)] == "all 4 values are equal (2)"
    assert reasons[(None, "a")] == "fewer than 2 values for carriers = 3"
    assert reasons[(None, "b")] is None  # 5, 6, 7 against 2, 2: Kruskal-Wallis applies
    omni = metric["omnibus"][1]
    assert omni["applies"] == "kruskal" and omni["anova"]["p"] is not None
    shapiro = {tuple(g["levels"].values()): g["shapiro_p"] for g in metric["groups"]}
    assert shapiro[("b", 3)] is not None and shapiro[("b", 4)] is None
    assert metric["bartlett_p"] is None
    assert any("Bartlett" in n for n in metric["notes"])
    assert any("no error counts" in n for n in report["errors"]["notes"])
    content = blocks(json.loads(to_json(report)))
    render_pdf(content, tmp_path / "r.pdf", "t")
    assert (tmp_path / "r.pdf").read_bytes().startswith(b"%PDF")


def test_two_constant_groups_have_a_u_test_but_no_t_test_nor_cohens_d() -> None:
    runs = [
        Run(f"{s}{i}", "/nope.mcap", "", {"strategy": s}, {"m": x}, (0, 1), None)
        for s, x in (("a", 1.0), ("b", 2.0))
        for i in range(4)
    ]
    factors = (Factor("strategy", ("a", "b"), False),)
    report = json.loads(
        to_json(build_report(Dataset("s", "database", None, ("m",), factors, runs)))
    )
    (pair,) = report["metrics"][0]["pairs"]
    assert pair["reason"] is None and pair["applies"] == "mann-whitney"
    assert pair["t"]["p"] is None and pair["effects"]["cohen_d"] is None
    assert pair["mann_whitney"]["u"] == 0 and pair["effects"]["rank_biserial"]["value"] == -1
    html = render_html(blocks(report), "t")
    assert "n/a" in html

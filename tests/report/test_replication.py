"""Verdicts computed from the numbers: a fabricated campaign where some of the report's findings
must be matched, some must not (each way), and some cannot be compared.

The runs are made up (no logs: their error counts are not computable), five
per group with the same spread, so a group shifted by 10 differs from the
others beyond doubt and equal groups do not differ at all.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from spice.report.document import build_report, to_json
from spice.report.document_data import DEFAULT_METRICS, Dataset, Factor, ReportError, Run
from spice.report.document_errors import error_tables
from spice.report.document_html import render_html
from spice.report.document_model import blocks
from spice.report.reference import load_reference
from spice.report.replication import judge, replicate

SPREAD = (0.0, 0.1, 0.2, 0.3, 0.4)
SQ, DQ, ST = "fpsp-sq", "fpsp-dq", "stap"
#: Shifts of a group's values, per metric, strategy and carrier count (0 elsewhere).
SHIFTS: dict[str, dict[tuple[str, int], float]] = {
    # SQ completes more tasks at 3 (as the report), STAP more at 4 (the report: fewer),
    # DQ more than SQ at 5 (the report: no difference).
    "tasks_completed": {(SQ, 3): 10.0, (ST, 4): 10.0, (DQ, 5): 10.0},
    # Time per task rises for SQ (as the report), falls for DQ, peaks at 4 for STAP.
    "mean_task_time_s": {
        (SQ, 3): 10.0,
        (SQ, 4): 20.0,
        (SQ, 5): 30.0,
        (DQ, 3): 30.0,
        (DQ, 4): 20.0,
        (DQ, 5): 10.0,
        (ST, 3): 10.0,
        (ST, 4): 30.0,
        (ST, 5): 20.0,
    },
}


def dataset(
    strategies: tuple[str, ...] = (SQ, DQ, ST), carriers: tuple[int, ...] = (3, 4, 5)
) -> Dataset:
    runs = []
    for s in strategies:
        for c in carriers:
            for i, spread in enumerate(SPREAD):
                metrics: dict[str, float | None] = {
                    m: 50.0 + spread + SHIFTS.get(m, {}).get((s, c), 0.0) for m in DEFAULT_METRICS
                }
                runs.append(
                    Run(
                        f"{s}-{c}-{i}",
                        f"/nope/{s}-{c}-{i}.mcap",
                        "",
                        {"strategy": s, "carriers": c},
                        metrics,
                        (0, 600_000_000_000),
                        "lab",
                        strategy=s,
                    )
                )
    factors = (
        Factor("strategy", tuple(sorted(strategies)), False),
        Factor("carriers", carriers, True),
    )
    return Dataset("made up", "database", 600.0, DEFAULT_METRICS, factors, runs)


@pytest.fixture(scope="module")
def verdicts() -> dict[str, dict[str, Any]]:
    report = build_report(dataset(), reference=load_reference("paper"))
    return {f["id"]: f for f in report["replication"]["findings"]}


@pytest.mark.parametrize(
    ("finding", "verdict", "how"),
    [
        ("tasks-c3-fpsp-sq-vs-fpsp-dq", "matched", "same direction, both significant"),
        ("tasks-c3-fpsp-sq-vs-stap", "matched", "same direction, both significant"),
        ("tasks-c4-fpsp-sq-vs-fpsp-dq", "matched", "both not significant"),
        ("tasks-c4-fpsp-sq-vs-stap", "not matched", "opposite direction (SPICE: lower)"),
        ("tasks-c4-fpsp-dq-vs-stap", "not matched", "opposite direction (SPICE: lower)"),
        ("tasks-c5-fpsp-sq-vs-fpsp-dq", "not matched",
         "significant where the report found no difference"),
        ("task-time-fpsp-sq-over-carriers", "matched", "same direction, both significant"),
        ("task-time-fpsp-dq-over-carriers", "not matched", "opposite direction (SPICE: falls)"),
        ("task-time-stap-over-carriers", "not matched", "another shape (SPICE: peaks at 4)"),
        # The report found a difference; the made-up occupancy has none anywhere.
        ("occupancy-c3-stap-vs-fpsp-sq", "not matched",
         "not significant where the report found a difference"),
        ("occupancy-stap-over-carriers", "not matched",
         "not significant where the report found a difference"),
        ("occupancy-c5-fpsp-sq-vs-fpsp-dq", "matched", "both not significant"),
        ("cycle-fpsp-dq-over-carriers", "matched", "both not significant"),
    ],
)  # fmt: skip
def test_the_verdict_follows_the_numbers(
    verdicts: dict[str, dict[str, Any]], finding: str, verdict: str, how: str
) -> None:
    got = verdicts[finding]
    assert (got["verdict"], got["how"]) == (verdict, how)
    spice = got["spice"]
    assert spice is not None and spice["test"] and spice["holm_p"] >= spice["p"]
    assert len(spice["groups"]) == (2 if got["kind"] == "pair" else 3)
    assert all(g["n"] == len(SPREAD) for g in spice["groups"])


def test_the_groups_and_direction_are_those_of_the_finding_not_of_the_record(
    verdicts: dict[str, dict[str, Any]],
) -> None:
    # The record compares fpsp-dq with fpsp-sq (levels in order); the finding sq with dq.
    f = verdicts["tasks-c3-fpsp-sq-vs-fpsp-dq"]
    assert [g["levels"]["strategy"] for g in f["spice"]["groups"]] == [SQ, DQ]
    assert f["spice"]["direction"] == "higher"
    assert f["spice"]["groups"][0]["median"] == pytest.approx(60.2)
    assert f["report"] == {
        "direction": "higher", "directional": True, "p": 0.032, "p_below": False,
        "p_text": "0.032", "test": "t-test", "table": {"t": "0.032", "mann_whitney": "0.036"},
    }  # fmt: skip


def test_the_summary_counts_the_verdicts(verdicts: dict[str, dict[str, Any]]) -> None:
    report = build_report(dataset(), reference=load_reference("paper"))
    summary = report["replication"]["summary"]
    found = report["replication"]["findings"]
    everything = summary["all"]
    assert everything["findings"] == len(found) == 59
    assert everything["matched"] + everything["not_matched"] == 59
    assert everything["matched"] == sum(f["verdict"] == "matched" for f in found)
    held = [f for f in found if f["metric"] in report["replication"]["reference"]["held_out"]]
    assert summary["held_out"]["findings"] == len(held) == 36
    assert summary["held_out"]["directional_matched"] == sum(
        f["verdict"] == "matched" and f["report"]["directional"] for f in held
    )
    assert sum(t["findings"] for t in summary["by_metric"].values()) == 59


def test_what_the_campaign_lacks_is_not_comparable_and_says_why() -> None:
    report = build_report(dataset((SQ, ST), (3, 5)), reference=load_reference("paper"))
    found = {f["id"]: f for f in report["replication"]["findings"]}
    assert found["tasks-c3-fpsp-sq-vs-fpsp-dq"]["how"] == "the campaign has no runs of fpsp-dq"
    assert found["tasks-c4-fpsp-sq-vs-stap"]["how"] == "the campaign has no runs with 4 carriers"
    assert found["tasks-stap-over-carriers"]["how"] == "the campaign has no runs with 4 carriers"
    assert found["tasks-c3-fpsp-sq-vs-stap"]["verdict"] == "matched"
    for f in found.values():
        assert (f["spice"] is None) == (f["verdict"] == "not comparable")
    more = build_report(dataset((SQ, ST), (3, 4, 5, 6)), reference=load_reference("paper"))
    omni = {f["id"]: f for f in more["replication"]["findings"]}["tasks-stap-over-carriers"]
    assert omni["how"] == "SPICE's test is across carriers 3, 4, 5, 6, not the report's"


def test_an_uncomputable_comparison_is_not_comparable() -> None:
    data = dataset()
    for run in data.runs:  # every value of occupancy the same: no test is defined
        run.metrics["mean_occupancy_pct"] = 40.0
    report = build_report(data, reference=load_reference("paper"))
    f = {f["id"]: f for f in report["replication"]["findings"]}["occupancy-c3-stap-vs-fpsp-sq"]
    assert f["verdict"] == "not comparable"
    assert f["how"].startswith("SPICE's test is not computable (n/a): all 10 values are equal")


def test_judge_covers_every_case() -> None:
    assert judge("none", "none") == ("matched", "both not significant")
    assert judge("higher", "higher")[0] == "matched"
    assert judge("differs", "lower") == (
        "matched",
        "both significant (the report states no direction)",
    )
    assert judge("peaks at 4", "dips at 4") == (
        "not matched",
        "opposite direction (SPICE: dips at 4)",
    )
    assert judge("rises", "peaks at 4")[1] == "another shape (SPICE: peaks at 4)"
    assert judge("higher", "none")[1] == "not significant where the report found a difference"


def test_error_tables_side_by_side_scale_ratio_and_flag() -> None:
    data = dataset(carriers=(5,))
    names = (
        "stuck in workstation",
        "deadlock (no collision)",
        "small collision",
        "fatal collision",
    )
    counts: dict[str, dict[str, int] | None] = {}
    for run in data.runs:
        cell = dict.fromkeys(load_reference("paper").errors[0].counts, 0)
        if run.strategy == DQ:  # per 5 runs of 600 s; the report's are 10 runs
            cell |= dict(
                zip(names, (28 // 5 + (run.run_id.endswith("0") * 3), 6, 0, 1), strict=True)
            )
        if run.strategy == SQ:
            cell["small collision"] = 2  # counted where the report has '-'
        counts[run.run_id] = cell
    report = build_report(data)
    report["errors"]["tables"] = error_tables(data, counts)
    rep = replicate(load_reference("paper"), report)
    table = {t["table"]: t for t in rep["errors"]["tables"]}["5.3"]
    cells = {(r["category"], c["strategy"]): c for r in table["rows"] for c in r["cells"]}
    stuck = cells[("stuck in workstation", DQ)]  # 5 * 5 + 3 = 28 in 5 runs: 56 per 10
    assert (stuck["report"], stuck["spice"], stuck["spice_scaled"]) == (28, 28, 56.0)
    assert stuck["ratio"] == 2.0 and not stuck["flagged"]  # within a factor of two, just
    deadlock = cells[("deadlock (no collision)", DQ)]  # 30 in 5 runs: 60 per 10, report 12
    assert deadlock["ratio"] == 5.0 and deadlock["flagged"]
    small = cells[("small collision", SQ)]
    assert small["report"] == "-" and small["spice"] == 10 and small["spice_applies"] is False
    assert not small["flagged"] and small["ratio"] is None
    fatal = cells[("fatal collision", ST)]  # the report's 4: fewer than 5, never flagged
    assert fatal["report"] == 4 and fatal["spice"] == 0 and not fatal["flagged"]
    assert rep["errors"]["exposure_s"] == 6000
    empty = {
        t["table"]: all(c["spice"] is None for r in t["rows"] for c in r["cells"])
        for t in rep["errors"]["tables"]
    }
    assert empty == {"5.1": True, "5.2": True, "5.3": False}
    assert deadlock["why"] == load_reference("paper").why("deadlock (no collision)", DQ, 5)
    assert stuck["why"] is None  # not flagged: nothing to explain


def test_a_flagged_cell_says_why_where_a_miss_explains_it(tmp_path: Path) -> None:
    from spice.report.reference import SHIPPED, Miss

    note = (
        '[[miss]]\ncategory = "deadlock (no collision)"\nstrategies = ["fpsp-dq"]\n'
        'carriers = [5]\nwhy = "Because of the test."\n\n'
    )
    text = (SHIPPED / "paper.toml").read_text(encoding="utf-8")
    path = tmp_path / "ref.toml"
    path.write_text(
        text.replace("\n[[finding]]\n", "\n" + note + "[[finding]]\n", 1), encoding="utf-8"
    )
    ref = load_reference(str(path))
    assert ref.misses[0] == Miss(
        "deadlock (no collision)", "Because of the test.", ("fpsp-dq",), (5,)
    )
    assert ref.why("deadlock (no collision)", "fpsp-dq", 5) == "Because of the test."
    assert ref.why("deadlock (no collision)", "fpsp-dq", 4) != "Because of the test."
    assert ref.why("deadlock (no collision)", "fpsp-sq", 5) != "Because of the test."
    bad = tmp_path / "bad.toml"
    bad.write_text(
        text.replace(
            "\n[[finding]]\n", "\n" + note.replace("fpsp-dq", "fpsp-xx") + "[[finding]]\n", 1
        )
    )
    with pytest.raises(
        ReportError, match=r"bad\.toml: miss 1: strategies = 'fpsp-xx': expected one"
    ):
        load_reference(str(bad))


def test_the_section_is_drawn_and_deterministic(tmp_path: Path) -> None:
    ref = load_reference("paper")
    one = to_json(build_report(dataset(), reference=ref))
    assert one == to_json(build_report(dataset(), reference=load_reference("paper")))
    report = json.loads(one)
    html = render_html(blocks(report), "t")
    assert "Replication of the report&#x27;s findings" in html
    for f in report["replication"]["findings"]:
        assert html.count(f"{f['id']}: ") == 1, f["id"]
    assert "Table R.1: verdicts" in html and "Table R.9: table 5.3 (5 carriers)" in html

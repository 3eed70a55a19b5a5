"""The calibration loss: zero where the campaign is the target, growing as it moves away."""

from __future__ import annotations

import math

import pytest

from spice.calibrate.loss import Groups, _d_crit, loss_against_reference, loss_against_runs
from spice.report.reference import load_reference

PAPER = load_reference("paper")
ALL = ("tasks_completed", "mean_task_time_s")
ERRORS = ("straight-line planner", "stuck in workstation", "deadlock (no collision)")
W = {"errors": 1.0, "metrics": 1.0}


def as_reported() -> Groups:
    """Groups whose error counts are the paper's, over the paper's exposure, and no metrics."""
    counts: dict[tuple[str, int], dict[str, int]] = {}
    for table in PAPER.errors:
        for category, row in table.counts.items():
            for strategy, n in zip(table.strategies, row, strict=True):
                counts.setdefault((strategy, table.carriers), {})[category] = n or 0
    exposure = {key: PAPER.runs_per_group * PAPER.duration_s for key in counts}
    return Groups({}, counts, exposure)


def test_the_report_s_own_counts_cost_nothing() -> None:
    loss = loss_against_reference(as_reported(), PAPER, ALL, ERRORS, W)
    assert loss.errors == 0.0 and loss.metrics is None and loss.loss == 0.0
    # STAP's cells of these categories are '-' in the report: no term for them.
    assert not [t for t in loss.terms if "stap" in t]
    assert len(loss.terms) == 3 * 2 * len(ERRORS)


def test_a_count_off_by_a_factor_costs_the_squared_log_ratio() -> None:
    groups = as_reported()
    groups.counts[("fpsp-dq", 5)]["stuck in workstation"] = 56  # the report: 28
    loss = loss_against_reference(groups, PAPER, ALL, ERRORS, W)
    term = loss.terms["errors 5.3 fpsp-dq stuck in workstation"]
    assert term == pytest.approx((math.log1p(56) - math.log1p(28)) ** 2)
    assert loss.errors == pytest.approx(term / 18)


def test_a_shorter_campaign_is_scaled_to_the_report_s_exposure() -> None:
    groups = as_reported()
    for key in groups.counts:  # half the exposure, half the counts: the same rates
        groups.counts[key] = {c: n / 2 for c, n in groups.counts[key].items()}  # type: ignore[misc]
        groups.exposure_s[key] /= 2
    assert loss_against_reference(groups, PAPER, ALL, ERRORS, W).loss == pytest.approx(0.0)


def tasks(by_group: dict[tuple[str, int], list[float]]) -> Groups:
    return Groups({k: {"tasks_completed": v} for k, v in by_group.items()}, {}, {})


def test_a_pair_finding_costs_nothing_once_the_effect_is_clear_and_more_the_wrong_way() -> None:
    # "FPSP-SQ completes more tasks at three robots ... compared to ... STAP" (5.2.1).
    finding = "finding tasks-c3-fpsp-sq-vs-stap"
    clear = tasks({("fpsp-sq", 3): [20, 21, 22], ("stap", 3): [12, 13, 14]})
    assert loss_against_reference(clear, PAPER, ALL, (), W).terms[finding] == 0.0
    tied = tasks({("fpsp-sq", 3): [12, 13, 14], ("stap", 3): [12, 13, 14]})
    reversed_ = tasks({("fpsp-sq", 3): [12, 13, 14], ("stap", 3): [20, 21, 22]})
    d_crit = _d_crit(PAPER.runs_per_group, PAPER.alpha)
    assert loss_against_reference(tied, PAPER, ALL, (), W).terms[finding] == pytest.approx(
        d_crit**2
    )
    assert loss_against_reference(reversed_, PAPER, ALL, (), W).terms[finding] == pytest.approx(
        (d_crit + 5) ** 2  # d clipped at -5
    )


def test_a_peak_at_four_is_a_shape_over_the_carrier_counts() -> None:
    finding = "finding tasks-fpsp-sq-over-carriers"
    peak = tasks(
        {("fpsp-sq", 3): [10, 11, 12], ("fpsp-sq", 4): [20, 21, 22], ("fpsp-sq", 5): [10, 11, 12]}
    )
    rise = tasks(
        {("fpsp-sq", 3): [10, 11, 12], ("fpsp-sq", 4): [15, 16, 17], ("fpsp-sq", 5): [20, 21, 22]}
    )
    assert loss_against_reference(peak, PAPER, ALL, (), W).terms[finding] == 0.0
    assert loss_against_reference(rise, PAPER, ALL, (), W).terms[finding] > 1.0


def test_against_real_runs_the_same_groups_cost_nothing_and_a_shift_costs_its_d_squared() -> None:
    real = Groups(
        {("stap", 5): {"tasks_completed": [10.0, 12.0, 14.0]}},
        {("stap", 5): {"small collision": 3}},
        {("stap", 5): 1800.0},
    )
    same = Groups(
        {("stap", 5): {"tasks_completed": [10.0, 12.0, 14.0]}},
        {("stap", 5): {"small collision": 6}},
        {("stap", 5): 3600.0},
    )
    loss = loss_against_runs(same, real, ("tasks_completed",), ("small collision",), W)
    assert loss.loss == pytest.approx(0.0)
    shifted = Groups(
        {("stap", 5): {"tasks_completed": [12.0, 14.0, 16.0]}}, same.counts, same.exposure_s
    )
    loss = loss_against_runs(shifted, real, ("tasks_completed",), ("small collision",), W)
    assert loss.terms["tasks_completed stap c5"] == pytest.approx(1.0)  # means 2 apart, sd 2


def test_no_computable_term_is_an_error_not_a_zero() -> None:
    with pytest.raises(ValueError, match="no term"):
        loss_against_reference(Groups({}, {}, {}), PAPER, ALL, ERRORS, W)

"""One small real campaign per session, and its report, for the `spice report` tests.

Two strategies x two carrier counts x 3 repetitions x 60 s: small enough to
simulate in seconds, big enough that some comparisons apply the t-test and
others Mann-Whitney, ANOVA with Tukey and Kruskal-Wallis with Dunn, and some
metrics are all equal (not computable).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.cli import main

CAMPAIGN = """
name = "report-test"
scenario = "lab"
duration_s = 60
repetitions = 3
base_seed = 7

[factors]
strategy = ["fpsp-sq", "stap"]
carriers = [3, 5]
"""

#: Metrics beyond the report's five that the session's report includes.
EXTRA = ("contacts", "errors")


@pytest.fixture(scope="session")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The campaign folder: 12 logs and runs.duckdb."""
    root = tmp_path_factory.mktemp("report-campaign")
    plan = root / "campaign.toml"
    plan.write_text(CAMPAIGN, encoding="utf-8")
    out = root / "runs"
    assert main(["campaign", str(plan), "--jobs", "2", "-o", str(out), "--no-progress"]) == 0
    return out


@pytest.fixture(scope="session")
def report_dir(campaign: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`spice report` of the campaign, with the extra metrics, compared with the paper."""
    out = tmp_path_factory.mktemp("report") / "out"
    args = ["report", str(campaign), "-o", str(out), "--no-progress", "--compare-with", "paper"]
    for metric in EXTRA:
        args += ["--metric", metric]
    assert main(args) == 0
    return out

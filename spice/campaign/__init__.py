"""Experiment campaigns: a TOML factorial design expanded to runs, run in parallel, ingested.

    plan = load_plan("pipelines/paper.toml", repetitions=2, duration_s=60)
    result = run_campaign(plan, "runs/paper", jobs=2)

`load_plan` expands the design (`spice.campaign.plan`); `run_campaign` runs what is
not yet on disk and ingests every log into `runs.duckdb` (`spice.campaign.runner`),
on local processes or, with `executor="dask", scheduler=ADDRESS`, on an existing
dask.distributed cluster whose workers share the output folder.
"""

from __future__ import annotations

from spice.campaign.errors import CampaignError
from spice.campaign.plan import FACTORS, Campaign, Plan, PlannedRun, load_plan, plan_runs, run_seed
from spice.campaign.runner import EXECUTORS, CampaignResult, run_campaign

__all__ = [
    "EXECUTORS",
    "FACTORS",
    "Campaign",
    "CampaignError",
    "CampaignResult",
    "Plan",
    "PlannedRun",
    "load_plan",
    "plan_runs",
    "run_campaign",
    "run_seed",
]

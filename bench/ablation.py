"""Ablation of a run profile: each mechanism switched off alone, and what that moves.

For the profile (`lab` unless --profile), its ideal counterpart and the profile
with each section set to its ideal values (`Profile.without`), runs one campaign
of the same design and seeds (common random numbers: the profile is not part of
a run's seed) and prints one markdown row per variant: the replication against
the report (directional findings matched, of them the held-out ones on cycle
time, occupancy and enqueued time, the tables' cells within a factor of two),
the mean tasks completed per strategy, the loss of the calibration target
(`pipelines/calibrate-paper.toml`'s terms) and the error counts per 10 runs of
600 s.

    .venv/bin/python bench/ablation.py                     # 3 x 3 x 4 runs of 300 s
    .venv/bin/python bench/ablation.py --reps 10 --duration 600 -o runs/ablation-full
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from spice.calibrate.loss import groups_of, loss_against_reference
from spice.calibrate.search import report_of
from spice.calibrate.spec import load_calibration
from spice.campaign.plan import Campaign, Plan, plan_runs
from spice.campaign.runner import run_campaign
from spice.profiles import Profile, load_profile
from spice.report.reference import load_reference

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = ("localisation", "follower", "body", "operator", "defects", "spread")
SHORT = {
    "straight-line planner": "straight",
    "stuck in workstation": "stuck",
    "deadlock (no collision)": "deadlock",
    "fatal collision": "fatal",
    "small collision": "small",
    "system error": "system",
    "unable to move": "unable",
}


def variants(profile: Profile) -> list[tuple[str, Profile]]:
    """The profile, ideal, and the profile without each of its sections."""
    out = [(profile.name, profile), ("ideal", load_profile("ideal"))]
    out += [(f"without {s}", profile.without(s)) for s in SECTIONS]
    return out


def evaluate(
    profile: Profile, campaign: Campaign, folder: Path, jobs: int | None
) -> dict[str, Any]:
    """Run `campaign` with `profile` into `folder`: its report dict, with the replication."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "profile.toml"
    path.write_text(profile.to_toml(), encoding="utf-8")
    plan_of = dataclasses.replace(campaign, profile=str(path))
    run_campaign(Plan(plan_of, plan_runs(plan_of)), folder, jobs, progress=False)
    return report_of(folder, load_reference("paper"))


def row(name: str, report: dict[str, Any], loss: float) -> str:
    """One markdown row of the table."""
    rep = report["replication"]
    every, held = rep["summary"]["all"], rep["summary"]["held_out"]
    tables = rep["errors"]["summary"]
    groups = groups_of(report)
    tasks = []
    for strategy in ("fpsp-sq", "fpsp-dq", "stap"):
        values = [
            v
            for (s, _), m in groups.values.items()
            if s == strategy
            for v in m.get("tasks_completed", [])
        ]
        tasks.append(f"{sum(values) / len(values):.1f}" if values else "-")
    # A rate over all groups, per the report's 10 runs of 600 s: the mean group's count.
    exposure = sum(groups.exposure_s.values())
    totals = {c: sum(g.get(c, 0) for g in groups.counts.values()) for c in SHORT}
    counts = {c: n * 6000 / exposure if exposure else 0.0 for c, n in totals.items()}
    errors = " / ".join(f"{counts[c]:.0f}" for c in SHORT)
    return (
        f"| {name} | {every['directional_matched']}/{every['directional']} | "
        f"{held['directional_matched']}/{held['directional']} | "
        f"{tables['within_factor_two']}/{tables['report_5_or_more']} | {' / '.join(tasks)} | "
        f"{loss:.2f} | {errors} |"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--profile", default="lab", help="the profile to ablate (a name or a .toml)"
    )
    parser.add_argument("--reps", type=int, default=4)
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--seed", type=int, default=1, help="the campaign's base seed")
    parser.add_argument("--jobs", type=int)
    parser.add_argument("--only", action="append", help="only this variant (repeatable)")
    parser.add_argument("-o", "--out", default="/tmp/spice-ablation", help="the campaigns' folder")
    args = parser.parse_args()
    cal = load_calibration(ROOT / "pipelines" / "calibrate-paper.toml")
    campaign = Campaign(
        name="ablation",
        scenario="lab",
        duration_s=args.duration,
        repetitions=args.reps,
        base_seed=args.seed,
        factors=(("strategy", ("fpsp-sq", "fpsp-dq", "stap")), ("carriers", (3, 4, 5))),
    )
    ref = load_reference("paper")
    print(
        f"# {len(plan_runs(campaign))} runs per variant ({args.reps} x {args.duration:g} s per "
        f"group), base seed {args.seed}, profile {args.profile}"
    )
    print(
        "| variant | directional matched | held-out directional | tables within 2x | "
        "tasks fpsp-sq / fpsp-dq / stap | loss | errors per 10 x 600 s: "
        + " / ".join(SHORT.values())
        + " |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, profile in variants(load_profile(args.profile)):
        if args.only and name not in args.only:
            continue
        started = time.perf_counter()
        folder = Path(args.out) / name.replace(" ", "-")
        report = evaluate(profile, campaign, folder, args.jobs)
        loss = loss_against_reference(groups_of(report), ref, cal.metrics, cal.errors, cal.weights)
        print(row(name, report, loss.loss), flush=True)
        print(f"  ({name}: {time.perf_counter() - started:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

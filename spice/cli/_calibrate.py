"""`spice calibrate FILE -o DIR`: fit a run profile to the report's lab or to real runs."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `calibrate` subcommand."""
    parser = commands.add_parser(
        "calibrate",
        help="fit a run profile's values to a reference's findings or to imported real runs",
        description="Fit the values a calibration TOML names (pipelines/calibrate-paper.toml) "
        "with differential evolution: each candidate profile runs the file's campaign with the "
        "same seeds, and its loss against the target (a reference's error tables and findings, "
        "or a folder of imported real runs) is appended to DIR/history.jsonl. Rerunning "
        "resumes from that history. Writes DIR/fitted.toml (a profile), DIR/calibration.json "
        "and DIR/loss.png.",
    )
    parser.add_argument("file", metavar="FILE", help="the calibration TOML")
    parser.add_argument(
        "-o", "--output", required=True, metavar="DIR", help="the calibration's folder"
    )
    parser.add_argument("--jobs", type=int, metavar="J", help="processes (default: all cores)")
    parser.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="run each candidate's campaign in local processes (default) or on a dask cluster",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="the dask scheduler (tcp://host:8786); DIR must be a folder the workers share",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.calibrate import calibrate, load_calibration

    cal = load_calibration(args.file)
    result = calibrate(
        cal,
        args.output,
        jobs=args.jobs,
        executor=args.executor,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    start, best = result.start, result.best
    print(
        f"{cal.name}: {len(result.evaluations)} evaluations ({result.simulated} simulated, "
        f"{len(result.evaluations) - result.simulated} from the history); loss "
        f"{start.loss:.4g} at the start, {best.loss:.4g} fitted (candidate {best.id})"
    )
    for key, value in best.values.items():
        print(f"  {key} = {value:g}  (start {start.values[key]:g})")
    print(f"wrote {', '.join(str(p) for p in result.files)}")
    before = result.validation[start.id].loss
    after = result.validation[best.id].loss
    seeds = f"on the validation seeds (base seed {cal.validation_campaign.base_seed})"
    if result.holds:
        print(f"the fit holds {seeds}: loss {before:.4g} at the start, {after:.4g} fitted")
    else:
        print(
            f"spice: the fit does not hold {seeds}: loss {before:.4g} at the start, "
            f"{after:.4g} fitted; keep the start's values, or give the search more runs "
            "per candidate",
            file=sys.stderr,
        )
    return 0

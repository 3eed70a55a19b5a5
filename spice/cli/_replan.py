"""`spice replan RUN.mcap --allocator A [--from T] -o OUT.mcap`: a counterfactual run."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from spice.cli._types import seconds
from spice.errors import UsageError

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `replan` subcommand."""
    parser = commands.add_parser(
        "replan", help="re-run a recorded run's inputs with a strategy swapped"
    )
    parser.add_argument("log", help="an MCAP run log, simulated or imported (spice import)")
    parser.add_argument(
        "--strategy", help="the traffic strategy to use instead (required for an imported run)"
    )
    parser.add_argument("--queues", help="the queue strategy to use instead")
    parser.add_argument("--allocator", help="the workstation allocator to use instead")
    parser.add_argument("--priority", help="FPSP's priority scheme to use instead")
    parser.add_argument(
        "--from",
        dest="from_s",
        type=seconds,
        metavar="T",
        help="fork at run time T (seconds): keep the history before it",
    )
    parser.add_argument(
        "--seed",
        type=int,
        metavar="S",
        help="the simulator's seed of a real run's counterfactual (default 1)",
    )
    parser.add_argument(
        "--seeds",
        type=int,
        metavar="N",
        help="a real run's counterfactual once per seed S .. S+N-1: past the recording it is "
        "one sample; -o is then a folder of logs",
    )
    parser.add_argument("-o", "--output", required=True, help="the new log (a folder with --seeds)")
    parser.add_argument("--force", action="store_true", help="replace the new log if it exists")
    parser.add_argument(
        "--no-scene",
        dest="scene",
        action="store_false",
        help="leave out the viewer channels (/scene/...: floor, frames and scene for Foxglove)",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.runtime.replan import replan_log

    names = ("strategy", "queues", "allocator", "priority")
    swap = {k: v for k in names if (v := getattr(args, k))}
    if Path(args.output).resolve() == Path(args.log).resolve():
        raise UsageError(f"-o {args.output}: the new log must not replace the run it re-plans")
    if args.seeds is not None:
        return _seeds(args, swap)
    # A simulated run or an imported recording (`spice.runtime.replan_real`).
    result = replan_log(
        args.log, args.output, swap=swap, from_s=args.from_s, seed=args.seed,
        overwrite=args.force, scene=args.scene,
    )  # fmt: skip
    print(
        f"wrote {result.events} events to {args.output}: {result.end_ns / 1e9:.1f} s of run "
        f"time in {result.wall_s:.2f} s"
    )
    return 0


def _seeds(args: argparse.Namespace, swap: dict[str, str]) -> int:
    """N counterfactuals of a real run, one per seed, into the folder `-o`."""
    from spice.log import LogReader
    from spice.runtime.replan import replan_log

    if args.seeds < 1:
        raise UsageError(f"--seeds {args.seeds}: expected 1 or more counterfactuals")
    with LogReader(args.log) as log:
        if log.run_metadata().run_origin(args.log) != "real":
            raise UsageError(
                f"--seeds: {args.log} is a simulated run; its counterfactual keeps its recorded "
                "seed, so one replan is all there is"
            )
    folder = Path(args.output)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"-o {folder}: with --seeds, expected a folder for the logs")
    folder.mkdir(parents=True, exist_ok=True)
    first = 1 if args.seed is None else args.seed
    what = "-".join(f"{k}={v}" for k, v in sorted(swap.items()))
    fork = "" if args.from_s is None else f"@{args.from_s:g}s"
    for i, seed in enumerate(range(first, first + args.seeds), 1):
        out = folder / f"{Path(args.log).stem}+{what}{fork}-s{seed}.mcap"
        result = replan_log(
            args.log, out, swap=swap, from_s=args.from_s, seed=seed, overwrite=args.force,
            scene=args.scene,
        )  # fmt: skip
        print(
            f"[{i}/{args.seeds}] seed {seed}: wrote {result.events} events to {out} "
            f"in {result.wall_s:.2f} s",
            flush=True,
        )
    return 0

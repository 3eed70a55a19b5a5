"""The `spice` command: one subcommand per module of this package.

Errors a user can cause derive from `SpiceError`; they are printed as one
line on stderr with exit code 2 and no traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from spice import __version__
from spice.errors import SpiceError

__all__ = ["main"]

Command = Callable[[argparse.Namespace], int]


def _parser() -> argparse.ArgumentParser:
    from spice.cli import (
        _calibrate,
        _campaign,
        _check,
        _diff,
        _events,
        _export,
        _import,
        _info,
        _ingest,
        _metrics,
        _plot,
        _replan,
        _replay,
        _report,
        _run,
        _sql,
        _state,
    )

    parser = argparse.ArgumentParser(
        prog="spice", description="Swarm production research: runs, logs, replay and reports."
    )
    parser.add_argument("--version", action="version", version=f"spice {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (
        _run,
        _metrics,
        _state,
        _replay,
        _replan,
        _check,
        _diff,
        _plot,
        _info,
        _events,
        _ingest,
        _sql,
        _export,
        _import,
        _campaign,
        _calibrate,
        _report,
    ):
        module.register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `spice` console script; returns the exit code."""
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    command: Command = args.func
    try:
        return command(args)
    except SpiceError as err:
        print(f"spice: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader of our output went away (`spice events ... | head`).
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("spice: interrupted", file=sys.stderr)
        return 130

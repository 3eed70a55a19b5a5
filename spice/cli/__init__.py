"""The `spice` command: one subcommand per module of this package.

Errors a user can cause derive from `SpiceError`; they are printed as one
line on stderr with exit code 2 and no traceback.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable
from typing import Any, NoReturn

from spice import __version__
from spice.errors import SpiceError

__all__ = ["main"]

Command = Callable[[argparse.Namespace], int]


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error as one line (`spice run: error: ...`) and exit 2, and a
    negative number in any notation (`-1e30`, `-inf`) taken as a value, not an option."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("spice").strip()
        where = f"{command}: " if command else ""
        raise _ArgumentError(f"{where}{message} (see {self.prog} --help)")


class _ArgumentError(Exception):
    """A command line argparse refused, for `main` to print as one line."""


_NEGATIVE = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)


def _parser() -> argparse.ArgumentParser:
    from spice.cli import (
        _calibrate,
        _campaign,
        _check,
        _diff,
        _events,
        _export,
        _floor,
        _import,
        _info,
        _ingest,
        _metrics,
        _plot,
        _render,
        _replan,
        _replay,
        _report,
        _robots,
        _run,
        _sql,
        _state,
        _view,
    )

    parser = _Parser(
        prog="spice", description="Swarm production research: runs, logs, replay and reports."
    )
    parser.add_argument("--version", action="version", version=f"spice {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    add_parser = commands.add_parser

    def described(name: str, **kwargs: Any) -> argparse.ArgumentParser:
        # `spice CMD --help` opens with what the command does, as `spice --help` lists it.
        if "description" not in kwargs and "help" in kwargs:
            help_text = kwargs["help"]
            kwargs["description"] = help_text[:1].upper() + help_text[1:] + "."
        parser: argparse.ArgumentParser = add_parser(name, **kwargs)
        return parser

    commands.add_parser = described  # type: ignore[method-assign,assignment]
    for module in (
        _run,
        _metrics,
        _state,
        _replay,
        _replan,
        _check,
        _diff,
        _plot,
        _render,
        _info,
        _events,
        _ingest,
        _sql,
        _export,
        _import,
        _campaign,
        _calibrate,
        _report,
        _floor,
        _view,
        _robots,
    ):
        module.register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `spice` console script; returns the exit code."""
    try:
        args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    except _ArgumentError as err:
        print(f"spice: error: {err}", file=sys.stderr)
        return 2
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
    except OSError as err:
        # What the file system refused (a path under a regular file, a full disk, no
        # permission): one line naming the path; the writers leave no half file behind.
        where = err.filename if err.filename is not None else "output"
        why = err.strerror or str(err)
        if isinstance(err, FileExistsError | NotADirectoryError):
            why = "is a file, where the output needs a folder"
        print(f"spice: error: {where}: {why}", file=sys.stderr)
        return 2

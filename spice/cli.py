"""The `spice` command."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `spice` console script."""
    from spice.cli_main import run

    return run(sys.argv[1:] if argv is None else argv)

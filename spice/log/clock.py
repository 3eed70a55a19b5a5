"""When a run starts on the wall clock: its `created_at` and its clock origin.

A log's MCAP log times are run time plus the run's clock origin, the Unix time
of run time 0, so a viewer's timeline shows when the run happened. It is the
one wall-clock value in a log's messages; decisions never see it. Builds that
must be byte for byte reproducible set `SOURCE_DATE_EPOCH` (the reproducible-builds
convention: whole seconds since 1970), and every run started then takes it.
"""

from __future__ import annotations

import os
import time
from datetime import UTC, datetime

from spice.errors import ConfigError

__all__ = ["SOURCE_DATE_EPOCH", "iso_utc", "run_start"]

SOURCE_DATE_EPOCH = "SOURCE_DATE_EPOCH"
_S = 1_000_000_000


def run_start() -> tuple[str, int]:
    """(`created_at` as ISO 8601 UTC seconds, the clock origin in Unix ns) of a run starting
    now, or at `SOURCE_DATE_EPOCH` when it is set; both name the same whole second."""
    fixed = os.environ.get(SOURCE_DATE_EPOCH)
    if fixed is None:
        seconds = int(time.time())
    else:
        try:
            seconds = int(fixed)
        except ValueError:
            seconds = -1
        if seconds < 0:
            raise ConfigError(
                f"environment {SOURCE_DATE_EPOCH}={fixed!r}: expected whole seconds since 1970"
            )
    return iso_utc(seconds * _S), seconds * _S


def iso_utc(unix_ns: int) -> str:
    """A Unix time in ns as ISO 8601 UTC, to the second (`2026-12-24T11:29:29+00:00`)."""
    return datetime.fromtimestamp(unix_ns // _S, UTC).isoformat(timespec="seconds")

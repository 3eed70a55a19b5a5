"""Argument types of the command line: times in seconds that a run can hold.

Every time becomes integer nanoseconds (`round(s * 1e9)`), so NaN, infinity and
numbers past `MAX_SECONDS` (about 31 years of run time) would fail there with a
traceback; here they are a one-line usage error naming the option instead.
"""

from __future__ import annotations

import argparse
import math

from spice.events import MAX_SECONDS

__all__ = ["seconds"]


def seconds(text: str) -> float:
    """An argparse type: a finite number of seconds within +-`MAX_SECONDS`; the commands
    check the sign where it matters, with their own messages."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or abs(value) > MAX_SECONDS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected a finite number of seconds up to {MAX_SECONDS:g}"
        )
    return value

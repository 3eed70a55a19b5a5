"""Argument types of the command line: times in seconds that a run can hold.

Every time becomes integer nanoseconds (`round(s * 1e9)`), so NaN, infinity and
numbers past `MAX_SECONDS` (about 31 years of run time) would fail there with a
traceback; here they are a one-line usage error naming the option instead.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from spice.kernel.config import MAX_SECONDS

__all__ = ["seconds"]


def seconds(least: float | None = None, *, above: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number of seconds within +-`MAX_SECONDS`, and at least
    (`above`: more than) `least` when given."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
        if not math.isfinite(value) or abs(value) > MAX_SECONDS:
            raise argparse.ArgumentTypeError(
                f"{text!r}: expected a finite number of seconds up to {MAX_SECONDS:g}"
            )
        if least is not None and (value <= least if above else value < least):
            bound = f"more than {least:g}" if above else f"at least {least:g}"
            raise argparse.ArgumentTypeError(f"{text!r}: expected {bound} seconds")
        return value

    parse.__name__ = "seconds"  # argparse names the type in its messages
    return parse

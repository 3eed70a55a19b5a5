"""Argument types of the command line: times in seconds that a run can hold, a port and an
address to serve on.

Every time becomes integer nanoseconds (`round(s * 1e9)`), so NaN, infinity and
numbers past `MAX_SECONDS` (about 31 years of run time) would fail there with a
traceback; here they are a one-line usage error naming the option instead.
"""

from __future__ import annotations

import argparse
import math

from spice.events import MAX_SECONDS

__all__ = ["LOOPBACK", "address", "port", "seconds"]

#: Where the live commands serve unless told otherwise: this machine only.
LOOPBACK = "127.0.0.1"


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


def port(text: str) -> int:
    """An argparse type: a TCP port, 0 (any free one) to 65535."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port (0 to 65535)")
    return value


def address(text: str) -> tuple[str, int]:
    """An argparse type: `[HOST:]PORT` as (host, port); the host is loopback unless given,
    an IPv6 one in brackets (`[::1]:8765`)."""
    host, sep, tail = text.rpartition(":")
    if not sep:
        return LOOPBACK, port(text)
    host = host.removeprefix("[").removesuffix("]") if host.startswith("[") else host
    if not host or (":" in host and not text.startswith("[")):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not [HOST:]PORT (an IPv6 host goes in brackets: [::1]:8765)"
        )
    try:
        return host, port(tail)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"{text!r} is not [HOST:]PORT") from None

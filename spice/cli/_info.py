"""`spice info RUN.mcap`: what a log holds and whether it was closed cleanly."""

from __future__ import annotations

import argparse
import json
from typing import Any

from spice.log import RUN_END, LogReader

__all__ = ["log_info", "register"]

_NS = 1e-9


def register(commands: Any) -> None:
    """Add the `info` subcommand."""
    parser = commands.add_parser("info", help="summarise a run log")
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_run)


def log_info(path: str) -> dict[str, Any]:
    """Duration, topics with counts and rates, metadata and cleanliness of a log."""
    with LogReader(path) as log:
        counts = log.topics()
        span = log.time_range()
        metadata = log.metadata()
        report = log.report
        channels = {c.topic: c for c in log.channels.values()}
    start, end = span if span is not None else (0, 0)
    duration = (end - start) * _NS
    return {
        "file": str(report.path),
        "bytes": report.file_size,
        "closed_cleanly": report.clean,
        "readable_bytes": report.end_offset,
        "end_reason": report.end_reason,
        "messages": sum(counts.values()),
        "start_s": start * _NS,
        "end_s": end * _NS,
        "duration_s": duration,
        "topics": [
            {
                "topic": topic,
                "schema": channels[topic].schema_name,
                "messages": count,
                "rate_hz": count / duration if duration > 0 else 0.0,
            }
            for topic, count in counts.items()
        ],
        "metadata": metadata,
    }


def _run(args: argparse.Namespace) -> int:
    info = log_info(args.log)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"file       {info['file']} ({_size(info['bytes'])})")
    if info["closed_cleanly"]:
        print("closed     yes (summary and index present)")
    else:
        print(
            f"closed     NO: {info['end_reason']}; {info['messages']} messages readable "
            f"in the first {info['readable_bytes']} of {info['bytes']} bytes"
        )
    print(
        f"duration   {info['duration_s']:.3f} s "
        f"(log time {info['start_s']:.3f} s to {info['end_s']:.3f} s)"
    )
    print(f"messages   {info['messages']}")
    if info["topics"]:
        width = max(len(t["topic"]) for t in info["topics"])
        print("topics")
        for t in info["topics"]:
            rate = f"{t['rate_hz']:>8.2f} Hz"
            print(f"  {t['topic']:<{width}}  {t['messages']:>9}  {rate}  {t['schema']}")
    for name, values in info["metadata"].items():
        print(f"metadata   {name}")
        width = max((len(k) for k in values), default=0)
        for key, value in values.items():
            print(f"  {key:<{width}}  {_shown(name, key, value)}")
    return 0


def _shown(record: str, key: str, value: str) -> str:
    """A metadata value as a person reads it: the run's wall time is stored zero-padded to a
    fixed width (so a log's layout does not depend on how long it took), shown plain."""
    if record == RUN_END and key == "wall_s":
        try:
            return f"{float(value):.3f} s"
        except ValueError:
            return value
    return value


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024  # type: ignore[assignment]
    raise AssertionError("unreachable")

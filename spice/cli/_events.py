"""`spice events RUN.mcap`: the events of a log, one JSON object per line."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import msgspec

from spice.cli._types import seconds
from spice.errors import UsageError
from spice.log import LogReader

__all__ = ["register"]

_S = 1_000_000_000


def register(commands: Any) -> None:
    """Add the `events` subcommand."""
    parser = commands.add_parser("events", help="print events as JSON lines")
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument(
        "--topic",
        action="append",
        help="only this topic (repeatable); the viewer channels (/scene/...) only by name",
    )
    parser.add_argument("--since", type=seconds, metavar="S", help="from this run time, seconds")
    parser.add_argument("--until", type=seconds, metavar="S", help="before this run time, seconds")
    parser.add_argument("--limit", type=int, metavar="N", help="at most N events")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.limit is not None and args.limit < 0:
        raise UsageError(f"--limit {args.limit}: expected a count of 0 or more")
    with LogReader(args.log) as log:
        if args.topic:
            log.require_topics(args.topic)
        topics = args.topic
        if not topics:
            # The viewer channels (the scene Foxglove draws) only when asked for by name.
            views = {c.topic for c in log.channels.values() if c.view}
            topics = [t for t in log.topics() if t not in views] if views else None
        start = None if args.since is None else round(args.since * _S)
        end = None if args.until is None else round(args.until * _S)
        encode = msgspec.json.Encoder().encode
        write = sys.stdout.buffer.write
        bad = 0
        for n, (channel, t, payload) in enumerate(log.raw(topics, start, end)):
            if args.limit is not None and n >= args.limit:
                break
            line: dict[str, Any] = {"topic": channel.topic}
            if channel.encoding == "json":
                try:
                    body = msgspec.json.decode(payload)
                except msgspec.DecodeError:
                    bad += 1
                    continue
                if isinstance(body, dict):
                    if "t_ns" not in body:
                        line["t_ns"] = t  # a message that is no event: its log's run time
                    line.update(body)
                else:
                    line["t_ns"], line["value"] = t, body
            else:
                line.update(t_ns=t, encoding=channel.encoding, bytes=len(payload))
            write(encode(line) + b"\n")
        sys.stdout.flush()
        if bad:
            print(f"spice: {args.log}: {bad} messages were not valid JSON", file=sys.stderr)
        if not log.clean and log.report.end_reason:
            print(f"spice: {args.log}: {log.report.end_reason}", file=sys.stderr)
    return 0

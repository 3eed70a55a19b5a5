"""`spice events RUN.mcap`: the events of a log, one JSON object per line."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator
from typing import Any

import msgspec

from spice.cli._types import seconds
from spice.errors import UsageError
from spice.log import ChannelInfo, LogReader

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
    parser.add_argument(
        "--follow",
        action="store_true",
        help="a growing log (a run with --pace realtime): go on printing its events as they "
        "are written, until the run closes it",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.limit is not None and args.limit < 0:
        raise UsageError(f"--limit {args.limit}: expected a count of 0 or more")
    start = None if args.since is None else round(args.since * _S)
    end = None if args.until is None else round(args.until * _S)
    printer = _Printer(args.limit)
    skip = 0  # messages at `start` printed by the previous read of a growing log
    while True:
        with LogReader(args.log) as log:
            if args.topic:
                log.require_topics(args.topic)
            # The viewer channels (the scene Foxglove draws) only when asked for by name;
            # a closed file's index lets their chunks go unread.
            messages = log.raw(log.event_topics(args.topic or None), start, end)
            last, at_last = printer.print(messages, skip, views=not args.topic)
            done = log.clean or not args.follow or printer.full
            if done:
                printer.finish(args.log, log)
                return 0
        if last is not None:
            start, skip = last, at_last
        time.sleep(_FOLLOW_S)


#: How often `--follow` looks at a growing log again (its writer flushes every 0.1 s).
_FOLLOW_S = 0.5


class _Printer:
    """Prints messages as JSON lines, counting what it printed and what was not JSON."""

    def __init__(self, limit: int | None) -> None:
        self.limit = limit
        self.printed = 0
        self.bad = 0
        self._encode = msgspec.json.Encoder().encode
        self._write = sys.stdout.buffer.write

    @property
    def full(self) -> bool:
        """Whether `--limit` messages have been printed."""
        return self.limit is not None and self.printed >= self.limit

    def print(
        self, messages: Iterator[tuple[ChannelInfo, int, bytes]], skip: int, views: bool
    ) -> tuple[int | None, int]:
        """Print `messages` but the first `skip` and, with `views`, the viewer channels';
        return the last one's time and how many printed or skipped had that time."""
        last, at_last = None, 0
        for channel, t, payload in messages:
            if views and channel.view:
                continue
            if t == last:
                at_last += 1
            else:
                last, at_last = t, 1
            if skip:
                skip -= 1
                continue
            if self.full:
                break
            self._line(channel, t, payload)
        sys.stdout.flush()
        return last, at_last

    def _line(self, channel: ChannelInfo, t: int, payload: bytes) -> None:
        line: dict[str, Any] = {"topic": channel.topic}
        if channel.encoding == "json":
            try:
                body = msgspec.json.decode(payload)
            except msgspec.DecodeError:
                self.bad += 1
                return
            if isinstance(body, dict):
                if "t_ns" not in body:
                    line["t_ns"] = t  # a message that is no event: its log's run time
                line.update(body)
            else:
                line["t_ns"], line["value"] = t, body
        else:
            line.update(t_ns=t, encoding=channel.encoding, bytes=len(payload))
        self._write(self._encode(line) + b"\n")
        self.printed += 1

    def finish(self, path: str, log: LogReader) -> None:
        """Say on stderr what was not JSON and where a file without summary ends."""
        if self.bad:
            print(f"spice: {path}: {self.bad} messages were not valid JSON", file=sys.stderr)
        if not log.clean and log.report.end_reason:
            print(f"spice: {path}: {log.report.end_reason}", file=sys.stderr)

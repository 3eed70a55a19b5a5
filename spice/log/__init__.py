"""The append-only MCAP event log: writer, reader and run metadata.

Only this package touches `mcap` (and, later, `rosbags`): bytes and records
below, typed events above.
"""

from spice.log.metadata import ORIGINS, RUN, RUN_END, Origin, RunMetadata
from spice.log.reader import DEFAULT_LIMIT, ChannelInfo, LogReader, ReadReport, read_events
from spice.log.writer import PROFILE, RUN_METADATA, LogWriter

__all__ = [
    "DEFAULT_LIMIT",
    "ORIGINS",
    "PROFILE",
    "RUN",
    "RUN_END",
    "RUN_METADATA",
    "ChannelInfo",
    "LogReader",
    "LogWriter",
    "Origin",
    "ReadReport",
    "RunMetadata",
    "read_events",
]

"""The append-only MCAP event log: writer, reader and run metadata.

Only this package touches `mcap` (and, later, `rosbags`): bytes and records
below, typed events above. `salvage_records` reads the complete records of
any MCAP file cut short (a rosbag2 recording that stopped), for `spice.ros2`.
"""

from spice.log.metadata import ORIGINS, RUN, RUN_END, Origin, RunMetadata
from spice.log.observers import ObserverGroup, observers
from spice.log.reader import DEFAULT_LIMIT, ChannelInfo, LogReader, ReadReport, read_events
from spice.log.salvage import (
    SalvagedChannel,
    SalvagedMessage,
    SalvagedRecords,
    mcap_is_cut,
    salvage_records,
)
from spice.log.writer import PROFILE, RUN_METADATA, LogObserver, LogWriter

__all__ = [
    "DEFAULT_LIMIT",
    "ORIGINS",
    "PROFILE",
    "RUN",
    "RUN_END",
    "RUN_METADATA",
    "ChannelInfo",
    "LogObserver",
    "LogReader",
    "LogWriter",
    "ObserverGroup",
    "Origin",
    "ReadReport",
    "RunMetadata",
    "SalvagedChannel",
    "SalvagedMessage",
    "SalvagedRecords",
    "mcap_is_cut",
    "observers",
    "read_events",
    "salvage_records",
]

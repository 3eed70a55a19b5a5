"""What a `ScenePainter` draws onto: a run log, or anything that takes its messages alike."""

from __future__ import annotations

from typing import Protocol

__all__ = ["SceneSink"]


class SceneSink(Protocol):
    """The three things of a `LogWriter` a painter uses; a live server offers them too."""

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        """A channel of JSON messages with their JSON Schema; its id for `write_message`."""
        ...

    def write_message(self, channel: int, t_ns: int, data: bytes) -> None:
        """One message of an `add_channel` channel at run time `t_ns`."""
        ...

    @property
    def clock_origin_ns(self) -> int:
        """Unix time of run time 0, ns: messages are stamped with it plus run time."""
        ...

"""Batch decoding of message payloads into typed events.

One msgspec call decodes all payloads of a channel in a chunk, joined into
one JSON array; a batch that fails is decoded one payload at a time, and the
payloads that still fail are counted, never dropped silently.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import msgspec

from spice.events import Event
from spice.log._chunks import MessageBatch
from spice.log._types import ChannelInfo, ReadReport

__all__ = ["BatchDecoder"]


class BatchDecoder:
    """Decode batches of a file's messages; `channels` is the reader's, shared as it grows."""

    def __init__(self, channels: dict[int, ChannelInfo], report: ReadReport) -> None:
        self.channels = channels
        self.report = report
        self.decoders: dict[int, msgspec.json.Decoder[Any]] = {}

    def _decoder(self, channel: int) -> msgspec.json.Decoder[Any] | None:
        decoder = self.decoders.get(channel)
        if decoder is None:
            cls = self.channels[channel].event_type
            if cls is None:
                return None
            decoder = self.decoders[channel] = msgspec.json.Decoder(list[cls])  # type: ignore[valid-type]
        return decoder

    def decode(self, batch: MessageBatch) -> list[Event]:
        by_channel: dict[int, list[bytes]] = {}
        for channel, payload in zip(batch.channels, batch.payloads, strict=True):
            by_channel.setdefault(channel, []).append(payload)
        decoded: dict[int, Iterator[Event]] = {}
        for channel, payloads in by_channel.items():
            decoded[channel] = iter(self._decode_channel(channel, payloads))
        if len(by_channel) == 1:
            return list(next(iter(decoded.values())))
        out: list[Event] = []
        skip = {c for c in by_channel if self.channels[c].event_type is None}
        for channel in batch.channels:
            if channel in skip:
                continue
            event = next(decoded[channel], None)
            if event is not None:
                out.append(event)
        return out

    def _decode_channel(self, channel: int, payloads: list[bytes]) -> list[Event]:
        info = self.channels[channel]
        decoder = self._decoder(channel)
        if decoder is None:
            self.report.unknown[info.topic] += len(payloads)
            return []
        try:
            events: list[Event] = decoder.decode(b"[" + b",".join(payloads) + b"]")
            return events
        except (msgspec.DecodeError, msgspec.ValidationError):
            return self._decode_each(info, payloads)

    def _decode_each(self, info: ChannelInfo, payloads: list[bytes]) -> list[Event]:
        assert info.event_type is not None
        decode: Callable[[bytes], Event] = msgspec.json.Decoder(info.event_type).decode
        out: list[Event] = []
        for payload in payloads:
            try:
                out.append(decode(payload))
            except (msgspec.DecodeError, msgspec.ValidationError):
                self.report.unreadable[info.topic] += 1
        return out

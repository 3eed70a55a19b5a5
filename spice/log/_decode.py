"""Batch decoding of message payloads into typed events.

One msgspec call decodes all payloads of a channel in a chunk, joined into
one JSON array; a batch that fails is decoded one payload at a time, and the
payloads that still fail are counted, never dropped silently.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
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

    def decode(self, batch: MessageBatch) -> tuple[list[Event], list[bytes]]:
        """The batch's events in file order, with the payload each was decoded from."""
        channels, payloads = batch.channels, batch.payloads
        if not channels:
            return [], []
        counts = Counter(channels)
        if len(counts) == 1:
            flat = self._decode_channel(channels[0], payloads)
        else:
            # Group the payloads by channel (ascending id) with one C-level
            # sort, decode each group, then put every event back at its
            # message's place: `order` lists the messages as `flat` holds
            # them, its inverse where each one goes.
            order = sorted(range(len(channels)), key=channels.__getitem__)
            grouped = [payloads[i] for i in order]
            flat, at = [], 0
            for channel in sorted(counts):
                flat += self._decode_channel(channel, grouped[at : at + counts[channel]])
                at += counts[channel]
            flat = [flat[i] for i in sorted(range(len(order)), key=order.__getitem__)]
        if None not in flat:
            return flat, payloads  # type: ignore[return-value]
        kept = [(e, p) for e, p in zip(flat, payloads, strict=True) if e is not None]
        return [e for e, _ in kept], [p for _, p in kept]

    def _decode_channel(self, channel: int, payloads: list[bytes]) -> list[Event | None]:
        """One event per payload; None for those that are unknown or unreadable (counted)."""
        info = self.channels[channel]
        decoder = self._decoder(channel)
        if decoder is None:
            self.report.unknown[info.topic] += len(payloads)
            return [None] * len(payloads)
        try:
            events: list[Event | None] = decoder.decode(b"[" + b",".join(payloads) + b"]")
            return events
        except (msgspec.DecodeError, msgspec.ValidationError):
            return self._decode_each(info, payloads)

    def _decode_each(self, info: ChannelInfo, payloads: list[bytes]) -> list[Event | None]:
        assert info.event_type is not None
        decode: Callable[[bytes], Event] = msgspec.json.Decoder(info.event_type).decode
        out: list[Event | None] = []
        for payload in payloads:
            try:
                out.append(decode(payload))
            except (msgspec.DecodeError, msgspec.ValidationError):
                self.report.unreadable[info.topic] += 1
                out.append(None)
        return out

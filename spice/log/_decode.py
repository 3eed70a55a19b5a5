"""Batch decoding of message payloads into typed events.

One msgspec call decodes all payloads of a channel in a chunk, joined into
one JSON array; a batch that fails is decoded one payload at a time, and the
payloads that still fail are counted, never dropped silently.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from operator import itemgetter
from typing import Any

import msgspec
import numpy as np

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
        ids = np.array(channels)
        order = np.argsort(ids, kind="stable")
        ids = ids[order]
        edges = (np.flatnonzero(ids[1:] != ids[:-1]) + 1).tolist()
        if not edges:
            flat = self._decode_channel(channels[0], payloads)
        else:
            # Group the payloads by channel (ascending id) with one stable
            # argsort, decode each group, then put every event back at its
            # message's place through the inverse permutation: the grouping
            # and the putting back in C (itemgetter over 2 or more indexes
            # gives a tuple), the decoding one msgspec call per group.
            grouped = itemgetter(*order.tolist())(payloads)
            cuts = [0, *edges, len(channels)]
            decoded: list[Event | None] = []
            for a, b in itertools.pairwise(cuts):
                decoded += self._decode_channel(int(ids[a]), grouped[a:b])
            inverse = np.empty(len(order), dtype=np.intp)
            inverse[order] = np.arange(len(order))
            flat = list(itemgetter(*inverse.tolist())(decoded))
        if None not in flat:
            return flat, payloads  # type: ignore[return-value]
        kept = [(e, p) for e, p in zip(flat, payloads, strict=True) if e is not None]
        return [e for e, _ in kept], [p for _, p in kept]

    def _decode_channel(self, channel: int, payloads: Sequence[bytes]) -> list[Event | None]:
        """One event per payload; None for those that are unknown or unreadable (counted)."""
        info = self.channels[channel]
        decoder = self._decoder(channel)
        if decoder is None:
            skipped = self.report.views if info.view else self.report.unknown
            skipped[info.topic] += len(payloads)
            return [None] * len(payloads)
        try:
            events: list[Event | None] = decoder.decode(b"[" + b",".join(payloads) + b"]")
            return events
        except (msgspec.DecodeError, msgspec.ValidationError):
            return self._decode_each(info, payloads)

    def _decode_each(self, info: ChannelInfo, payloads: Sequence[bytes]) -> list[Event | None]:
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

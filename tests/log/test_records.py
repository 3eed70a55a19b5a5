"""The reader's own ChunkIndex parser reads what the `mcap` library's does."""

from __future__ import annotations

import io
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mcap.data_stream import ReadDataStream
from mcap.records import ChunkIndex

from spice.log._records import RECORD_HEADER, encode_record, parse_chunk_index

_U64 = st.integers(0, (1 << 64) - 1)

chunk_indexes = st.builds(
    ChunkIndex,
    message_start_time=_U64,
    message_end_time=_U64,
    chunk_start_offset=_U64,
    chunk_length=_U64,
    message_index_offsets=st.dictionaries(st.integers(0, 0xFFFF), _U64, max_size=40),
    message_index_length=_U64,
    compression=st.sampled_from(["", "zstd", "lz4", "ü"]),
    compressed_size=_U64,
    uncompressed_size=_U64,
)


def _body(index: ChunkIndex) -> bytes:
    return encode_record(index)[RECORD_HEADER.size :]


@given(chunk_indexes)
def test_it_reads_what_mcap_writes_as_mcap_reads_it(index: ChunkIndex) -> None:
    body = _body(index)
    ours = parse_chunk_index(body)
    theirs = ChunkIndex.read(ReadDataStream(io.BytesIO(body)))
    assert ours == theirs == index


@given(chunk_indexes, st.binary(max_size=16))
def test_fields_a_later_format_appends_are_ignored(index: ChunkIndex, extra: bytes) -> None:
    assert parse_chunk_index(_body(index) + extra) == index


@given(chunk_indexes, st.data())
def test_a_body_cut_short_is_an_error_never_a_wrong_index(
    index: ChunkIndex, data: st.DataObject
) -> None:
    body = _body(index)
    cut = data.draw(st.integers(0, len(body) - 1))
    with pytest.raises((ValueError, struct.error)):
        parse_chunk_index(body[:cut])


def test_an_offsets_map_of_part_entries_is_refused() -> None:
    index = ChunkIndex(
        message_start_time=1,
        message_end_time=2,
        chunk_start_offset=3,
        chunk_length=4,
        message_index_offsets={7: 8},
        message_index_length=9,
        compression="zstd",
        compressed_size=10,
        uncompressed_size=11,
    )
    body = bytearray(_body(index))
    body[32:36] = (9).to_bytes(4, "little")  # the map's byte length: not whole entries
    with pytest.raises(ValueError, match="not whole entries"):
        parse_chunk_index(bytes(body))

"""Files written by SPICE open with the `mcap` library, as any MCAP tool would."""

from __future__ import annotations

import json
from pathlib import Path

from mcap.reader import NonSeekingReader, make_reader
from mcap.stream_reader import StreamReader

from spice.events import Pose, RunEnded
from spice.log import LogReader, LogWriter

from .test_roundtrip import poses


def test_mcap_library_reads_summary_schemas_and_messages(tmp_path: Path) -> None:
    events = [*poses(500), RunEnded(t_ns=500 * 10**8, source="runtime", reason="completed")]
    path = tmp_path / "run.mcap"
    with LogWriter(path, metadata={"seed": "7"}, chunk_bytes=2048) as log:
        log.write_all(events)
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == len(events)
        assert {c.topic for c in summary.channels.values()} == {"/fleet/pose", "/run/ended"}
        assert all(s.encoding == "jsonschema" for s in summary.schemas.values())
        assert all(c.message_encoding == "json" for c in summary.channels.values())
        messages = [json.loads(m.data) for _, _, m in reader.iter_messages(log_time_order=True)]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert metadata == {"spice.run": {"seed": "7"}}
    assert messages[0] == json.loads(_json(events[0]))
    assert len(messages) == len(events)


def test_crc_validating_stream_reader_accepts_the_file(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    with LogWriter(path, chunk_bytes=1024) as log:
        log.write_all(poses(200))
    with path.open("rb") as f:
        records = list(StreamReader(f, validate_crcs=True).records)
    assert sum(type(r).__name__ == "Message" for r in records) == 200
    with path.open("rb") as f:
        assert sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages()) == 200


def test_files_from_the_mcap_writer_read_as_events(tmp_path: Path) -> None:
    from mcap.writer import Writer

    from spice.events import schema_bytes

    path = tmp_path / "foreign.mcap"
    events = poses(30)
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        schema = writer.register_schema(Pose.schema_name, "jsonschema", schema_bytes(Pose))
        channel = writer.register_channel(Pose.topic, "json", schema)
        other = writer.register_channel("/other", "json", schema)
        for e in events:
            writer.add_message(channel, e.t_ns, _json(e).encode(), e.t_ns)
        writer.add_message(other, 0, b"{}", 0)
        writer.finish()
    with LogReader(path) as reader:
        assert list(reader.events()) == events
        assert reader.report.unknown == {"/other": 1}


def _json(event: Pose | RunEnded) -> str:
    import msgspec

    return msgspec.json.encode(event).decode()

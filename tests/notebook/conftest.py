"""The runs the notebook tests read: the one docs/notebook.md is written against (made with
the page's own two commands), a log with a Foxglove channel, and a tampered copy of the run
that a replay must reject."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import msgspec
import pytest

from spice.cli import main
from spice.events import Pose, schema_bytes
from spice.log import RUN, LogReader, LogWriter, RunMetadata

#: The commands at the top of docs/notebook.md, run in the folder the page's paths are in.
COMMANDS = (
    ["run", "--carriers", "3", "--duration", "60", "--seed", "1", "-o", "runs/stap-3.mcap"],
    ["ingest", "runs/", "--db", "runs.duckdb"],
)
SCENE = "/scene/update"


@dataclass(frozen=True)
class Made:
    """The folder of the page and the logs in it."""

    folder: Path
    run: Path
    db: Path
    foxglove: Path
    tampered: Path


@pytest.fixture(scope="session")
def made(tmp_path_factory: pytest.TempPathFactory) -> Made:
    folder = tmp_path_factory.mktemp("notebook")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(folder)
        for command in COMMANDS:
            assert main(command) == 0, command
    run = folder / "runs" / "stap-3.mcap"
    return Made(
        folder,
        run,
        folder / "runs.duckdb",
        foxglove_log(folder / "foxglove.mcap"),
        tampered_copy(run, folder / "tampered.mcap"),
    )


def foxglove_log(path: Path) -> Path:
    """Poses beside a Foxglove view channel: a topic with no SPICE event type."""
    from mcap.writer import Writer

    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        pose_schema = writer.register_schema(Pose.schema_name, "jsonschema", schema_bytes(Pose))
        poses = writer.register_channel(Pose.topic, "json", pose_schema)
        scene_schema = writer.register_schema("foxglove.SceneUpdate", "jsonschema", b"{}")
        scene = writer.register_channel(SCENE, "json", scene_schema)
        for i in range(5):
            t = i * 100_000_000
            pose = Pose(t_ns=t, source="sim", carrier="c1", x=float(i), y=0.0, theta=0.0)
            writer.add_message(poses, t, msgspec.json.encode(pose), t)
            writer.add_message(scene, t, b'{"entities": []}', t)
        writer.finish()
    return path


def tampered_copy(source: Path, path: Path) -> Path:
    """The run with one simulator pose moved by 1 m: the replay re-derives the true one."""
    with LogReader(source) as log:
        events = list(log.events())
        metadata = log.metadata()
    index = next(i for i, e in enumerate(events) if isinstance(e, Pose) and e.t_ns > 20 * 10**9)
    moved = events[index]
    assert isinstance(moved, Pose)
    events[index] = msgspec.structs.replace(moved, x=moved.x + 1.0)
    run = RunMetadata.decode(metadata[RUN], source)
    with LogWriter(path, metadata=run, flush_wall_s=None) as log:
        for name, values in metadata.items():
            if name != RUN:
                log.add_metadata(name, values)
        log.write_all(events)
    return path

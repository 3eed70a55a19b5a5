"""`spice run --pace realtime --live`: a real WebSocket client watches the run while it happens."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

from spice.log import LogReader
from tests.live.client import WORKTREE, Client, free_port, interrupt, served_url, spice

_SCENE = {"foxglove.Grid", "foxglove.FrameTransforms", "foxglove.SceneUpdate"}


def test_a_realtime_run_is_watched_live_and_ctrl_c_leaves_a_whole_log(tmp_path: Path) -> None:
    out = tmp_path / "live.mcap"
    port = free_port()
    proc = spice("run", "--pace", "realtime", "--live", f"127.0.0.1:{port}", "--duration", "8",
                 "--carriers", "3", "--strategy", "stap", "-o", str(out))  # fmt: skip
    try:
        url = served_url(proc)
        assert url == f"ws://127.0.0.1:{port}"
        client = Client(url)
        client.wait_for_channels(_SCENE | {"spice.fleet.Pose"})
        assert client.server_info["op"] == "serverInfo"
        assert "time" in client.server_info["capabilities"]
        client.subscribe_all()
        messages = client.messages(3.0)
        client.close()
    finally:
        code, err = interrupt(proc)
    assert code == 130, err
    assert err.strip().splitlines() == [f"stopped: the log {out} is closed and readable up to here"]

    # Every message decoded against its advertised schema (Client.receive validates);
    # a client that came after the start still got the floor and the scene as it stood.
    schemas = {m.schema_name for m in messages}
    assert schemas >= _SCENE
    assert any(name.startswith("spice.") for name in schemas)
    times = [m.log_time for m in messages]
    assert times == sorted(times)
    assert client.times == sorted(client.times) and client.times

    with LogReader(out) as log:
        assert log.clean
        origin = log.clock_origin_ns
        recorded = {(c.topic, origin + t, payload) for c, t, payload in log.raw()}
        end = max(t for _, t, _ in recorded)
    # Events are sent as the log writes them, byte for byte, at the log's own times.
    events = [m for m in messages if not m.topic.startswith("/scene/")]
    assert events
    for m in events:
        assert (m.topic, m.log_time, m.payload) in recorded
        assert origin + m.json()["t_ns"] == m.log_time
    for m in messages:
        assert origin <= m.log_time <= end
    # The scene as drawn live is the log's: the same transforms at the same instants.
    frames = [m for m in messages if m.topic == "/scene/tf"]
    assert sum((m.topic, m.log_time, m.payload) in recorded for m in frames) >= len(frames) - 1


def test_live_needs_realtime(tmp_path: Path) -> None:
    result = _spice("run", "--live", "9", "--duration", "1", "-o", str(tmp_path / "x.mcap"))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "spice: error: run: --live serves a run as it happens and needs --pace realtime "
        "(to watch a recorded run, use spice view RUN.mcap)"
    ]
    assert not (tmp_path / "x.mcap").exists()


def test_a_port_in_use_is_one_line(tmp_path: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = _spice("run", "--pace", "realtime", "--live", str(port), "--duration", "1",
                        "-o", str(tmp_path / "x.mcap"))  # fmt: skip
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"spice: error: cannot serve on 127.0.0.1:{port}"
    )
    assert "in use" in lines[0]
    assert not (tmp_path / "x.mcap").exists()


def test_a_bad_address_is_a_usage_error(tmp_path: Path) -> None:
    result = _spice("run", "--pace", "realtime", "--live", "host:port", "-o", str(tmp_path / "x"))
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        "spice: error: run: argument --live: 'host:port' is not [HOST:]PORT (see spice run --help)"
    ]


def test_foxglove_is_imported_only_by_the_live_commands(tmp_path: Path) -> None:
    # `import spice`, the CLI and a run without --live never load foxglove-sdk.
    out = str(tmp_path / "r.mcap")
    script = (
        "import sys, spice, spice.cli, spice.runtime.simulation\n"
        "from spice.cli import main\n"
        f"assert main(['run', '--duration', '1', '--carriers', '1', '-o', {out!r}]) == 0\n"
        "assert not [m for m in sys.modules if m.split('.')[0] == 'foxglove'], 'foxglove'\n"
        "import spice.live\n"
        "assert 'foxglove' in sys.modules\n"
    )  # fmt: skip
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            env=_env(), timeout=60)  # fmt: skip
    assert result.returncode == 0, result.stderr


def _spice(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "spice", *args], capture_output=True, text=True,
                          env=_env(), timeout=60)  # fmt: skip


def _env() -> dict[str, str]:
    import os

    return dict(os.environ, PYTHONPATH=str(WORKTREE))

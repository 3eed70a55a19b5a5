"""`spice events --follow` prints a growing log's events as its run writes them, each once."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from spice.log import read_events

SPICE = [sys.executable, "-m", "spice"]


def test_follow_prints_every_event_of_a_growing_log_once(tmp_path: Path) -> None:
    out = tmp_path / "live.mcap"
    run = subprocess.Popen(
        [*SPICE, "run", "--pace", "realtime", "--carriers", "2", "--duration", "2",
         "-o", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 30
        while not out.exists() or out.stat().st_size < 2000:
            assert time.monotonic() < deadline and run.poll() is None, "the run wrote nothing"
            time.sleep(0.05)
        follow = subprocess.run(
            [*SPICE, "events", str(out), "--follow"], capture_output=True, text=True, timeout=60
        )
    finally:
        run.wait(timeout=60)
    assert run.returncode == 0
    assert follow.returncode == 0, follow.stderr
    lines = [json.loads(line) for line in follow.stdout.splitlines()]
    events = read_events(out)  # the finished log
    assert [(e["topic"], e["t_ns"]) for e in lines] == [(e.topic, e.t_ns) for e in events]
    assert lines[-1]["topic"] == "/run/ended"
    assert not any(e["topic"].startswith("/scene/") for e in lines)


def test_follow_of_a_closed_log_is_the_same_as_without(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    subprocess.run([*SPICE, "run", "--carriers", "2", "--duration", "5", "-o", str(out)],
                   check=True, capture_output=True)  # fmt: skip
    plain = subprocess.run([*SPICE, "events", str(out)], capture_output=True, check=True)
    followed = subprocess.run(
        [*SPICE, "events", str(out), "--follow"], capture_output=True, check=True, timeout=30
    )
    assert followed.stdout == plain.stdout and plain.stdout

"""A writer killed with SIGKILL leaves an exact prefix, losing at most one flush window."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from spice.events import Pose
from spice.log import LogReader

pytestmark = pytest.mark.skipif(os.name != "posix", reason="needs SIGKILL")

# The child writes event i at run time i ms, paced in wall time, and reports
# after every write how many it has handed to the writer.
CHILD = textwrap.dedent(
    """
    import sys, time
    from spice.events import Pose
    from spice.log import LogWriter
    path, pause = sys.argv[1], float(sys.argv[2])
    with LogWriter(path) as log:
        for i in range(10**9):
            log.write(Pose(t_ns=i * 1_000_000, source="sim", carrier="c", x=i, y=0.0, theta=0.0))
            print(i + 1, flush=True)
            if pause:
                time.sleep(pause)
    """
)


def expected(n: int) -> list[Pose]:
    return [
        Pose(t_ns=i * 1_000_000, source="sim", carrier="c", x=float(i), y=0.0, theta=0.0)
        for i in range(n)
    ]


def kill_after(path: Path, pause: float, written: int) -> int:
    """Run the child until it reports `written` events, SIGKILL it; the last count it reported."""
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), str(pause)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert child.stdout is not None
    last = 0
    for line in child.stdout:
        last = int(line)
        if last >= written:
            break
    child.send_signal(signal.SIGKILL)
    child.wait()
    return last


@pytest.mark.parametrize(
    ("pause", "written", "window"),
    [
        # Fast: the 1 s run-time rule (1000 events) closes chunks first.
        (0.0, 20_000, 1000),
        # Slow (about 500 events/s): the 100 ms wall-time rule comes first,
        # about 50 events; allow for the scheduling of a shared machine.
        (0.002, 800, 400),
    ],
)
def test_sigkill_loses_at_most_the_flush_window(
    tmp_path: Path, pause: float, written: int, window: int
) -> None:
    path = tmp_path / "killed.mcap"
    reported = kill_after(path, pause, written)
    with LogReader(path) as reader:
        back = list(reader.events())
        assert not reader.clean
        assert reader.report.end_reason
    assert back == expected(len(back))
    assert len(back) >= reported - window, (len(back), reported)

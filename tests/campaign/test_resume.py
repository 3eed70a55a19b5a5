"""Acceptance: a campaign killed halfway and restarted produces the same database as one
run straight through."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from spice.campaign import load_plan, run_campaign
from tests.campaign._compare import NOT_COMPARED, database_rows, log_identities

PLAN = """
name = "killed"
duration_s = 120
repetitions = 3
base_seed = 11

[factors]
strategy = ["fpsp-sq", "fpsp-dq", "stap"]
carriers = [3]
"""


def _children(pid: int) -> set[int]:
    """The live child processes of `pid` (Linux /proc), empty elsewhere."""
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found.update(int(c) for c in (task / "children").read_text().split())
        except (FileNotFoundError, ProcessLookupError):
            continue  # a thread that ended between the listing and the read has no children
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"  # a zombie has finished; only its exit status is left


def test_killed_and_restarted_campaign_makes_the_same_database(tmp_path: Path) -> None:
    """SIGKILL a `spice campaign` once some of its runs are done, restart it, and compare
    its `runs.duckdb` with that of the same plan run straight through in another folder:
    every table and view, every row, in a total order (`ORDER BY ALL`), every column but
    those in `NOT_COMPARED` (`runs.file`: location; `runs.created_at`, `runs.ingested_at`:
    wall clock; `runs.digest`: a hash of bytes that include the wall-clock metadata). The
    logs are compared too, byte for byte outside their wall-clock metadata fields."""
    plan_file = tmp_path / "killed.toml"
    plan_file.write_text(PLAN)
    plan = load_plan(plan_file)
    killed = tmp_path / "killed"
    args = ["campaign", str(plan_file), "-o", str(killed), "--jobs", "2", "--no-progress"]
    proc = subprocess.Popen([sys.executable, "-m", "spice", *args], stderr=subprocess.PIPE)
    pool: set[int] = set()
    deadline = time.monotonic() + 120
    while len(list(killed.glob("*.mcap"))) < 2:
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        assert time.monotonic() < deadline, "no two runs finished in 120 s"
        if sys.platform == "linux":
            pool |= _children(proc.pid)
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished = sorted(killed.glob("*.mcap"))
    assert 2 <= len(finished) < len(plan.runs), "the kill came too late to test a resume"
    assert not (killed / "runs.duckdb").exists()
    if pool:  # the pool's processes die with the campaign instead of running on
        wait_until = time.monotonic() + 10
        while any(_alive(pid) for pid in pool) and time.monotonic() < wait_until:
            time.sleep(0.05)
        assert not [pid for pid in pool if _alive(pid)]

    # The killed attempts' files: their own, and the writer's partial files and claims.
    parts = sorted({*killed.glob(".*.part"), *killed.glob("..*")})
    resumed = run_campaign(plan, killed, jobs=2, progress=False)
    assert sorted(resumed.skipped) == finished
    assert len(resumed.ran) == len(plan.runs) - len(finished)
    assert sorted(resumed.removed) == parts
    assert not list(killed.glob(".*.part")) and not list(killed.glob("..*"))

    straight = run_campaign(plan, tmp_path / "straight", jobs=2, progress=False)
    assert len(straight.ran) == len(plan.runs)
    assert log_identities(killed) == log_identities(tmp_path / "straight")
    rows_killed = database_rows(killed / "runs.duckdb")
    rows_straight = database_rows(tmp_path / "straight" / "runs.duckdb")
    assert set(rows_killed) == set(rows_straight)
    assert {"runs", "fleet_pose", "run_metrics"} <= set(rows_killed)
    assert len(rows_killed["runs"]) == len(plan.runs)
    for name, rows in rows_straight.items():
        assert rows_killed[name] == rows, f"table {name} differs"
    assert {table for table, _ in NOT_COMPARED} == {"runs"}

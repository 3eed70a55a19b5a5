"""A control-scope replay checked in time segments on several cores (issue 5)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.events import GoalSet, TaskAssigned, WorkstationAssigned
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.runtime.recording import load_recording
from spice.runtime.replay import Divergence, replay
from spice.runtime.segments import ByChunks, cuts_of
from spice.runtime.simulation import simulate
from tests.logs import copy_with

_PERIOD = 100_000_000

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="segments fork workers (Linux)")

# Each replay runs in a new interpreter: earlier tests leave threads behind
# (dask, tqdm), and with threads about `replay` rightly refuses to fork.
_REPLAY = """
import json, sys
from pathlib import Path
from spice.runtime.recording import load_recording
from spice.runtime.replay import Divergence, _in_segments, replay
from spice.runtime.segments import ByChunks, can_fork

assert can_fork()
out = {}
for jobs in (1, 2):
    try:
        r = replay(sys.argv[1], "control", segmenter=ByChunks(jobs, 0) if jobs > 1 else None)
        out[str(jobs)] = [r.segments, r.events, r.decisions, r.digest, r.complete]
    except Divergence as err:
        out[str(jobs)] = [err.index, str(err)]
# The segmented check alone: a clean pass, or None (then one sequence).
r = _in_segments(Path(sys.argv[1]), ByChunks(2, 0))
out["split"] = None if r is None else [r.segments, r.events, r.decisions, r.digest, r.complete]
try:
    r = replay(load_recording(sys.argv[1]), "control", segmenter=ByChunks(2, 0))
    out["recording"] = [r.events, r.decisions, r.digest, r.complete]
except Divergence as err:
    out["recording"] = [err.index, str(err)]
print(json.dumps(out))
"""


def replayed(path: Path) -> dict[str, Any]:
    """Control-scope replays of `path` with 1 and 2 jobs, in a fresh interpreter."""
    done = subprocess.run(
        [sys.executable, "-c", _REPLAY, str(path)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    result: dict[str, Any] = json.loads(done.stdout.splitlines()[-1])
    return result


def _cut(path: Path) -> int:
    """Where a replay in two segments cuts the log."""
    with LogReader(path) as log:
        (cut,) = ByChunks(2, 0).cuts(log, _PERIOD)
    return cut


@pytest.fixture(scope="module", params=["stap", "fpsp-sq", "fpsp-dq"])
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    config = RunConfig(carriers=5, duration_s=240, seed=3, strategy=request.param)
    path = tmp_path_factory.mktemp("segments") / f"{request.param}.mcap"
    simulate(config, path)
    return path


def test_segments_give_what_one_sequence_gives(run: Path) -> None:
    result = replayed(run)
    segments, *alone = result["1"]
    assert result["2"] == [2, *alone] and segments == 1
    assert result["split"] == [2, *alone] and result["recording"] == alone
    assert alone[0] == len(load_recording(run).events) and alone[3] is True


@pytest.mark.parametrize("where", ["first", "later"])
def test_a_flipped_decision_is_found_at_the_same_event_in_either_segment(
    run: Path, tmp_path: Path, where: str
) -> None:
    recording = load_recording(run)
    cut = _cut(run)
    chosen = [
        i
        for i, e in enumerate(recording.events)
        if isinstance(e, WorkstationAssigned | TaskAssigned)
        and (e.t_ns < cut) == (where == "first")
    ]
    index = chosen[len(chosen) // 2]
    event = recording.events[index]
    if isinstance(event, WorkstationAssigned):
        change: dict[str, object] = {"score": event.score + 1.0}
    else:
        assert isinstance(event, TaskAssigned)
        change = {"task_id": event.task_id + 1}
    bad = tmp_path / "flipped.mcap"
    copy_with(run, bad, index, change)
    result = replayed(bad)
    assert result["1"] == result["2"] == result["recording"] and result["split"] is None
    assert result["1"][0] == index and f"event {index} at t=" in result["1"][1]


def test_a_crashed_log_is_checked_in_one_sequence_up_to_its_last_complete_event(
    run: Path, tmp_path: Path
) -> None:
    cut = tmp_path / "crashed.mcap"
    cut.write_bytes(run.read_bytes()[: run.stat().st_size * 2 // 3])
    result = replayed(cut)
    # No chunk index in a cut file to cut it by: read whole and checked in one sequence.
    assert result["1"][0] == 1 and result["2"] == result["1"]
    assert result["split"] is None
    assert result["recording"] == result["1"][1:]
    alone = result["1"][1:]
    assert alone[0] == len(load_recording(cut).events) and alone[3] is False


def test_a_decision_differing_only_in_the_sign_of_zero_diverges(tmp_path: Path) -> None:
    """0.0 == -0.0, but a replay is byte for byte: the recorded bytes must come out again."""
    path = tmp_path / "run.mcap"
    simulate(RunConfig(carriers=2, duration_s=60, seed=1), path)
    events = load_recording(path).events
    index = next(i for i, e in enumerate(events) if isinstance(e, GoalSet) and e.theta == 0.0)
    bad = tmp_path / "signed.mcap"
    copy_with(path, bad, index, {"theta": -0.0})
    with pytest.raises(Divergence) as caught:
        replay(load_recording(bad), "control")
    assert caught.value.index == index


@settings(max_examples=200, deadline=None)
@given(
    sizes=st.lists(st.integers(1, 10**6), min_size=1, max_size=80),
    seconds=st.integers(1, 20),
    jobs=st.integers(1, 6),
)
def test_cuts_from_chunk_sizes_increase_on_periods_inside_the_log(
    sizes: list[int], seconds: int, jobs: int
) -> None:
    span = seconds * 10 * _PERIOD
    spans = [(i * span, (i + 1) * span - _PERIOD, size) for i, size in enumerate(sizes)]
    cuts = cuts_of(spans, jobs, _PERIOD)
    assert len(cuts) <= jobs - 1
    assert all(at % _PERIOD == 0 and 0 < at <= spans[-1][1] for at in cuts)
    assert cuts == sorted(set(cuts))


def test_a_log_too_small_to_pay_for_segments_is_not_cut(run: Path) -> None:
    with LogReader(run) as log:
        size = sum(s for _, _, s in log.chunk_spans())
        assert ByChunks(2).cuts(log, _PERIOD) == []  # a 240 s 5-carrier log: well below
        assert ByChunks(2, min_bytes=size).cuts(log, _PERIOD)
        assert ByChunks(2, min_bytes=size + 1).cuts(log, _PERIOD) == []

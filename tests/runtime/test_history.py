"""Folding the history without its spent poses gives the state folding all of it gives."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pytest

from spice.events import Event, Pose
from spice.kernel.config import RunConfig
from spice.kernel.fold import Projection
from spice.log import LogReader
from spice.runtime import history
from spice.runtime.assemble import assemble
from spice.runtime.feeds import InputFeed
from spice.runtime.history import history_before
from spice.runtime.recording import load_recording
from spice.runtime.resume import replay_system, resume
from spice.runtime.simulation import simulate
from spice.runtime.snapshots import _dump

_S = 1_000_000_000


@pytest.fixture(scope="module", params=["stap", "fpsp-sq", "fpsp-dq"])
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    config = RunConfig(carriers=5, duration_s=150, seed=3, strategy=request.param)
    path = tmp_path_factory.mktemp("history") / f"{request.param}.mcap"
    simulate(config, path)
    return path


def _state(config: RunConfig, events: Sequence[Event]) -> bytes:
    """The pickled components (but the feeds) with `events` folded in."""
    loop = resume(replay_system(config, [], []), events, lambda e: None)
    return _dump([c for c in loop.components if not isinstance(c, InputFeed)])


def _history(log: LogReader, at_ns: int) -> list[Event]:
    """What a worker of a control replay folds before `at_ns`."""
    config = load_recording(log.path).config
    return history_before(log, at_ns, Projection(replay_system(config, [], []).components))


@pytest.mark.parametrize("at_s", [1.05, 30.0, 61.37, 100.0, 149.9])
def test_the_thinned_history_folds_to_the_same_state(run: Path, at_s: float) -> None:
    recording = load_recording(run)
    at_ns = round(at_s * _S)
    full = [e for e in recording.events if e.t_ns < at_ns]
    with LogReader(run) as log:
        thinned = _history(log, at_ns)
    poses = sum(isinstance(e, Pose) for e in full)
    if at_ns > 2 * history.WINDOW_NS:  # long enough for poses to be left out
        assert len(thinned) < len(full) - poses // 2
    assert [e for e in full if not isinstance(e, Pose)] == [
        e for e in thinned if not isinstance(e, Pose)
    ]
    assert _state(recording.config, thinned) == _state(recording.config, full)


@pytest.mark.parametrize("window_ns", [1, 20_000_000])
def test_a_window_without_every_carriers_pose_reads_the_whole_history(
    run: Path, window_ns: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Less than a period holds no pose of some carrier: then nothing is left out."""
    monkeypatch.setattr(history, "WINDOW_NS", window_ns)
    at_ns = 90 * _S + 30_000_000
    recording = load_recording(run)
    with LogReader(run) as log:
        thinned = _history(log, at_ns)
    assert thinned == [e for e in recording.events if e.t_ns < at_ns]


def test_the_state_compared_holds_the_carriers_positions(run: Path) -> None:
    """Leaving out a carrier's last pose as well changes the state: the check above can fail."""
    at_ns = 100 * _S
    with LogReader(run) as log:
        thinned = _history(log, at_ns)
    last: dict[str, int] = {}  # each carrier's last pose
    before: dict[str, Pose] = {}  # and the one before it
    for i, e in enumerate(thinned):
        if isinstance(e, Pose):
            if e.carrier in last:
                previous = thinned[last[e.carrier]]
                assert isinstance(previous, Pose)
                before[e.carrier] = previous
            last[e.carrier] = i
    moved = [
        i
        for c, i in last.items()
        if (before[c].x, before[c].y) != (thinned[i].x, thinned[i].y)  # type: ignore[attr-defined]
    ]
    if not moved:
        pytest.skip("no carrier moved in the last period before the time chosen")
    dropped = moved[0]
    config = load_recording(run, until_ns=1).config
    assert _state(config, thinned[:dropped] + thinned[dropped + 1 :]) != _state(config, thinned)


def test_a_system_whose_pose_appliers_keep_history_folds_every_pose(run: Path) -> None:
    """The simulator and the operator keep what poses did before: none may be left out."""
    at_ns = 100 * _S
    live = assemble(load_recording(run, until_ns=1).config)
    projection = Projection(live.components)
    assert not projection.latest_wins(Pose)
    with LogReader(run) as log:
        assert history_before(log, at_ns, projection) == [
            e for e in load_recording(run).events if e.t_ns < at_ns
        ]

"""Seeking from snapshots gives exactly the state folding from the start gives."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spice.kernel.config import RunConfig
from spice.runtime import snapshots as snap
from spice.runtime.recording import load_recording
from spice.runtime.simulation import simulate
from spice.runtime.state import state_at, system_state

_S = 1_000_000_000


@pytest.fixture(scope="module", params=["stap", "fpsp-dq"])
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("snap") / f"{request.param}.mcap"
    simulate(RunConfig(strategy=request.param, carriers=3, duration_s=120, seed=4), path)
    return path


def part(components: list[object], p: tuple[int, str]) -> tuple[object, str]:
    return components[p[0]], p[1]


def folded(log: Path, at_ns: int) -> dict[str, object]:
    return system_state(load_recording(log, until_ns=at_ns + 1), at_ns)


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(fraction=st.floats(0, 1))
def test_a_seek_from_a_snapshot_is_the_fold_from_the_start(run: Path, fraction: float) -> None:
    with_events = load_recording(run)
    at_ns = round(fraction * with_events.events[-1].t_ns)
    assert state_at(run, at_ns) == folded(run, at_ns)


def test_the_snapshots_are_taken_once_and_kept_small(
    run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SPICE_CACHE_DIR", str(tmp_path))
    end = load_recording(run).events[-1].t_ns
    first = state_at(run, end // 2)
    (entry,) = tmp_path.iterdir()
    # The floor, costmaps and planner graphs are not in the pickles: they come from a build.
    assert entry.stat().st_size < run.stat().st_size

    def no_second_take(recording: object) -> None:
        raise AssertionError("snapshots taken again although cached")

    monkeypatch.setattr(snap.Snapshots, "take", classmethod(no_second_take))
    assert state_at(run, end // 2) == first
    assert state_at(run, end) == folded(run, end)


def test_a_changed_log_or_a_broken_entry_is_not_used(
    run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SPICE_CACHE_DIR", str(tmp_path / "cache"))
    at_ns = 100 * _S
    state_at(run, at_ns)
    (entry,) = (tmp_path / "cache").iterdir()
    entry.write_bytes(b"not a pickle")
    assert state_at(run, at_ns) == folded(run, at_ns)  # taken anew
    other = tmp_path / "other.mcap"
    simulate(RunConfig(carriers=3, duration_s=60, seed=5), other)
    state_at(other, 30 * _S)
    assert len(list((tmp_path / "cache").iterdir())) == 2


def test_an_empty_cache_setting_turns_snapshots_off(
    run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SPICE_CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert snap.cache_dir() is None
    assert state_at(run, 50 * _S) == folded(run, 50 * _S)
    assert not any(tmp_path.iterdir())


def test_a_part_the_fold_changes_is_kept_in_the_snapshots(
    run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Which parts are floor is checked: one that changes while folding is state."""
    monkeypatch.setenv("SPICE_CACHE_DIR", str(tmp_path))
    seen: list[set[tuple[int, str]]] = []
    real = snap.Snapshots._take.__func__  # type: ignore[attr-defined]

    def recording_take(cls, recording, components, static):  # type: ignore[no-untyped-def]
        seen.append(set(static.values()))
        if len(seen) == 1:  # change one static part in place, once, as a fold could
            i, name = min(
                p for p in static.values() if hasattr(getattr(*part(components, p)), "__dict__")
            )
            vars(getattr(components[i], name))["touched"] = True
        return real(cls, recording, components, static)

    monkeypatch.setattr(snap.Snapshots, "_take", classmethod(recording_take))
    snap.Snapshots.take(load_recording(run))
    assert len(seen) == 2 and seen[1] < seen[0]

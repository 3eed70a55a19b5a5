"""A log replays with the profile values it recorded, not with what its profile's name holds
today: a shipped profile may change, and a profile file may be edited or gone."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from spice.errors import ConfigError
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.runtime.recording import load_recording
from spice.runtime.replan import replan
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate

_FAST = 'name = "mine"\n[follower]\nlookahead_m = 0.45\n[spread]\nspeed_sd = 0.05\n'
_SLOW = 'name = "mine"\n[follower]\nlookahead_m = 0.9\n[spread]\nspeed_sd = 0.2\n'


def _run(tmp_path: Path, strategy: str = "fpsp-sq") -> tuple[Path, Path]:
    profile = tmp_path / "mine.toml"
    profile.write_text(_FAST, encoding="utf-8")
    config = RunConfig(strategy=strategy, carriers=3, duration_s=60.0, seed=5, profile=str(profile))
    log = tmp_path / "run.mcap"
    simulate(config, log)
    return log, profile


def test_a_log_replays_as_made_after_its_profile_file_changed_or_went(tmp_path: Path) -> None:
    log, profile = _run(tmp_path)
    made = replay(log)
    profile.write_text(_SLOW, encoding="utf-8")  # the same name, other values
    assert replay(log).digest == made.digest
    profile.unlink()
    assert replay(log).digest == made.digest
    # Without the recorded values the edited file would have been used: other decisions.
    profile.write_text(_SLOW, encoding="utf-8")
    unpinned = RunConfig.from_json(load_recording(log).header.config)
    assert unpinned.profile_values == "" and unpinned.run_profile().follower.lookahead_m == 0.9
    assert load_recording(log).config.run_profile().follower.lookahead_m == 0.45


def test_a_counterfactual_keeps_its_parents_recorded_profile(tmp_path: Path) -> None:
    log, profile = _run(tmp_path)
    profile.write_text(_SLOW, encoding="utf-8")
    out = tmp_path / "child.mcap"
    replan(load_recording(log), out, swap={"priority": "shortest-remaining"})
    with LogReader(out) as child, LogReader(log) as parent:
        assert child.run_metadata().profile_params == parent.run_metadata().profile_params
    assert json.loads(load_recording(out).config.profile_values)["follower"]["lookahead_m"] == 0.45
    replay(out)  # the child replays, with its values, through its fork


def test_a_new_runs_config_is_unchanged_and_bad_values_are_one_line() -> None:
    assert "profile_values" not in RunConfig().canonical()
    assert "profile_values" in RunConfig(profile_values='{"name": "x"}').canonical()
    with pytest.raises(ConfigError, match="profile_values: not JSON"):
        RunConfig(profile_values="{").run_profile()
    with pytest.raises(ConfigError, match=r"localisation\.jump_m"):
        RunConfig(profile_values='{"name": "x", "localisation": {"jump_m": -1}}').run_profile()

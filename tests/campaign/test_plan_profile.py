"""Campaigns name a profile, or vary it as a factor; runs differing only in it share seeds."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.campaign import load_plan
from spice.errors import ConfigError


def _plan(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "c.toml"
    path.write_text('name = "c"\nrepetitions = 2\nduration_s = 60\n' + text, encoding="utf-8")
    return path


def test_a_campaign_runs_its_profile(tmp_path: Path) -> None:
    plan = load_plan(_plan(tmp_path, 'profile = "lab"\n[factors]\ncarriers = [3]\n'))
    assert {run.config.profile for run in plan.runs} == {"lab"}
    default = load_plan(_plan(tmp_path, "[factors]\ncarriers = [3]\n"))
    assert {run.config.profile for run in default.runs} == {"ideal"}


def test_runs_that_differ_only_in_profile_share_their_seeds(tmp_path: Path) -> None:
    plan = load_plan(_plan(tmp_path, '[factors]\nprofile = ["ideal", "lab"]\ncarriers = [3, 4]\n'))
    seeds: dict[tuple[object, ...], set[str]] = {}
    for run in plan.runs:
        key = (run.config.carriers, run.repetition, run.config.seed)
        seeds.setdefault(key, set()).add(run.config.profile)
    assert all(profiles == {"ideal", "lab"} for profiles in seeds.values())
    assert len({run.file_name for run in plan.runs}) == len(plan.runs) == 8


def test_an_unknown_profile_names_the_file_and_the_key(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"c\.toml: profile: no shipped profile is named"):
        load_plan(_plan(tmp_path, 'profile = "lax"\n'))
    with pytest.raises(ConfigError, match=r"c\.toml: factors\.profile: no shipped profile"):
        load_plan(_plan(tmp_path, '[factors]\nprofile = ["lab", "lax"]\n'))

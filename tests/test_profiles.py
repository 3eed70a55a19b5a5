"""Run profiles: the files, their validation, and whole runs of the lab profile."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.checks import check_log
from spice.errors import ConfigError
from spice.kernel.config import RunConfig
from spice.kernel.strategies import strategy_names
from spice.log import LogReader
from spice.profiles import BOUNDS, Profile, load_profile, profile_of, shipped_profiles
from spice.runtime.recording import load_recording
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate


def test_the_shipped_profiles_are_ideal_and_lab_and_ideal_is_every_default() -> None:
    assert set(shipped_profiles()) >= {"ideal", "lab"}
    assert load_profile("ideal") == Profile()
    lab = load_profile("lab")
    assert lab.name == "lab" and lab != Profile(name="lab")
    assert lab.localisation.drifts and lab.defects.fourth_variant_three_steps


def test_without_a_section_it_is_back_at_ideal_values() -> None:
    lab = load_profile("lab")
    assert lab.without("body").body == Profile().body
    assert lab.without("body").follower == lab.follower
    with pytest.raises(ConfigError, match="no profile section 'bodies'"):
        lab.without("bodies")


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('name = "x"\n[localisation]\ndrift_m = -0.1\n', "localisation.drift_m"),
        ('name = "x"\n[body]\nradius_m = "big"\n', "body.radius_m"),
        ('name = "x"\n[defects]\nfourth_variant_three_steps = 1\n', "defects.fourth_variant"),
        (
            'name = "x"\n[defects]\nstap_ready_at_queue_point = "yes"\n',
            "defects.stap_ready_at_queue_point: 'yes' is not true or false",
        ),
        ('name = "x"\n[spread]\nspeeds = 0.1\n', "spread.speeds"),
        ('name = "x"\n[weather]\nrain = 1\n', "weather"),
        ('name = ""\n', "name"),
        ('name = "x"\n[follower]\nslow_factor = 0.0\n', "follower.slow_factor"),
    ],
)
def test_a_bad_value_is_one_line_naming_the_file_and_the_field(
    tmp_path: Path, text: str, field: str
) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=rf"mine\.toml: {field}") as caught:
        load_profile(path)
    assert "\n" not in str(caught.value)


def test_an_unknown_profile_name_is_a_usage_error_of_the_run(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "spice", "run", "--profile", "lax", "-o", str(tmp_path / "r.mcap")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "no shipped profile is named 'lax'" in done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "r.mcap").exists()


@pytest.fixture(scope="module", params=strategy_names())
def lab_run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("lab") / f"{request.param}.mcap"
    config = RunConfig(strategy=request.param, carriers=4, duration_s=240.0, seed=5, profile="lab")
    simulate(config, path)
    return path


def test_a_lab_run_replays_in_both_scopes_and_keeps_the_invariants(lab_run: Path) -> None:
    recording = load_recording(lab_run)
    assert recording.config.profile == "lab"
    assert replay(recording, "control").complete
    assert replay(recording).complete
    assert check_log(lab_run) == []


def test_a_run_records_its_profile_and_every_value(lab_run: Path) -> None:
    with LogReader(lab_run) as log:
        meta = log.run_metadata()
    assert meta.profile == "lab" and meta.profile_params == load_profile("lab").canonical()


def test_the_same_config_gives_the_same_lab_run(lab_run: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.mcap"
    simulate(load_recording(lab_run).config, again)
    assert load_recording(again).digest == load_recording(lab_run).digest


@pytest.mark.parametrize("key", sorted(BOUNDS))
def test_every_numeric_value_is_checked_against_its_bounds(tmp_path: Path, key: str) -> None:
    section, _, name = key.partition(".")
    low, high = BOUNDS[key]
    path = tmp_path / "mine.toml"
    for bad in (low - 1.0, high + 1.0, float("nan")):
        path.write_text(f'name = "x"\n[{section}]\n{name} = {bad!r}\n')
        with pytest.raises(ConfigError, match=rf"mine\.toml: {key}: .* is outside") as caught:
            load_profile(path)
        assert "\n" not in str(caught.value)
    path.write_text(f'name = "x"\n[{section}]\n{name} = {low!r}\n')
    assert load_profile(path).value(key) == low


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_a_profile_written_as_toml_reads_back_equal(data: st.DataObject) -> None:
    values = {
        key: data.draw(st.floats(low, high, allow_nan=False), label=key)
        for key, (low, high) in sorted(BOUNDS.items())
    }
    profile = load_profile("lab").with_values(values, name="drawn")
    assert profile_of(tomllib.loads(profile.to_toml())) == profile


def scenario_naming(tmp_path: Path, profile: str) -> Path:
    """The lab scenario, copied, with `profile = ...` at its top."""
    from spice.scenario import load_scenario

    lab = load_scenario("lab")
    text = lab.source.read_text(encoding="utf-8")
    text = text.replace('floor = "../maps/a4_lab.yaml"', f'floor = "{lab.floor}"')
    path = tmp_path / "mine.toml"
    path.write_text(text.replace('name = "lab"', f'name = "mine"\nprofile = "{profile}"'))
    return path


def test_a_scenario_may_name_the_profile_of_runs_that_name_none(tmp_path: Path) -> None:
    from spice.campaign.plan import Campaign, plan_runs
    from spice.cli import main

    scenario = scenario_naming(tmp_path, "lab")
    log = tmp_path / "run.mcap"
    args = ["run", "--scenario", str(scenario), "--carriers", "2", "--duration", "5"]
    assert main([*args, "-o", str(log)]) == 0
    with LogReader(log) as reader:
        assert reader.run_metadata().profile == "lab"
    assert main([*args, "--profile", "ideal", "-o", str(tmp_path / "ideal.mcap")]) == 0
    with LogReader(tmp_path / "ideal.mcap") as reader:
        assert reader.run_metadata().profile == "ideal"  # the run's choice wins
    own = Campaign(name="c", scenario=str(scenario), factors=(("strategy", ("stap",)),))
    assert [r.config.profile for r in plan_runs(own)] == ["lab"]
    named = Campaign(name="c", scenario=str(scenario), profile="ideal")
    assert [r.config.profile for r in plan_runs(named)] == ["ideal"]
    assert [r.config.profile for r in plan_runs(Campaign(name="c"))] == ["ideal"]


def test_a_scenario_naming_an_unknown_profile_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"^mine\.toml: profile: no shipped profile is named"):
        from spice.scenario import load_scenario

        load_scenario(str(scenario_naming(tmp_path, "labb")))

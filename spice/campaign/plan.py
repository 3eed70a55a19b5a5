"""A campaign file and its expansion into runs.

A campaign TOML names the scenario, the profile (`spice.profiles`: the
scenario's own unless it says, else `ideal`), the run duration, the
repetitions, a base seed and, under `[factors]`, a list of levels per
`RunConfig` field:

    name = "paper"
    scenario = "lab"
    profile = "lab"
    duration_s = 600
    repetitions = 10
    base_seed = 1

    [factors]
    strategy = ["fpsp-sq", "fpsp-dq", "stap"]
    carriers = [3, 4, 5]

The design is the full factorial of the factors times the repetitions. Each
run's seed is a hash of the base seed, the run's own factor levels and its
repetition index, and of nothing else, so adding a level (or reordering the
levels) never changes the seed, and hence the log, of a run already made. The
profile is left out of the seed: runs that differ only in their profile share
their seeds (common random numbers), so an ablation compares like with like.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from spice.errors import ConfigError, SpiceError, UsageError
from spice.kernel.config import RunConfig
from spice.kernel.strategies import registered

__all__ = [
    "FACTORS",
    "SHIPPED",
    "Campaign",
    "Plan",
    "PlannedRun",
    "campaign_file",
    "load_plan",
    "plan_runs",
    "run_seed",
    "shipped_campaigns",
]

Level = str | int | float

#: The RunConfig fields a campaign may vary, with the type of their levels. The seed is
#: not one of them: it is derived per run.
FACTORS: dict[str, type] = {
    "scenario": str,
    "strategy": str,
    "queues": str,
    "allocator": str,
    "priority": str,
    "carriers": int,
    "duration_s": float,
    "period_ms": int,
    "profile": str,
}
#: Factors left out of a run's seed: runs that differ only in these share their seeds
#: (common random numbers), so their difference is the factor's, not the noise's.
_NOT_IN_SEED = frozenset({"profile"})

#: How each factor appears in a file name: a prefix for numbers, none for names that
#: already say what they are (`stap`, `nearest`).
_PREFIX = {"carriers": "c", "duration_s": "d", "period_ms": "p", "queues": "q-"}
_TOP = ("name", "scenario", "profile", "duration_s", "repetitions", "base_seed", "factors")


@dataclass(frozen=True)
class Campaign:
    """A campaign file as read: the fixed settings and the levels of each factor."""

    name: str
    scenario: str = "lab"
    profile: str | None = None
    """The runs' profile; None: each scenario's own (`Scenario.profile`), else `ideal`."""
    duration_s: float = 600.0
    repetitions: int = 1
    base_seed: int = 1
    factors: tuple[tuple[str, tuple[Level, ...]], ...] = ()
    """(factor, levels) in the order of the file."""


@dataclass(frozen=True)
class PlannedRun:
    """One run of a campaign: what to simulate and the log's file name (no folder)."""

    config: RunConfig
    file_name: str
    levels: tuple[tuple[str, Level], ...] = ()
    repetition: int = 1


@dataclass(frozen=True)
class Plan:
    """A campaign and its runs, in a stable order (factors as in the file, repetitions last)."""

    campaign: Campaign
    runs: tuple[PlannedRun, ...]


def run_seed(base_seed: int, levels: dict[str, Level], repetition: int) -> int:
    """The seed of one run: first 8 bytes of SHA-256 of canonical JSON, modulo 2**31."""
    text = json.dumps(
        {"base_seed": base_seed, "levels": levels, "rep": repetition},
        sort_keys=True,
        separators=(",", ":"),
    )
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") % 2**31


def load_plan(
    path: str | Path, *, repetitions: int | None = None, duration_s: float | None = None
) -> Plan:
    """Read a campaign file and expand it; `repetitions` and `duration_s` override the file's."""
    campaign = load_campaign(path)
    if repetitions is not None:
        if repetitions < 1:
            raise UsageError(f"--reps {repetitions}: expected at least 1 repetition")
        campaign = dataclasses.replace(campaign, repetitions=repetitions)
    if duration_s is not None:
        if any(name == "duration_s" for name, _ in campaign.factors):
            raise UsageError(f"--duration: {path} has duration_s as a factor; edit the file")
        if not duration_s > 0:
            raise UsageError(f"--duration {duration_s}: expected a positive number of seconds")
        campaign = dataclasses.replace(campaign, duration_s=float(duration_s))
    return Plan(campaign, plan_runs(campaign, source=str(campaign_file(path))))


#: The campaigns that ship with SPICE (`spice campaign paper`), by name.
SHIPPED = Path(__file__).resolve().parent.parent / "data" / "pipelines"


def campaign_file(path: str | Path) -> Path:
    """`path`, or the shipped campaign of that name (`paper`, `demo`) when no such file
    exists: after `pip install` the repository's `pipelines/` folder is not there."""
    given = Path(path)
    if not given.exists() and given.name == str(path) and given.suffix == "":
        shipped = SHIPPED / f"{given.name}.toml"
        if shipped.is_file():
            return shipped
    return given


def shipped_campaigns() -> list[str]:
    """The names of the campaigns that ship with SPICE."""
    return sorted(p.stem for p in SHIPPED.glob("*.toml"))


def load_campaign(path: str | Path) -> Campaign:
    """Parse and check a campaign TOML file, or a shipped one by name (`campaign_file`);
    ConfigError naming the file and key if invalid."""
    path = campaign_file(path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        names = ", ".join(shipped_campaigns())
        raise ConfigError(f"{path}: no such campaign file (or a shipped one: {names})") from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot read: {err.strerror}") from err
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{path}: not valid TOML: {err}") from err
    if not data:
        raise ConfigError(f"{path}: an empty campaign file; expected at least [factors] or a name")
    for key in data:
        if key not in _TOP:
            raise ConfigError(f"{path}: unknown key {key!r}; expected one of {', '.join(_TOP)}")
    name = _get(path, data, "name", str, Path(path).stem)
    scenario = _get(path, data, "scenario", str, "lab")
    profile = _get(path, data, "profile", str, None) if "profile" in data else None
    duration = float(_get(path, data, "duration_s", float, 600.0))
    repetitions = _get(path, data, "repetitions", int, 1)
    base_seed = _get(path, data, "base_seed", int, 1)
    if not duration > 0:
        raise ConfigError(f"{path}: duration_s {duration}: expected a positive number of seconds")
    if repetitions < 1:
        raise ConfigError(f"{path}: repetitions {repetitions}: expected at least 1")
    if base_seed < 0:
        raise ConfigError(f"{path}: base_seed {base_seed}: expected 0 or more")
    table = data.get("factors", {})
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: factors: expected a table of level lists")
    factors = tuple((key, _levels(path, key, value)) for key, value in table.items())
    try:
        if profile is not None:
            RunConfig(profile=profile).check()
    except SpiceError as err:
        raise ConfigError(f"{path}: profile: {err}") from None
    return Campaign(name, scenario, profile, duration, repetitions, base_seed, factors)


def plan_runs(campaign: Campaign, *, source: str = "campaign") -> tuple[PlannedRun, ...]:
    """The full factorial design times the repetitions, each run checked and named."""
    names = [name for name, _ in campaign.factors]
    varied = [name for name, levels in campaign.factors if len(levels) > 1]
    width = max(2, len(str(campaign.repetitions)))
    fixed: dict[str, Any] = {"scenario": campaign.scenario, "duration_s": campaign.duration_s}
    if campaign.profile is not None:
        fixed["profile"] = campaign.profile
    runs: list[PlannedRun] = []
    seen: dict[str, dict[str, Level]] = {}
    profiles: dict[str, str] = {}
    for combo in itertools.product(*(levels for _, levels in campaign.factors)):
        levels = dict(zip(names, combo, strict=True))
        settings = {**fixed, **levels}
        if "profile" not in settings:  # the scenario's own, else ideal
            scenario = str(settings["scenario"])
            if scenario not in profiles:  # a scenario file is read once per plan
                profiles[scenario] = _scenario_profile(scenario)
            settings["profile"] = profiles[scenario]
        try:  # levels valid alone may not be together (queue points follow the strategy)
            RunConfig(**settings).check()
        except SpiceError as err:
            raise ConfigError(f"{source}: factors {levels}: {err}") from None
        for rep in range(1, campaign.repetitions + 1):
            seeded = {k: v for k, v in levels.items() if k not in _NOT_IN_SEED}
            seed = run_seed(campaign.base_seed, seeded, rep)
            # A new config rather than `replace`: fields derived in `__post_init__` (the
            # strategy's queue points) must follow the levels, not a base config's.
            config = RunConfig(**{**settings, "seed": seed})
            parts = [_label(name, levels[name]) for name in varied]
            file_name = "-".join([*parts, f"r{rep:0{width}d}"]) + ".mcap"
            if file_name in seen and seen[file_name] != levels:
                raise ConfigError(
                    f"{source}: levels {seen[file_name]} and {levels} both give the file "
                    f"name {file_name}; make the levels differ in letters or digits"
                )
            seen[file_name] = levels
            runs.append(PlannedRun(config, file_name, tuple(levels.items()), rep))
    return tuple(runs)


def _scenario_profile(scenario: str) -> str:
    """The profile a scenario names for its runs, or `ideal`."""
    from spice.scenario import load_scenario

    try:
        return load_scenario(scenario).profile or "ideal"
    except SpiceError:
        # Its runs fail, each naming the scenario's fault (as every other fault of a run).
        return "ideal"


def _get(path: str | Path, data: dict[str, Any], key: str, kind: type, default: Any) -> Any:
    """`data[key]` if of type `kind` (an int passes for a float, a bool for nothing)."""
    value = data.get(key, default)
    if not _is(value, kind):
        raise ConfigError(f"{path}: {key} = {value!r}: expected {_KIND[kind]}")
    return value


_KIND = {str: "a string", int: "an integer", float: "a number"}


def _is(value: object, kind: type) -> bool:
    # TOML's `600` is an int; a float field accepts it. bool is an int subclass: reject it.
    if isinstance(value, bool):
        return False
    if kind is float:
        return isinstance(value, int | float)
    return isinstance(value, kind)


def _levels(path: str | Path, key: str, value: object) -> tuple[Level, ...]:
    """The checked levels of one factor."""
    if key not in FACTORS:
        hint = "the seed is derived per run" if key == "seed" else f"one of {', '.join(FACTORS)}"
        raise ConfigError(f"{path}: factors.{key}: unknown factor; expected {hint}")
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{path}: factors.{key}: expected a non-empty list of levels")
    kind = FACTORS[key]
    levels: list[Level] = []
    for level in value:
        if not _is(level, kind):
            raise ConfigError(f"{path}: factors.{key}: level {level!r}: expected {_KIND[kind]}")
        level = float(level) if kind is float else level
        one: dict[str, Any] = {key: level}
        if key == "queues":  # with a strategy that has them; pairs are checked in `plan_runs`
            having = [s.name for s in registered() if s.queues == level]
            if having:
                one["strategy"] = having[0]
        try:
            RunConfig(**one).check()
        except SpiceError as err:
            raise ConfigError(f"{path}: factors.{key}: {err}") from None
        if level in levels:
            raise ConfigError(f"{path}: factors.{key}: level {level!r} is given twice")
        levels.append(level)
    return tuple(levels)


def _label(name: str, level: Level) -> str:
    """A file-name-safe label for one level: `c5`, `stap`, `d20`."""
    text = f"{level:g}" if isinstance(level, float) else str(level)
    if name == "scenario":
        text = Path(text).stem  # a scenario file: its name without folder and suffix
    return _PREFIX.get(name, "") + re.sub(r"[^A-Za-z0-9.-]+", "_", text).strip("_")

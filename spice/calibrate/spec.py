"""A calibration file: which profile values to fit, to what, over which campaign.

    name = "calibrate-paper"
    profile = "lab"                  # the start: its values are the first candidate

    [campaign]                       # every candidate runs this design, with the same seeds
    scenario = "lab"
    duration_s = 300
    repetitions = 3
    base_seed = 101
    [campaign.factors]
    strategy = ["fpsp-sq", "fpsp-dq", "stap"]
    carriers = [3, 4, 5]

    [target]
    reference = "paper"              # or: runs = "runs/imported" (imported real runs)
    metrics = ["tasks_completed", "mean_task_time_s"]
    errors = ["stuck in workstation", "small collision"]

    [[parameter]]
    key = "localisation.jumps_per_min"
    low = 0.0
    high = 2.0

    [optimiser]
    seed = 1
    popsize = 3                      # scipy's: a population of popsize x parameters
    maxiter = 2                      # generations after the first

    [validation]                     # the start and the best again, on other seeds
    base_seed = 7
    repetitions = 5

The best of many noisy candidates is partly the luckiest: its loss on the
seeds it was chosen on flatters it. So the start and the best are run once
more on a campaign of other seeds (`[validation]`; by default the campaign's
design with base seed + 1000), and that is the comparison to trust.

Cycle time, workstation occupancy and enqueued time may not be targets: they
are what tells whether the fit generalises (the reference's `held_out`).
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from spice.analysis.taxonomy import CATEGORIES
from spice.campaign.plan import Campaign, Plan, plan_runs
from spice.errors import ConfigError, SpiceError
from spice.profiles import BOUNDS, Profile, load_profile

__all__ = ["HELD_OUT", "Calibration", "Parameter", "load_calibration"]

#: Metrics a calibration may not be fitted to (the check that the fit generalises).
HELD_OUT = ("mean_cycle_time_s", "mean_occupancy_pct", "mean_enqueued_time_s")
#: Metrics a calibration may fit (the report's section 5.2.1 findings besides the held out).
FITTABLE = ("tasks_completed", "mean_task_time_s")
_TOP = ("name", "profile", "campaign", "target", "parameter", "optimiser", "validation")
_CAMPAIGN = ("scenario", "duration_s", "repetitions", "base_seed", "factors")
_TARGET = ("reference", "runs", "metrics", "errors", "weights")
_OPTIMISER = ("seed", "popsize", "maxiter")


@dataclass(frozen=True)
class Parameter:
    """One profile value to fit, within [low, high]."""

    key: str
    low: float
    high: float


@dataclass(frozen=True)
class Calibration:
    """A calibration file as read and checked."""

    name: str
    file: str
    profile: Profile
    """The starting profile: its values of the parameters are the first candidate."""
    campaign: Campaign
    parameters: tuple[Parameter, ...]
    reference: str | None
    """A reference's name or path (`paper`), or None when `runs` is the target."""
    runs: Path | None
    """A folder of imported real runs (its runs.duckdb), or None."""
    metrics: tuple[str, ...]
    errors: tuple[str, ...]
    weights: dict[str, float]
    """Weight of the error-count terms (`errors`) and of the metric terms (`metrics`)."""
    seed: int = 1
    popsize: int = 3
    maxiter: int = 2
    validation: Campaign | None = None
    """The campaign the start and the best run again on (other seeds); None: the
    campaign's design with its base seed + 1000."""

    @property
    def validation_campaign(self) -> Campaign:
        """The validation campaign (`validation`, or its default)."""
        if self.validation is not None:
            return self.validation
        return dataclasses.replace(self.campaign, base_seed=self.campaign.base_seed + 1000)

    @property
    def plan(self) -> Plan:
        """The campaign every candidate runs (before its profile is set)."""
        return Plan(self.campaign, plan_runs(self.campaign, source=self.file))

    @property
    def start(self) -> list[float]:
        """The starting profile's values of the parameters, clipped into their bounds."""
        return [min(max(float(self.profile.value(p.key)), p.low), p.high) for p in self.parameters]

    @property
    def evaluations(self) -> int:
        """How many candidates the optimiser evaluates at most."""
        # scipy keeps a population of at least 5.
        return max(5, self.popsize * len(self.parameters)) * (self.maxiter + 1)


def load_calibration(path: str | Path) -> Calibration:
    """Read and check a calibration TOML; ConfigError naming the file and the field."""
    where = str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{where}: no such calibration file") from None
    except OSError as err:
        raise ConfigError(f"{where}: cannot read: {err.strerror}") from err
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"{where}: not valid TOML: {err}") from err
    _known(where, "", data, _TOP)
    name = _typed(where, "name", data.get("name", Path(path).stem), str)
    profile_name = _typed(where, "profile", data.get("profile", "lab"), str)
    profile_path = Path(path).parent / profile_name
    try:
        profile = load_profile(profile_path if profile_name.endswith(".toml") else profile_name)
    except SpiceError as err:
        raise ConfigError(f"{where}: profile: {err}") from None
    campaign = _campaign(where, name, _table(where, "campaign", data))
    parameters = _parameters(where, data.get("parameter"))
    target = _table(where, "target", data)
    _known(where, "target.", target, _TARGET)
    reference, runs = _target_source(where, Path(path).parent, target)
    metrics = tuple(_strings(where, "target.metrics", target.get("metrics", list(FITTABLE))))
    for metric in metrics:
        if metric in HELD_OUT:
            raise ConfigError(
                f"{where}: target.metrics: {metric!r} is held out (cycle time, occupancy and "
                "enqueued time check that the fit generalises); fit to "
                f"{' or '.join(FITTABLE)}"
            )
        if metric not in FITTABLE:
            raise ConfigError(
                f"{where}: target.metrics: {metric!r}: expected one of {', '.join(FITTABLE)}"
            )
    errors = tuple(_strings(where, "target.errors", target.get("errors", list(CATEGORIES))))
    for category in errors:
        if category not in CATEGORIES:
            raise ConfigError(
                f"{where}: target.errors: {category!r}: expected one of {', '.join(CATEGORIES)}"
            )
    weights = _weights(where, target.get("weights", {}))
    if not metrics and not errors:
        raise ConfigError(f"{where}: target: names no metrics and no errors to fit")
    optimiser = data.get("optimiser", {})
    if not isinstance(optimiser, dict):
        raise ConfigError(f"{where}: optimiser: expected a table")
    _known(where, "optimiser.", optimiser, _OPTIMISER)
    seed = _int(where, "optimiser.seed", optimiser.get("seed", 1), 0)
    popsize = _int(where, "optimiser.popsize", optimiser.get("popsize", 3), 1)
    maxiter = _int(where, "optimiser.maxiter", optimiser.get("maxiter", 2), 0)
    validation = _validation(where, campaign, data.get("validation"))
    return Calibration(
        name, where, profile, campaign, parameters, reference, runs, metrics, errors,
        weights, seed, popsize, maxiter, validation,
    )  # fmt: skip


def _validation(where: str, campaign: Campaign, table: Any) -> Campaign | None:
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: validation: expected a table (base_seed, repetitions)")
    _known(where, "validation.", table, ("base_seed", "repetitions"))
    seed = _int(where, "validation.base_seed", table.get("base_seed", 0), 0)
    if seed == campaign.base_seed:
        raise ConfigError(
            f"{where}: validation.base_seed: {seed} is the campaign's; expected other seeds"
        )
    repetitions = _int(
        where, "validation.repetitions", table.get("repetitions", campaign.repetitions), 2
    )
    return dataclasses.replace(campaign, base_seed=seed, repetitions=repetitions)


def _known(where: str, prefix: str, table: dict[str, Any], keys: tuple[str, ...]) -> None:
    for key in table:
        if key not in keys:
            raise ConfigError(
                f"{where}: {prefix}{key}: unknown key; expected one of {', '.join(keys)}"
            )


def _table(where: str, key: str, data: dict[str, Any]) -> dict[str, Any]:
    table = data.get(key)
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: [{key}]: expected a table")
    return table


def _typed(where: str, key: str, value: Any, kind: type) -> Any:
    if not isinstance(value, kind) or isinstance(value, bool) or (kind is str and not value):
        expected = "a non-empty string" if kind is str else kind.__name__
        raise ConfigError(f"{where}: {key}: {value!r}: expected {expected}")
    return value


def _int(where: str, key: str, value: Any, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ConfigError(f"{where}: {key}: {value!r}: expected an integer of at least {least}")
    return value


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: {key}: {value!r}: expected a number")
    return float(value)


def _strings(where: str, key: str, value: Any) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{where}: {key}: {value!r}: expected a list of strings")
    if len(set(value)) != len(value):
        raise ConfigError(f"{where}: {key}: names a value twice")
    return list(value)


def _campaign(where: str, name: str, table: dict[str, Any]) -> Campaign:
    _known(where, "campaign.", table, _CAMPAIGN)
    from spice.campaign.plan import _levels  # the campaign file's own checks of levels

    factors = table.get("factors", {})
    if not isinstance(factors, dict):
        raise ConfigError(f"{where}: campaign.factors: expected a table of level lists")
    duration = _number(where, "campaign.duration_s", table.get("duration_s", 600.0))
    if not duration > 0:
        raise ConfigError(f"{where}: campaign.duration_s: {duration}: expected a positive number")
    if "profile" in factors:
        raise ConfigError(f"{where}: campaign.factors.profile: the candidates are the profiles")
    campaign = Campaign(
        name=name,
        scenario=_typed(where, "campaign.scenario", table.get("scenario", "lab"), str),
        duration_s=duration,
        repetitions=_int(where, "campaign.repetitions", table.get("repetitions", 3), 2),
        base_seed=_int(where, "campaign.base_seed", table.get("base_seed", 1), 0),
        factors=tuple((k, _levels(where, k, v)) for k, v in factors.items()),
    )
    named = {k for k, _ in campaign.factors}
    if not {"strategy", "carriers"} <= named:
        raise ConfigError(
            f"{where}: campaign.factors: expected strategy and carriers (the targets' groups)"
        )
    if named - {"strategy", "carriers"}:
        other = sorted(named - {"strategy", "carriers"})[0]
        raise ConfigError(
            f"{where}: campaign.factors.{other}: the targets' groups are strategy x carriers; "
            "set other settings as constants"
        )
    try:
        plan_runs(campaign, source=where)
    except SpiceError as err:
        raise ConfigError(str(err)) from None
    return campaign


def _parameters(where: str, value: Any) -> tuple[Parameter, ...]:
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{where}: [[parameter]]: expected at least one parameter to fit")
    out: list[Parameter] = []
    for i, item in enumerate(value, 1):
        at = f"parameter {i}"
        if not isinstance(item, dict):
            raise ConfigError(f"{where}: {at}: expected a table with key, low and high")
        _known(where, f"{at}: ", item, ("key", "low", "high"))
        key = _typed(where, f"{at}: key", item.get("key"), str)
        if key not in BOUNDS:
            raise ConfigError(
                f"{where}: {at}: key {key!r}: expected a numeric profile value "
                f"({', '.join(BOUNDS)})"
            )
        if any(p.key == key for p in out):
            raise ConfigError(f"{where}: {at}: key {key!r} is fitted twice")
        low = _number(where, f"{at}: low", item.get("low"))
        high = _number(where, f"{at}: high", item.get("high"))
        least, most = BOUNDS[key]
        if not least <= low < high <= most:
            raise ConfigError(
                f"{where}: {at}: {key} in [{low:g}, {high:g}]: expected low < high within "
                f"{least:g} .. {most:g}"
            )
        out.append(Parameter(key, low, high))
    return tuple(out)


def _target_source(
    where: str, base: Path, target: dict[str, Any]
) -> tuple[str | None, Path | None]:
    has_ref, has_runs = "reference" in target, "runs" in target
    if has_ref == has_runs:
        raise ConfigError(
            f"{where}: target: expected either reference (a reference's name or file: "
            "'paper') or runs (a folder of imported real runs), not both or neither"
        )
    if has_ref:
        from spice.report.reference import load_reference

        reference = _typed(where, "target.reference", target["reference"], str)
        try:
            load_reference(str(base / reference) if reference.endswith(".toml") else reference)
        except SpiceError as err:
            raise ConfigError(f"{where}: target.reference: {err}") from None
        return (str(base / reference) if reference.endswith(".toml") else reference), None
    runs = base / _typed(where, "target.runs", target["runs"], str)
    if not runs.is_dir():
        raise ConfigError(f"{where}: target.runs: {runs} is not a folder of imported runs")
    return None, runs


def _weights(where: str, value: Any) -> dict[str, float]:
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: target.weights: expected a table (errors, metrics)")
    _known(where, "target.weights.", value, ("errors", "metrics"))
    weights = {"errors": 1.0, "metrics": 1.0}
    for key, w in value.items():
        weights[key] = _number(where, f"target.weights.{key}", w)
        if weights[key] < 0:
            raise ConfigError(f"{where}: target.weights.{key}: {w!r}: expected 0 or more")
    return weights

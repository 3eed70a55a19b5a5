"""Run profiles: how close to the real lab a simulated run behaves (`ideal` or `lab`).

The simulator alone is an idealised lab: perfect robots that differ in nothing,
a localisation that errs by a few centimetres of white noise, an operator who
rescues a stuck robot the instant the 20 s are up. The 2023 lab was not like
that, and its numbers (report chapter 5) show it. A profile names every
mechanism that made the real lab behave as it did, each a parameter that
cites the report section motivating it; `ideal` has them all off (the
simulator's behaviour before profiles existed), `lab` on. A profile is a TOML
file: shipped ones by name (`spice/data/profiles/`), or a path::

    name = "lab"

    [localisation]        # report 5.2.2, item 2: AMCL's estimate drifts and jumps
    noise_m = 0.02
    ...

Every section and key is optional: a missing one keeps the `ideal` value. A
bad value is one ConfigError line naming the file and the field. The run's
metadata records the profile's name and every value (`Profile.canonical`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spice.errors import ConfigError

__all__ = [
    "BOUNDS",
    "Body",
    "Defects",
    "Follower",
    "Localisation",
    "OperatorModel",
    "Profile",
    "Spread",
    "load_profile",
    "shipped_profiles",
]

_DATA = Path(__file__).parent / "data" / "profiles"


@dataclass(frozen=True, slots=True)
class Localisation:
    """What the robots' localisation tells their controllers and the planners (report 5.2.2).

    The controllers and planners see the true pose plus an error: white
    noise per control period (`noise_m`, `noise_rad`: AMCL's jitter, the
    simulator's only error before profiles), a drift that wanders slowly
    (`drift_m` standard deviation per axis, correlated over about `drift_s`
    seconds: AMCL's estimate lagging and leaning on the map) and now and
    then a jump (`jumps_per_min` per robot, `jump_m` far, lasting `jump_s`
    before AMCL pulls back). Item 2 of 5.2.2 names the jumps as what moved
    robots' perceived position into a workstation's lethal cost. Physics
    always uses the true pose.
    """

    noise_m: float = 0.02
    noise_rad: float = 0.01
    drift_m: float = 0.0
    drift_s: float = 10.0
    jumps_per_min: float = 0.0
    jump_m: float = 0.0
    jump_s: float = 2.0

    @property
    def drifts(self) -> bool:
        """Whether the estimate has more than white noise."""
        return self.drift_m > 0 or (self.jumps_per_min > 0 and self.jump_m > 0)


@dataclass(frozen=True, slots=True)
class Follower:
    """FPSP's path follower as Nav2's DWB behaved (report 5.3).

    `lookahead_m` is how far along the path the follower steers (more cuts
    corners more: "a controller that prioritizes a smooth curve ... cutting
    corners ... into the lethal area"); within `slow_within_m` of a
    workstation's gantry it slows to `slow_factor` of its speed, as DWB's
    critics slow a robot near high cost.
    """

    lookahead_m: float = 0.3
    slow_within_m: float = 0.0
    slow_factor: float = 1.0


@dataclass(frozen=True, slots=True)
class Body:
    """The robot's footprint for contacts (report 4.4.5: 0.22 m from the wheel axle to the back).

    The pose is the wheel axle's, at the front of the PolyBot (report 4.2:
    two driven wheels in front, a caster at the back). `ideal` makes the
    body a disc of 0.22 m around the axle, which reaches 0.22 m ahead of it
    too; `lab` a disc of `radius_m` whose centre is `offset_m` behind the axle.
    """

    radius_m: float = 0.22
    offset_m: float = 0.0


@dataclass(frozen=True, slots=True)
class OperatorModel:
    """The testers who rescued stuck robots by hand (report 5.2.2).

    A robot with a goal that has not moved 5 cm in `stuck_s` is noticed
    after `notice_s` more, the tester needs `walk_s` to get to it and
    `move_s` to lift it clear: it stands where it is stuck for all of that,
    then it is put down on the nearest free spot. (As before profiles, only
    the strategies whose `Strategy.rescues` says so are rescued: FPSP's.)
    """

    stuck_s: float = 20.0
    notice_s: float = 0.0
    walk_s: float = 0.0
    move_s: float = 0.0


@dataclass(frozen=True, slots=True)
class Defects:
    """The lab's known defects, as switches (report 5.2.2 item 1, 5.3).

    `straight_line_skips_entry_dq`, `_sq`: the chance that an FPSP-DQ (FPSP-SQ)
    carrier called into a workstation omits the entry point and drives the
    straight line from where it is (the 'straight-line planner' error). Two
    chances, as the report saw 34 such errors in FPSP-DQ runs and 1 in
    FPSP-SQ runs of the same planner: the mistake (an "implementation mistake
    that is solvable", 5.3) lay on the dynamic queues' way in, which the
    report does not trace further. `fourth_variant_three_steps`:
    the fourth product variant ends after its third step (5.3's allocator
    bug). `stap_layout_turned`: in STAP runs the fuses and drill cells stand
    turned 90 degrees and 0.5 m further along x, as the lab had to move them
    onto STAP's cells (5.3, "Test Error Sources"). `queues_as_lab_code`:
    FPSP-DQ's queue points move as the lab's code moved them (its cost rings,
    maxima and launch-file values, every 1.2 s: `spice.traffic.queues.lab_field`)
    instead of as the report's text describes them (Choset's potentials, summed,
    at 3 Hz). The lab's points jump every 1.2 s by up to 0.6 m, and FPSP-DQ's drive
    from its queue point into the workstation takes longer, as the report
    found its queue points made it (5.3). `stap_ready_at_queue_point`: a STAP
    carrier tells its workstation it is ready only once it stands on its queue
    point, not within 1 m of it as an FPSP one does: the lab's robot code sent
    that 1 m readiness from Nav2's feedback, which STAP's navigator never gave
    (`robot_state.py`, `EnqueuedState.on_nav_feedback`, a stub marked "TODO: NAV"
    from the first STAP navigator of 2023-05-18 to the tests), so a STAP robot
    was called in, and its cycle timed (5.2.1), from its queue point.
    """

    straight_line_skips_entry_dq: float = 0.0
    straight_line_skips_entry_sq: float = 0.0
    fourth_variant_three_steps: bool = False
    stap_layout_turned: bool = False
    queues_as_lab_code: bool = False
    stap_ready_at_queue_point: bool = False


@dataclass(frozen=True, slots=True)
class Spread:
    """How much a lab's runs and robots differ where the simulator's are identical.

    Each robot's top speed is scaled by a factor drawn once per run and robot
    (`speed_sd`, relative), its turning by another (`turn_sd`): worn wheels,
    batteries, motor controllers. Each join waits a further draw of up to
    `start_delay_s` (the testers' hands, the navigation stack's start), and
    every processing lasts its time plus a uniform draw within
    `processing_jitter_s` either way.
    """

    speed_sd: float = 0.0
    turn_sd: float = 0.0
    start_delay_s: float = 0.0
    processing_jitter_s: float = 0.0


@dataclass(frozen=True)
class Profile:
    """A run profile: every mechanism's parameters (the defaults are `ideal`)."""

    name: str = "ideal"
    localisation: Localisation = field(default_factory=Localisation)
    follower: Follower = field(default_factory=Follower)
    body: Body = field(default_factory=Body)
    operator: OperatorModel = field(default_factory=OperatorModel)
    defects: Defects = field(default_factory=Defects)
    spread: Spread = field(default_factory=Spread)

    def canonical(self) -> str:
        """Every value as canonical JSON (sorted keys, compact): what the metadata records."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True, separators=(",", ":"))

    def value(self, key: str) -> float | bool:
        """One value by its dotted key (`localisation.jump_m`); ConfigError if there is none."""
        section, _, name = key.partition(".")
        if section not in _SECTIONS or not hasattr(getattr(self, section), name):
            raise ConfigError(
                f"{key!r} is not a profile value; expected one of {', '.join(_BOUNDS)}"
            )
        value: float | bool = getattr(getattr(self, section), name)
        return value

    def with_values(self, values: dict[str, float], name: str | None = None) -> Profile:
        """This profile with the numeric values `values` (dotted keys) set, each checked
        against its bounds as a file's would be."""
        out = self
        for key, value in values.items():
            self.value(key)  # a known key
            if key not in _BOUNDS:
                raise ConfigError(f"{key}: is not a numeric profile value")
            checked = _number("profile", key, value)
            section, _, field_name = key.partition(".")
            table = dataclasses.replace(getattr(out, section), **{field_name: checked})
            out = dataclasses.replace(out, **{section: table})
        return out if name is None else dataclasses.replace(out, name=name)

    def to_toml(self) -> str:
        """The profile as a TOML file `load_profile` reads back to an equal profile."""
        lines = [f"name = {json.dumps(self.name)}"]
        for section in _SECTIONS:
            lines += ["", f"[{section}]"]
            for f in dataclasses.fields(getattr(self, section)):
                value = getattr(getattr(self, section), f.name)
                text = ("true" if value else "false") if isinstance(value, bool) else repr(value)
                lines.append(f"{f.name} = {text}")
        return "\n".join(lines) + "\n"

    def without(self, section: str) -> Profile:
        """This profile with one section at its `ideal` values (an ablation)."""
        if section not in _SECTIONS:
            known = ", ".join(_SECTIONS)
            raise ConfigError(f"no profile section {section!r}; expected one of {known}")
        ideal = _SECTIONS[section]()
        return dataclasses.replace(self, name=f"{self.name}-{section}", **{section: ideal})


#: The sections, in the order of files and metadata.
_SECTIONS: dict[str, type[Any]] = {
    "localisation": Localisation,
    "follower": Follower,
    "body": Body,
    "operator": OperatorModel,
    "defects": Defects,
    "spread": Spread,
}

#: Bounds of each numeric value (both included), checked on loading.
_BOUNDS: dict[str, tuple[float, float]] = {
    "localisation.noise_m": (0.0, 0.5),
    "localisation.noise_rad": (0.0, 1.0),
    "localisation.drift_m": (0.0, 0.5),
    "localisation.drift_s": (0.1, 600.0),
    "localisation.jumps_per_min": (0.0, 60.0),
    "localisation.jump_m": (0.0, 2.0),
    "localisation.jump_s": (0.1, 60.0),
    "follower.lookahead_m": (0.05, 2.0),
    "follower.slow_within_m": (0.0, 2.0),
    "follower.slow_factor": (0.05, 1.0),
    "body.radius_m": (0.05, 0.5),
    "body.offset_m": (0.0, 0.3),
    "operator.stuck_s": (1.0, 600.0),
    "operator.notice_s": (0.0, 600.0),
    "operator.walk_s": (0.0, 600.0),
    "operator.move_s": (0.0, 600.0),
    "defects.straight_line_skips_entry_dq": (0.0, 1.0),
    "defects.straight_line_skips_entry_sq": (0.0, 1.0),
    "spread.speed_sd": (0.0, 0.5),
    "spread.turn_sd": (0.0, 0.5),
    "spread.start_delay_s": (0.0, 600.0),
    "spread.processing_jitter_s": (0.0, 60.0),
}


#: The dotted keys of every numeric value, with their bounds: what a calibration may fit.
BOUNDS = _BOUNDS


def shipped_profiles() -> tuple[str, ...]:
    """Names of the profiles shipped with SPICE."""
    return tuple(sorted(p.stem for p in _DATA.glob("*.toml")))


def load_profile(name_or_path: str | Path) -> Profile:
    """A shipped profile by name (`"ideal"`, `"lab"`) or a profile TOML file by path."""
    path = Path(name_or_path)
    if isinstance(name_or_path, str) and path.suffix != ".toml" and len(path.parts) == 1:
        if name_or_path not in shipped_profiles():
            raise ConfigError(
                f"no shipped profile is named {name_or_path!r} (shipped: "
                f"{', '.join(shipped_profiles())}); give the path of a .toml file instead"
            )
        path = _DATA / f"{name_or_path}.toml"
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise ConfigError(f"{path}: cannot read the profile ({err.strerror})") from err
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"{path.name}: is not valid TOML ({err})") from err
    return profile_of(document, path.name)


def profile_of(document: dict[str, Any], where: str = "profile") -> Profile:
    """The profile a parsed TOML document describes; ConfigError naming `where` and the field."""
    unknown = set(document) - {"name", *_SECTIONS}
    if unknown:
        key = sorted(unknown)[0]
        expected = ", ".join(["name", *_SECTIONS])
        raise ConfigError(f"{where}: {key}: is not a profile section (expected one of {expected})")
    name = document.get("name", "")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}: name: {name!r} is not a non-empty string")
    sections = {
        key: _section(where, key, kind, document.get(key, {})) for key, kind in _SECTIONS.items()
    }
    return Profile(name, **sections)


def _section(where: str, key: str, kind: type[Any], table: Any) -> Any:
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: {key}: {table!r} is not a table")
    defaults = kind()
    values: dict[str, Any] = {}
    for name, value in table.items():
        at = f"{key}.{name}"
        if not hasattr(defaults, name):
            known = ", ".join(f.name for f in dataclasses.fields(kind))
            raise ConfigError(f"{where}: {at}: is not a known key (expected one of {known})")
        default = getattr(defaults, name)
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ConfigError(f"{where}: {at}: {value!r} is not true or false")
        else:
            value = _number(where, at, value)
        values[name] = value
    return kind(**values)


def _number(where: str, at: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: {at}: {value!r} is not a number")
    low, high = _BOUNDS[at]
    if not math.isfinite(value) or not low <= value <= high:
        raise ConfigError(f"{where}: {at}: {value!r} is outside {low:g} .. {high:g}")
    return float(value)

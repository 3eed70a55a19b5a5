"""`RunConfig`: everything that decides a simulated run, in a module that imports little.

Importing the simulation pulls in the whole live system (scipy among it); a
campaign plan, the importer or the command line only need the config.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

from spice.errors import ConfigError, LogError, UsageError
from spice.events import MAX_SECONDS
from spice.kernel.choices import ALLOCATORS, FLEETS, QUEUES, SCHEMES
from spice.kernel.strategies import strategy, strategy_names
from spice.profiles import Profile, load_profile, profile_of

__all__ = ["RunConfig"]


@dataclass(frozen=True)
class RunConfig:
    """Everything that decides a simulated run; the same config gives the same log."""

    scenario: str = "lab"
    strategy: str = "stap"
    """A registered strategy's name (`spice.kernel.strategies`)."""
    queues: str = ""
    """`static` or `dynamic` queue points; empty: the strategy's own."""
    allocator: str = "nearest"
    priority: str = "fixed"
    """FPSP's priority scheme: `fixed` (by id, the report's), `shortest-remaining` or
    `promote-on-fail` (report 4.4.4: both oscillated; here to compare)."""
    carriers: int | None = None
    duration_s: float = 600.0
    seed: int = 1
    period_ms: int = 100
    profile: str = "ideal"
    """How close to the real lab the run behaves: a shipped profile (`ideal`, `lab`) or the
    path of a profile file (`spice.profiles`)."""
    profile_values: str = ""
    """The profile's values as a log recorded them (its metadata's `profile_params`); when
    set, the run is rebuilt with exactly these, whatever `profile` names today. Replays and
    counterfactuals of a log set it, so a log made before a shipped profile changed still
    replays as it was made; empty (and left out of `canonical`) for a new run."""
    fleet: str = "sim"
    """What moves the carriers: `sim`, the simulator, or `ros2`, robots over DDS
    (`spice.robots`); left out of `canonical` for `sim`, as in logs before it."""
    redo_lost: bool = False
    """Hand a lost carrier's task to the next ready carrier (a live run's robots do; the
    report's system wrote it off); left out of `canonical` when False."""

    def __post_init__(self) -> None:
        if not self.queues:
            known = self.strategy in strategy_names()
            queues = strategy(self.strategy).queues if known else "static"
            object.__setattr__(self, "queues", queues)

    def check(self) -> None:
        """Raise UsageError for values no run can have."""
        chosen = strategy(self.strategy)  # UsageError naming the known ones
        if self.queues not in QUEUES:
            raise UsageError(f"--queues {self.queues!r}: expected one of {', '.join(QUEUES)}")
        if self.queues != chosen.queues:
            raise UsageError(
                f"--queues {self.queues!r} with --strategy {self.strategy}: that strategy has "
                f"{chosen.queues} queue points ({chosen.name}: {chosen.summary})"
            )
        if self.allocator not in ALLOCATORS:
            raise UsageError(
                f"--allocator {self.allocator!r}: expected one of {', '.join(ALLOCATORS)}"
            )
        if self.priority not in SCHEMES:
            raise UsageError(f"--priority {self.priority!r}: expected one of {', '.join(SCHEMES)}")
        if self.carriers is not None and self.carriers < 1:
            raise UsageError(f"--carriers {self.carriers}: expected at least 1 carrier")
        if not 0 < self.duration_s <= MAX_SECONDS:
            raise UsageError(
                f"--duration {self.duration_s}: expected a positive number of seconds up to "
                f"{MAX_SECONDS:g}"
            )
        if self.seed < 0:
            raise UsageError(f"--seed {self.seed}: expected a seed of 0 or more")
        if self.fleet not in FLEETS:
            raise UsageError(f"--fleet {self.fleet!r}: expected one of {', '.join(FLEETS)}")
        if not 10 <= self.period_ms <= 1000:
            raise UsageError(f"--period-ms {self.period_ms}: expected 10 to 1000 ms")
        self.run_profile()  # ConfigError naming the file and the field

    def run_profile(self) -> Profile:
        """The profile this run is built with: the recorded values if any, else `profile`."""
        if not self.profile_values:
            return load_profile(self.profile)
        try:
            document = json.loads(self.profile_values)
        except ValueError as err:
            raise ConfigError(f"profile_values: not JSON ({err})") from err
        if not isinstance(document, dict):
            raise ConfigError("profile_values: expected a JSON object of profile sections")
        return profile_of(document, "the log's profile_params")

    def pinned(self, profile_params: str | None) -> RunConfig:
        """This config with the profile values a log recorded (`profile_params`), if any."""
        if not profile_params or self.profile_values:
            return self
        return dataclasses.replace(self, profile_values=profile_params)

    @classmethod
    def from_json(cls, text: str, where: object = "config") -> RunConfig:
        """The config `canonical` wrote; LogError naming `where` if `text` is not one."""
        try:
            return cls(**json.loads(text))
        except (TypeError, ValueError) as err:
            raise LogError(f"{where}: not a run configuration: {err}") from err

    def canonical(self) -> str:
        """The config as canonical JSON (sorted keys, compact); `profile_values` only if set,
        `fleet` only if not `sim`, `redo_lost` only if True."""
        fields = dataclasses.asdict(self)
        if not self.profile_values:
            del fields["profile_values"]
        if self.fleet == "sim":
            del fields["fleet"]
        if not self.redo_lost:
            del fields["redo_lost"]
        return json.dumps(fields, sort_keys=True, separators=(",", ":"))

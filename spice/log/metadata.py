"""A run's metadata: the `spice.run` record of its log, typed, with one encode and one decode.

MCAP metadata is a map of strings. `RunMetadata` is that map with types: the
run's settings (what campaigns, `spice ingest` and the report group runs by),
which sources were its inputs, where an imported run came from, and, for a
counterfactual, its parent and what was swapped. `encode` writes the keys
that are set in the order of the fields below (so logs stay byte for byte as
they were); `decode` reads any version's record, keeping keys it does not
know in `extra`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal

import msgspec

from spice.errors import LogError

__all__ = ["ORIGINS", "RUN", "RUN_END", "Origin", "RunMetadata"]

#: The name of the run's metadata record.
RUN = "spice.run"
#: The record written when the run's log is closed: its wall time.
RUN_END = "spice.run.end"

Origin = Literal["sim", "real", "live"]
ORIGINS: tuple[Origin, ...] = ("sim", "real", "live")

#: What a log without an `inputs` key took as its inputs (logs before the key existed).
_DEFAULT_INPUTS = ("operator", "faults")


class RunMetadata(msgspec.Struct, frozen=True, kw_only=True):
    """The `spice.run` record: every key optional but `run_id`, None when absent."""

    run_id: str
    origin: str | None = None
    """`real` for an imported recording, `live` for a run on ROS 2 robots; absent (`sim`)
    for a simulated run."""
    imported_from: str | None = None
    t0_unix_ns: int | None = None
    """Bag time of run time 0, for an imported recording."""
    window: str | None = None
    window_start_ns: int | None = None
    robots: str | None = None
    storage: str | None = None
    scenario: str | None = None
    strategy: str | None = None
    queues: str | None = None
    allocator: str | None = None
    carriers: int | None = None
    seed: int | None = None
    duration_s: float | None = None
    inputs: tuple[str, ...] | None = None
    """The sources whose events are the run's inputs (the rest are decisions)."""
    config: str | None = None
    """The `RunConfig` as canonical JSON."""
    profile: str | None = None
    """The run profile's name (`spice.profiles`); absent in logs made before profiles."""
    profile_params: str | None = None
    """JSON: every value of the run profile."""
    spice_version: str | None = None
    created_at: str | None = None
    """Wall clock: when the run was made (an imported one: when it was recorded)."""
    clock_origin_ns: int | None = None
    """Unix time, ns, of run time 0: the log's MCAP log times are run time plus it, so
    Foxglove's timeline shows when the run happened (absent in older logs: 0)."""
    parent_run: str | None = None
    parent_digest: str | None = None
    parent_file: str | None = None
    parent_origin: str | None = None
    derived: str | None = None
    """JSON: what a real run's counterfactual derived from the recording."""
    swapped: str | None = None
    """JSON: the settings a counterfactual swapped."""
    fork_ns: int | None = None
    parent_config: str | None = None
    extra: dict[str, str] = {}
    """Keys this version does not know, as read (written back after the known ones)."""

    def encode(self) -> dict[str, str]:
        """The record as MCAP writes it: the keys that are set, in field order."""
        out: dict[str, str] = {}
        for name in self.__struct_fields__[:-1]:
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, tuple):
                out[name] = ",".join(value)
            elif isinstance(value, float):
                out[name] = repr(value)
            else:
                out[name] = str(value)
        return out | self.extra

    @classmethod
    def decode(cls, record: Mapping[str, str], where: object = "log") -> RunMetadata:
        """The typed record; LogError naming `where` and the key for a value of a wrong type."""
        fields: dict[str, Any] = {}
        extra: dict[str, str] = {}
        for key, value in record.items():
            kind = _KINDS.get(key)
            if kind is None:
                extra[key] = value
                continue
            try:
                fields[key] = kind(value)
            except ValueError:
                expected = _EXPECTED.get(kind, "text")
                raise LogError(
                    f"{where}: metadata {RUN}.{key} = {value!r}: expected {expected}"
                ) from None
        if "run_id" not in fields:
            fields["run_id"] = ""
        return cls(**fields, extra=extra)

    @property
    def source_inputs(self) -> frozenset[str]:
        """The run's input sources (`operator,faults` for a log that names none)."""
        return frozenset(_DEFAULT_INPUTS if self.inputs is None else self.inputs)

    def run_origin(self, where: object = "log") -> Origin:
        """`real` for an imported recording, `live` for a run on ROS 2 robots
        (`spice run --fleet ros2`), `sim` otherwise; LogError for another value."""
        origin = self.origin or ("real" if self.imported_from else "sim")
        if origin not in ORIGINS:
            raise LogError(
                f"{where}: metadata origin={origin!r} is not an origin; expected one of "
                f"{', '.join(ORIGINS)}"
            )
        return origin


def _inputs(value: str) -> tuple[str, ...]:
    return tuple(s for s in value.split(",") if s)


def _finite(value: str) -> float:
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(value)
    return number


_KINDS: dict[str, Any] = {name: str for name in RunMetadata.__struct_fields__[:-1]} | {
    "t0_unix_ns": int,
    "clock_origin_ns": int,
    "window_start_ns": int,
    "carriers": int,
    "seed": int,
    "duration_s": _finite,
    "fork_ns": int,
    "inputs": _inputs,
}
_EXPECTED = {int: "an integer", _finite: "a finite number"}

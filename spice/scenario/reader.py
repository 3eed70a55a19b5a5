"""Reading scenario files: every mistake one ConfigError line naming the file and the field."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from spice.errors import ConfigError
from spice.events import MAX_SECONDS
from spice.floor import PLANNER_CELL, OccupancyMap, Pose2D, layout_problems, load_map
from spice.profiles import load_profile
from spice.scenario.model import (
    DEFAULT_PROCESSING_S,
    FAULT_KINDS,
    WORKSTATION_TYPES,
    Carriers,
    Fault,
    OrderSpec,
    Scenario,
    Workstation,
)

__all__ = ["load_scenario", "shipped_scenarios"]

_DATA = Path(__file__).parents[1] / "data" / "scenarios"
_ID = re.compile(r"^[a-z][a-z0-9_]*$")
_TOP = {
    "name",
    "floor",
    "carriers",
    "start",
    "processing",
    "workstations",
    "params",
    "faults",
    "original_layout",
    "profile",
    "starts",
    "orders",
}
_OPTIONAL = {"processing", "params", "faults", "original_layout", "profile", "starts", "orders"}


def shipped_scenarios() -> tuple[str, ...]:
    """Names of the scenarios shipped with SPICE, for `load_scenario(name)`."""
    return tuple(sorted(path.stem for path in _DATA.glob("*.toml")))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario: a shipped one by name (`"lab"`) or a TOML file by path.

    A string without a directory part or `.toml` suffix is a shipped name.
    """
    path = Path(name_or_path)
    if isinstance(name_or_path, str) and path.suffix != ".toml" and len(path.parts) == 1:
        if name_or_path not in shipped_scenarios():
            known = ", ".join(shipped_scenarios())
            raise ConfigError(
                f"no shipped scenario is named {name_or_path!r} (shipped: {known}); "
                "give the path of a .toml file instead."
            )
        path = _DATA / f"{name_or_path}.toml"
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise ConfigError(f"{path}: cannot read the scenario ({err.strerror}).") from err
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"{path.name}: is not valid TOML ({err}).") from err
    return _Reader(path).scenario(document)


@dataclass(frozen=True, slots=True)
class _Reader:
    """Turns a parsed TOML document into a Scenario, naming the field of every mistake."""

    path: Path

    def fail(self, field: str, message: str) -> ConfigError:
        return ConfigError(f"{self.path.name}: {field}: {message}")

    def scenario(self, doc: dict[str, Any]) -> Scenario:
        self.keys("", doc, required=_TOP - _OPTIONAL, optional=_TOP)
        name = self.string("name", doc["name"])
        floor = (self.path.parent / self.string("floor", doc["floor"])).resolve()
        carriers = self.carriers(doc["carriers"])
        start = self.start(doc["start"])
        starts = self.starts(doc.get("starts", []))
        processing = self.processing(doc.get("processing", {}))
        stations = self.workstations(doc["workstations"], processing)
        for i, station in enumerate(stations):
            if station.id in carriers.ids:
                raise self.fail(f"workstations[{i}].id", f"{station.id!r} is also a carrier id.")
        try:
            omap = load_map(floor)
        except ConfigError as err:
            raise self.fail("floor", str(err)) from err
        self.check_layout(omap, stations, start, starts)
        params = self.table("params", doc.get("params", {}))
        faults = self.faults(doc.get("faults", []), carriers)
        original = self.original(doc.get("original_layout", []), stations)
        if original:
            moved = {ws.id: ws for ws in original}
            self.check_layout(omap, [moved.get(s.id, s) for s in stations], start)
        profile = self.profile(doc.get("profile"))
        return Scenario(
            name=name,
            source=self.path.resolve(),
            floor=floor,
            workstations=tuple(sorted(stations, key=lambda s: s.id)),
            carriers=carriers,
            start=start,
            params=_freeze(params),
            faults=faults,
            original_layout=tuple(sorted(original, key=lambda s: s.id)),
            profile=profile,
            starts=starts,
            orders=self.orders(doc.get("orders")),
        )

    def profile(self, value: Any) -> str | None:
        """`profile`: the run profile of runs that name none (a shipped name or a .toml
        path relative to this file, stored absolute)."""
        if value is None:
            return None
        name = self.string("profile", value)
        if name.endswith(".toml"):
            name = str((self.path.parent / name).resolve())
        try:
            load_profile(name)
        except ConfigError as err:
            raise self.fail("profile", str(err)) from None
        return name

    def original(self, value: Any, stations: list[Workstation]) -> list[Workstation]:
        """`[[original_layout]]`: a workstation's id and what differed (x, y, heading, side)."""
        if not isinstance(value, list):
            raise self.fail("original_layout", "needs [[original_layout]] tables.")
        by_id = {s.id: s for s in stations}
        out: list[Workstation] = []
        for i, item in enumerate(value):
            at = f"original_layout[{i}]"
            table = self.table(at, item)
            fields = {"id", "x", "y", "heading", "queue_side"}
            self.keys(at, table, required={"id"}, optional=fields)
            ident = self.string(f"{at}.id", table["id"])
            if ident not in by_id:
                raise self.fail(f"{at}.id", f"{ident!r} is not one of the workstations.")
            if any(w.id == ident for w in out):
                raise self.fail(f"{at}.id", f"{ident!r} is given twice.")
            side = table.get("queue_side", by_id[ident].queue_side)
            if side not in ("left", "right"):
                raise self.fail(f"{at}.queue_side", f"{side!r} is not 'left' or 'right'.")
            ws = by_id[ident]
            x, y, heading = (
                self.number(f"{at}.{k}", table[k]) if k in table else getattr(ws, k)
                for k in ("x", "y", "heading")
            )
            out.append(dataclasses.replace(ws, x=x, y=y, heading=heading, queue_side=side))
        return out

    def carriers(self, value: Any) -> Carriers:
        table = self.table("carriers", value)
        self.keys("carriers", table, required={"count"}, optional={"count", "prefix"})
        count = table["count"]
        if isinstance(count, bool) or not isinstance(count, int):
            raise self.fail("carriers.count", f"{count!r} is not a whole number.")
        if count < 1:
            raise self.fail("carriers.count", f"{count} carriers cannot run a floor (need 1+).")
        prefix = self.ident("carriers.prefix", table.get("prefix", "polybot"))
        return Carriers(count, prefix)

    def start(self, value: Any) -> Pose2D:
        table = self.table("start", value)
        self.keys("start", table, required={"x", "y", "theta"}, optional={"x", "y", "theta"})
        return Pose2D(*(self.number(f"start.{k}", table[k]) for k in ("x", "y", "theta")))

    def orders(self, value: Any) -> OrderSpec | None:
        """`[orders]`: `rate_per_min` (> 0) and an optional `mix` of variant weights (the
        variants' names are checked where the stream is built, `spice.production.orders`)."""
        if value is None:
            return None
        table = self.table("orders", value)
        self.keys("orders", table, required={"rate_per_min"}, optional={"rate_per_min", "mix"})
        rate = self.number("orders.rate_per_min", table["rate_per_min"])
        if not 0 < rate <= 10_000:
            raise self.fail("orders.rate_per_min", f"{rate:g} is not 0 < rate <= 10000 a minute.")
        if "mix" not in table:
            return OrderSpec(rate)
        weights = []
        for name, weight in self.table("orders.mix", table["mix"]).items():
            number = self.number(f"orders.mix.{name}", weight)
            if number < 0:
                raise self.fail(f"orders.mix.{name}", f"{number:g} is not a weight >= 0.")
            weights.append((name, number))
        if not any(w > 0 for _, w in weights):
            raise self.fail("orders.mix", "needs a variant of weight above 0.")
        return OrderSpec(rate, tuple(weights))

    def starts(self, value: Any) -> tuple[Pose2D, ...]:
        """`[[starts]]`: a start pose per carrier, each in a 0.5 m cell of its own."""
        if not isinstance(value, list):
            raise self.fail("starts", f"{value!r} is not a list of [[starts]] tables.")
        poses: list[Pose2D] = []
        cells: dict[tuple[int, int], int] = {}
        for i, item in enumerate(value):
            at = f"starts[{i}]"
            table = self.table(at, item)
            self.keys(at, table, required={"x", "y", "theta"}, optional={"x", "y", "theta"})
            pose = Pose2D(*(self.number(f"{at}.{k}", table[k]) for k in ("x", "y", "theta")))
            cell = (math.floor(pose.x / PLANNER_CELL), math.floor(pose.y / PLANNER_CELL))
            if cell in cells:
                raise self.fail(at, f"shares a 0.5 m cell with starts[{cells[cell]}].")
            cells[cell] = i
            poses.append(pose)
        return tuple(poses)

    def processing(self, value: Any) -> dict[str, float]:
        table = self.table("processing", value)
        self.keys("processing", table, required=set(), optional=set(WORKSTATION_TYPES))
        times = dict.fromkeys(WORKSTATION_TYPES, DEFAULT_PROCESSING_S)
        for kind, seconds in table.items():
            times[kind] = self.seconds(f"processing.{kind}", seconds)
            if times[kind] <= 0:
                raise self.fail(f"processing.{kind}", f"{seconds} s is not a positive time.")
        return times

    def workstations(self, value: Any, processing: dict[str, float]) -> list[Workstation]:
        if not isinstance(value, list) or not value:
            raise self.fail("workstations", "needs at least one [[workstations]] table.")
        stations: list[Workstation] = []
        for i, item in enumerate(value):
            at = f"workstations[{i}]"
            table = self.table(at, item)
            fields = {"id", "type", "x", "y", "heading", "queue_side"}
            self.keys(at, table, required=fields - {"queue_side"}, optional=fields)
            ident = self.ident(f"{at}.id", table["id"])
            if any(s.id == ident for s in stations):
                raise self.fail(f"{at}.id", f"{ident!r} is used by an earlier workstation.")
            kind = table["type"]
            if kind not in WORKSTATION_TYPES:
                expected = ", ".join(WORKSTATION_TYPES)
                raise self.fail(
                    f"{at}.type",
                    f"{kind!r} is not a workstation type (expected one of {expected}).",
                )
            side = table.get("queue_side", "left")
            if side not in ("left", "right"):
                raise self.fail(f"{at}.queue_side", f"{side!r} is not 'left' or 'right'.")
            x, y, heading = (self.number(f"{at}.{k}", table[k]) for k in ("x", "y", "heading"))
            stations.append(Workstation(ident, kind, x, y, heading, processing[kind], side))
        return stations

    def faults(self, value: Any, carriers: Carriers) -> tuple[Fault, ...]:
        if not isinstance(value, list):
            raise self.fail("faults", "needs [[faults]] tables.")
        out: list[Fault] = []
        for i, item in enumerate(value):
            at = f"faults[{i}]"
            table = self.table(at, item)
            fields = {"carrier", "at_s", "kind", "for_s"}
            self.keys(at, table, required=fields - {"for_s"}, optional=fields)
            carrier = self.string(f"{at}.carrier", table["carrier"])
            if carrier not in carriers.ids:
                raise self.fail(
                    f"{at}.carrier",
                    f"{carrier!r} is not one of the {carriers.count} carriers "
                    f"({carriers.ids[0]} .. {carriers.ids[-1]}).",
                )
            kind = table["kind"]
            if kind not in FAULT_KINDS:
                expected = ", ".join(FAULT_KINDS)
                raise self.fail(
                    f"{at}.kind", f"{kind!r} is not a fault kind (expected {expected})."
                )
            at_s = self.seconds(f"{at}.at_s", table["at_s"])
            if at_s < 0:
                raise self.fail(f"{at}.at_s", f"{at_s:g} s is before the protocol's start.")
            for_s = None
            if "for_s" in table:
                if kind != "disconnect":
                    raise self.fail(f"{at}.for_s", "is only for a disconnect (how long it lasts).")
                for_s = self.seconds(f"{at}.for_s", table["for_s"])
                if for_s <= 0:
                    raise self.fail(f"{at}.for_s", f"{for_s:g} s is not a positive time.")
            out.append(Fault(carrier, at_s, kind, for_s))
        return tuple(out)

    def check_layout(
        self,
        omap: OccupancyMap,
        stations: list[Workstation],
        start: Pose2D,
        starts: tuple[Pose2D, ...] = (),
    ) -> None:
        placed = [(s.id, s.geometry()) for s in stations]
        for problem in layout_problems(omap, placed, start, starts=starts):
            base = "start" if problem.start_index is None else f"starts[{problem.start_index}]"
            base = base if problem.index is None else f"workstations[{problem.index}]"
            field = f"{base}.{problem.field}" if problem.field else base
            raise self.fail(field, problem.message)

    def keys(
        self, at: str, table: dict[str, Any], *, required: set[str], optional: set[str]
    ) -> None:
        prefix = f"{at}." if at else ""
        for key in table:
            if key not in optional:
                expected = ", ".join(sorted(optional))
                raise self.fail(
                    f"{prefix}{key}", f"is not a known key (expected one of {expected})."
                )
        for key in sorted(required):
            if key not in table:
                raise self.fail(f"{prefix}{key}", "is missing.")

    def table(self, at: str, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(at, f"{value!r} is not a table.")
        return value

    def string(self, at: str, value: Any) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(at, f"{value!r} is not a non-empty string.")
        return value

    def ident(self, at: str, value: Any) -> str:
        text = self.string(at, value)
        if not _ID.match(text):
            raise self.fail(at, f"{text!r} is not an id (lower case, digits and _, e.g. lid_cell).")
        return text

    def seconds(self, at: str, value: Any) -> float:
        """A finite time a run can hold: at most `MAX_SECONDS` (31 years), so it fits in ns."""
        found = self.number(at, value)
        if abs(found) > MAX_SECONDS:
            raise self.fail(at, f"{value!r} s is more than {MAX_SECONDS:g} s.")
        return found

    def number(self, at: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(at, f"{value!r} is not a number.")
        if not math.isfinite(value):
            raise self.fail(at, f"{value!r} is not a finite number.")
        return float(value)


def _freeze(value: Any) -> Any:
    """A read-only deep copy of a TOML value: tables as mapping proxies, arrays as tuples."""
    if isinstance(value, dict):
        return MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value

"""The tables of a runs database, derived from the event catalog.

One table per event type, named after its topic (`/fleet/pose` -> `fleet_pose`),
with two key columns first and then one typed column per field of the event,
in declaration order. Nothing here is written by hand per event type: a new
event type in `spice.events` is a new table at the next ingest.

Key columns:

- `run_id` VARCHAR: the run the event belongs to (`runs.run_id`).
- `seq` BIGINT: the event's position in its run's log, 0 for the first event
  (the `RunStarted`), counting every typed event of every topic. Events are in
  log order by `t_ns` and, for equal times, by `seq`: the order they were written.

A field whose name is a key column (`RunStarted.run_id`) is stored as
`event_<name>`. Field types map to DuckDB types:

| field type                         | DuckDB type                          |
|------------------------------------|--------------------------------------|
| `int` (also `NonNegInt`)           | BIGINT                               |
| `float`                            | DOUBLE                               |
| `str`, a `Literal` of strings, Enum| VARCHAR                              |
| `bool`                             | BOOLEAN                              |
| `tuple[X, ...]`                    | X[] (a LIST; nested tuples nest: VARCHAR[][]) |
| a `msgspec.Struct`                 | STRUCT(field type, ...)              |
| `X | None`                         | X, NULL where the event has None     |
| anything else (dict, Any, unions)  | JSON (the field as JSON text)        |

Lists, structs and JSON columns are loaded as JSON text and cast by DuckDB:
pandas object columns would make DuckDB guess their type from a sample of
rows, and a sample of empty lists guesses wrong.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any, Literal

from msgspec import inspect as mi

from spice.events import CATALOG, EventType
from spice.log import ORIGINS

__all__ = [
    "KEY_COLUMNS",
    "ORIGINS",
    "RUNS_COLUMNS",
    "Column",
    "EventTable",
    "event_tables",
    "runs_ddl",
    "table_name",
    "upgrade_runs",
]

KEY_COLUMNS = ("run_id", "seq")

#: How a column's values travel from the events to DuckDB.
Kind = Literal["int", "float", "bool", "str", "nullable", "json"]


@dataclass(frozen=True, slots=True)
class Column:
    """One column of an event table: its name, the event field and its DuckDB type."""

    name: str
    field: str
    sql_type: str
    kind: Kind
    """`int`, `float`, `bool`: numpy arrays; `str`: Python strings; `nullable`: Python
    objects with None; `json`: JSON text cast to `sql_type` by DuckDB."""
    nullable: bool = False
    """The field may be None (`X | None`); other columns are NOT NULL."""

    def ddl(self) -> str:
        """The column's definition in `CREATE TABLE`."""
        return f'"{self.name}" {self.sql_type}' + ("" if self.nullable else " NOT NULL")


@dataclass(frozen=True, slots=True)
class EventTable:
    """The table of one event type."""

    name: str
    topic: str
    event_type: EventType
    columns: tuple[Column, ...]

    def ddl(self) -> str:
        """`CREATE TABLE IF NOT EXISTS` for this table, key columns first."""
        cols = ", ".join(c.ddl() for c in self.columns)
        return (
            f'CREATE TABLE IF NOT EXISTS "{self.name}" '
            f"(run_id VARCHAR NOT NULL, seq BIGINT NOT NULL, {cols})"
        )


#: The `runs` table: one row per ingested run. Nullable columns are facts a
#: run may not have (a simulated run has no `imported_from`, a first run no parent).
RUNS_COLUMNS: tuple[tuple[str, str], ...] = (
    ("run_id", "VARCHAR PRIMARY KEY"),
    ("file", "VARCHAR NOT NULL UNIQUE"),  # absolute path of the MCAP file
    ("digest", "VARCHAR NOT NULL"),  # SHA-256 of the file's bytes, hex
    ("bytes", "BIGINT NOT NULL"),
    ("scenario", "VARCHAR"),
    ("floor", "VARCHAR"),
    ("strategy", "VARCHAR"),
    ("queues", "VARCHAR"),
    ("allocator", "VARCHAR"),
    ("carriers", "BIGINT"),
    ("seed", "BIGINT"),
    ("duration_s", "DOUBLE"),  # the configured duration after the last join
    ("parent_run", "VARCHAR"),  # the run a replan was forked from
    ("fork_ns", "BIGINT"),  # where in the parent it was forked, run clock
    ("imported_from", "VARCHAR"),  # the recording a real run was imported from
    ("origin", "VARCHAR NOT NULL"),  # `real` (imported from a recording) or `sim`
    ("clean", "BOOLEAN NOT NULL"),  # the file was closed by its writer
    ("end_reason", "VARCHAR NOT NULL"),  # why reading stopped early, or ''
    ("first_ns", "BIGINT NOT NULL"),  # log time of the first message
    ("last_ns", "BIGINT NOT NULL"),  # log time of the last message
    ("events", "BIGINT NOT NULL"),  # typed events ingested
    ("unknown", "BIGINT NOT NULL"),  # messages on topics without an event type
    ("unreadable", "BIGINT NOT NULL"),  # messages that did not decode
    ("inputs", "VARCHAR[]"),  # sources whose events are the run's inputs
    ("config", "JSON"),
    ("profile", "JSON"),  # the profile's name and every value (metadata `profile_params`)
    ("created_at", "TIMESTAMPTZ"),  # wall clock of the recording
    ("ingested_at", "TIMESTAMPTZ NOT NULL"),
)


def runs_ddl() -> str:
    """`CREATE TABLE IF NOT EXISTS runs (...)`."""
    cols = ", ".join(f"{name} {sql_type}" for name, sql_type in RUNS_COLUMNS)
    return f"CREATE TABLE IF NOT EXISTS runs ({cols})"


def upgrade_runs(con: Any) -> None:
    """Bring the `runs` table of a database made by an earlier version up to date.

    Such a table may have no `origin`: it is added, `real` for the runs that were
    imported (`imported_from` set) and `sim` for the others, as ingest would
    have written them. (Without NOT NULL: DuckDB cannot add the constraint to
    a table with keys in the transaction that filled the column; ingest always
    writes it.) Nor `profile`: it is added, NULL (not known) for the runs already in.
    """
    columns = con.execute(
        "SELECT column_name FROM information_schema.columns "
        "WHERE table_schema = 'main' AND table_name = 'runs'"
    ).fetchall()
    if ("origin",) not in columns:
        con.execute("ALTER TABLE runs ADD COLUMN origin VARCHAR DEFAULT 'sim'")
        con.execute("UPDATE runs SET origin = 'real' WHERE imported_from IS NOT NULL")
    if ("profile",) not in columns:
        con.execute("ALTER TABLE runs ADD COLUMN profile JSON")


def table_name(topic: str) -> str:
    """The table of a topic: `/fleet/pose` -> `fleet_pose`."""
    return topic.strip("/").replace("/", "_")


@cache
def event_tables() -> tuple[EventTable, ...]:
    """The table of every event type in `spice.events.CATALOG`, in catalog order."""
    return tuple(_table(topic, cls) for topic, cls in CATALOG.items())


def _table(topic: str, cls: EventType) -> EventTable:
    info = mi.type_info(cls)
    assert isinstance(info, mi.StructType)
    columns = []
    for f in info.fields:
        name = f"event_{f.name}" if f.name in KEY_COLUMNS else f.name
        sql_type, kind, nullable = _column_type(f.type)
        columns.append(Column(name, f.name, sql_type, kind, nullable))
    return EventTable(table_name(topic), topic, cls, tuple(columns))


_SCALARS: dict[type[mi.Type], tuple[str, Kind]] = {
    mi.IntType: ("BIGINT", "int"),
    mi.FloatType: ("DOUBLE", "float"),
    mi.BoolType: ("BOOLEAN", "bool"),
    mi.StrType: ("VARCHAR", "str"),
}


def _column_type(t: mi.Type) -> tuple[str, Kind, bool]:
    """The DuckDB type of a field, how its values are loaded and whether it may be NULL."""
    scalar = _SCALARS.get(type(t))
    if scalar is not None:
        return *scalar, False
    if _is_text(t):
        return "VARCHAR", "str", False
    if isinstance(t, mi.UnionType) and len(t.types) == 2 and t.includes_none:
        (inner,) = (u for u in t.types if not isinstance(u, mi.NoneType))
        sql_type, kind, _ = _column_type(inner)
        return sql_type, ("json" if kind == "json" else "nullable"), True
    nested = _nested_type(t)
    # JSON text can hold a null whatever the field's type says.
    return (nested or "JSON"), "json", nested is None


def _is_text(t: mi.Type) -> bool:
    if isinstance(t, mi.LiteralType):
        return all(isinstance(v, str) for v in t.values)
    return isinstance(t, mi.EnumType) and all(isinstance(m.value, str) for m in t.cls)


def _nested_type(t: mi.Type) -> str | None:
    """DuckDB's type for lists and structs of mappable types, else None (JSON)."""
    scalar = _SCALARS.get(type(t))
    if scalar is not None:
        return scalar[0]
    if _is_text(t):
        return "VARCHAR"
    if isinstance(t, mi.VarTupleType | mi.ListType | mi.SetType | mi.FrozenSetType):
        item = _nested_type(t.item_type)
        return None if item is None else f"{item}[]"
    if isinstance(t, mi.StructType) and not t.array_like:
        fields = [(f.encode_name, _nested_type(f.type)) for f in t.fields]
        if any(sql is None for _, sql in fields):
            return None
        return "STRUCT(" + ", ".join(f'"{name}" {sql}' for name, sql in fields) + ")"
    return None

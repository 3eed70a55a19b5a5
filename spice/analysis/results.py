"""Query results as an aligned table, CSV, JSON or Parquet, written by Python.

Nothing here runs `COPY` on the query's connection: that connection cannot
touch files (external access is disabled). CSV and JSON are written from the
fetched rows; Parquet from the fetched DataFrame through a fresh in-memory
DuckDB that holds nothing but the result, casting each column back to the
type the query gave it.
"""

from __future__ import annotations

import csv
import io
import math
from datetime import date, datetime, time, timedelta
from decimal import Decimal
from pathlib import Path
from typing import IO, Any

import duckdb
import msgspec

from spice.analysis.query import Result

__all__ = ["FORMATS", "format_table", "to_text", "write_csv", "write_json", "write_parquet"]

FORMATS = ("table", "csv", "json", "parquet")

_INTEGERS = ("TINYINT", "SMALLINT", "INTEGER", "BIGINT", "HUGEINT")
_NUMBERS = frozenset((*_INTEGERS, *("U" + t for t in _INTEGERS), "FLOAT", "DOUBLE", "DECIMAL"))


def _json_default(value: Any) -> Any:
    if isinstance(value, Decimal):
        return float(value)
    if isinstance(value, datetime | date | time):
        return value.isoformat()
    if isinstance(value, timedelta):
        return value.total_seconds()
    if isinstance(value, bytes):
        return value.hex()
    return str(value)  # UUID and anything else DuckDB may hand over


_encode_json = msgspec.json.Encoder(enc_hook=_json_default, decimal_format="number").encode


def _cell(value: Any) -> str:
    """One value as table text: floats to 6 significant digits, lists and structs as JSON."""
    if value is None:
        return "NULL"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | dict | tuple):
        return _encode_json(value).decode()
    return str(value)


def format_table(result: Result) -> str:
    """The result as an aligned text table: a header, a rule, one line per row; numbers right."""
    if not result.columns:
        return "OK"
    cells = [[_cell(v) for v in row] for row in result.rows]
    widths = [
        max([len(name), *(len(row[i]) for row in cells)]) for i, name in enumerate(result.columns)
    ]
    right = [t.split("(")[0] in _NUMBERS for t in result.types]

    def line(values: list[str]) -> str:
        return "  ".join(
            v.rjust(w) if r else v.ljust(w) for v, w, r in zip(values, widths, right, strict=True)
        ).rstrip()

    out = [line(result.columns), line(["-" * w for w in widths])]
    out += [line(row) for row in cells]
    count = len(result.rows)
    out.append(
        f"({count} row{'s' if count != 1 else ''}{', more left out' if result.more else ''})"
    )
    return "\n".join(out)


def _plain(value: Any) -> Any:
    """A value for CSV: text for lists, structs and times; floats as Python writes them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | dict | tuple):
        return _encode_json(value).decode()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value).lower()  # nan, inf, -inf as DuckDB reads them
    if isinstance(value, datetime | date | time):
        return value.isoformat()
    return value


def write_csv(result: Result, out: IO[str]) -> None:
    """The result as CSV with a header line; NULL is an empty field."""
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(result.columns)
    for row in result.rows:
        writer.writerow(["" if v is None else _plain(v) for v in row])


def write_json(result: Result, out: IO[str]) -> None:
    """The result as one JSON array of objects, one per row; NaN and infinities are null.

    JSON columns (DuckDB hands them over as text) are embedded as JSON, not as strings.
    """
    raw = [i for i, t in enumerate(result.types) if t == "JSON"]
    out.write("[")
    for n, row in enumerate(result.rows):
        values = list(row)
        for i in raw:
            if isinstance(values[i], str):
                values[i] = msgspec.Raw(values[i].encode())
        out.write(",\n " if n else "\n ")
        out.write(_encode_json(dict(zip(result.columns, values, strict=True))).decode())
    out.write("\n]\n" if result.rows else "]\n")


def write_parquet(frame: Any, types: list[str], path: Path) -> None:
    """A fetched pandas DataFrame as a Parquet file, with the column types of the query."""
    mem = duckdb.connect(config={"autoinstall_known_extensions": False})
    try:
        # The object columns of lists and structs are typed from every row, not a
        # sample: a sample of empty lists would type the column wrong.
        mem.execute(f"SET pandas_analyze_sample = {max(len(frame), 1)}")
        mem.register("result", frame)
        columns = ", ".join(
            f'CAST("{_quoted(name)}" AS {sql_type}) AS "{_quoted(name)}"'
            for name, sql_type in zip(frame.columns, types, strict=True)
        )
        target = str(path).replace("'", "''")
        mem.execute(f"COPY (SELECT {columns} FROM result) TO '{target}' (FORMAT parquet)")
    finally:
        mem.close()


def _quoted(name: str) -> str:
    return str(name).replace('"', '""')


def to_text(result: Result, fmt: str) -> str:
    """The result as `table`, `csv` or `json` text."""
    if fmt == "table":
        return format_table(result) + "\n"
    buffer = io.StringIO()
    (write_csv if fmt == "csv" else write_json)(result, buffer)
    return buffer.getvalue()

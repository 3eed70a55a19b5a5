"""A reference: a report's findings and error tables as data, for `spice report --compare-with`.

A reference is a TOML file (the shipped `spice/data/reference/paper.toml` is
the lab report's chapter 5; its header describes the format). `load_reference`
reads one by its shipped name or its path and checks every field, so a
mistyped direction or a p-value that contradicts its own table is a one-line
`ReportError` naming the file, the finding and what was expected, not a
wrong verdict later.
"""

from __future__ import annotations

import hashlib
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from spice.analysis.taxonomy import CATEGORIES
from spice.report.document_data import DEFAULT_METRICS, ReportError

__all__ = [
    "PAIR_DIRECTIONS",
    "SHIPPED",
    "ErrorTable",
    "Finding",
    "Miss",
    "PValue",
    "Reference",
    "load_reference",
    "shipped_names",
]

#: Where the shipped references are: `--compare-with NAME` is `SHIPPED / NAME.toml`.
SHIPPED = Path(__file__).resolve().parents[1] / "data" / "reference"
#: A pair's direction: a against b, or no direction stated, or no significant difference.
PAIR_DIRECTIONS = ("higher", "lower", "differs", "none")
_OMNIBUS_SHAPES = ("rises", "falls", "changes", "none")
#: The tests a reference may name, per kind, and the key of each in its `table`.
_TESTS = {
    "pair": {"t-test": "t", "mann-whitney": "mann_whitney"},
    "omnibus": {"anova": "anova", "kruskal-wallis": "kruskal"},
}
_P = re.compile(r"^(<\s*)?(0(\.\d+)?|1(\.0+)?)$")
_TOP = ("name", "title", "alpha", "protocol", "summary", "finding", "errors", "miss")
_FINDING = ("id", "metric", "kind", "carriers", "strategy", "a", "b", "direction", "claim",
            "quote", "p", "test", "table", "section", "source", "note")  # fmt: skip


@dataclass(frozen=True)
class PValue:
    """A p-value as a report prints it: `0.035`, or `< 0.001` (an upper bound)."""

    value: float
    below: bool

    @property
    def text(self) -> str:
        """As printed: `< 0.001` or `0.035`."""
        return f"< {self.value:g}" if self.below else f"{self.value:.3f}"

    def significant(self, alpha: float) -> bool:
        """Whether it is below `alpha` (a bound at or below alpha is)."""
        return self.value <= alpha if self.below else self.value < alpha


@dataclass(frozen=True)
class Finding:
    """One claim of the report: a pair of strategies at a carrier count, or one strategy
    across the carrier counts, with its direction, p-value, test and where it is stated."""

    id: str
    metric: str
    kind: str
    """`pair` or `omnibus`."""
    direction: str
    claim: str
    p: PValue
    test: str
    table: dict[str, str]
    """The table's two cells of its row, as printed (`*` kept)."""
    section: str
    source: str
    quote: str = ""
    note: str = ""
    carriers: int | None = None
    a: str | None = None
    b: str | None = None
    strategy: str | None = None

    @property
    def directional(self) -> bool:
        """Whether the report states which way (not `none`, `differs` or `changes`)."""
        return self.direction not in ("none", "differs", "changes")


@dataclass(frozen=True)
class ErrorTable:
    """One of the report's tables 5.1-5.3: counts per category and strategy, None for '-'."""

    table: str
    carriers: int
    strategies: tuple[str, ...]
    counts: dict[str, tuple[int | None, ...]]


@dataclass(frozen=True)
class Miss:
    """Why SPICE is known not to reproduce cells of the error tables (a `[[miss]]`)."""

    category: str
    why: str
    strategies: tuple[str, ...] = ()
    """The strategies it concerns; empty: every one."""
    carriers: tuple[int, ...] = ()
    """The tables (by carrier count) it concerns; empty: every one."""

    def covers(self, category: str, strategy: str, carriers: int) -> bool:
        """Whether this note explains the cell (category, strategy, carriers)."""
        return (
            category == self.category
            and (not self.strategies or strategy in self.strategies)
            and (not self.carriers or carriers in self.carriers)
        )


@dataclass(frozen=True)
class Reference:
    """A reference file, read and checked."""

    name: str
    title: str
    file: str
    """The shipped file's name in the package, or the path it was read from."""
    sha256: str
    alpha: float
    strategies: tuple[str, ...]
    carriers: tuple[int, ...]
    runs_per_group: int
    duration_s: float
    held_out: tuple[str, ...]
    findings: tuple[Finding, ...]
    errors: tuple[ErrorTable, ...]
    misses: tuple[Miss, ...] = ()
    """Known misses of the error tables, with why: shown beside a flagged cell."""

    def why(self, category: str, strategy: str, carriers: int) -> str | None:
        """The first `[[miss]]` note that explains the cell, or None."""
        return next((m.why for m in self.misses if m.covers(category, strategy, carriers)), None)


def shipped_names() -> list[str]:
    """The names `--compare-with` accepts without a path."""
    return sorted(p.stem for p in SHIPPED.glob("*.toml"))


def load_reference(value: str) -> Reference:
    """The reference named `value` (shipped) or at the path `value`; ReportError if invalid."""
    shipped = SHIPPED / f"{value}.toml"
    path = Path(value)
    if re.fullmatch(r"[\w-]+", value) and shipped.is_file():
        path, label = shipped, f"spice/data/reference/{shipped.name}"
    elif path.is_file():
        label = str(path.resolve())
    else:
        names = ", ".join(shipped_names())
        raise ReportError(
            f"--compare-with {value}: no shipped reference of that name and no such file; "
            f"expected one of {names} or the path of a reference TOML"
        )
    try:
        raw = path.read_bytes()
        data = tomllib.loads(raw.decode("utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ReportError(f"--compare-with {value}: cannot read {path}: {err}") from err
    except tomllib.TOMLDecodeError as err:
        raise ReportError(f"{path}: not valid TOML: {err}") from err
    return _reference(path, label, hashlib.sha256(raw).hexdigest(), data)


def _reference(path: Path, label: str, digest: str, data: dict[str, Any]) -> Reference:
    check = _Checker(path)
    check.keys(data, _TOP, "")
    protocol = check.table(data, "protocol")
    strategies = tuple(check.strings(protocol, "strategies", "protocol."))
    carriers = tuple(check.wholes(protocol, "carriers", "protocol."))
    alpha = check.number(data, "alpha", "")
    if not 0 < alpha < 1:
        check.fail("alpha", f"{alpha!r}", "a significance level between 0 and 1")
    held = data.get("summary", {}).get("held_out", [])
    for metric in held:
        if metric not in DEFAULT_METRICS:
            check.fail("summary.held_out", repr(metric), f"one of {', '.join(DEFAULT_METRICS)}")
    raw_findings = data.get("finding", [])
    if not isinstance(raw_findings, list) or not raw_findings:
        check.fail("finding", "", "one [[finding]] table or more")
    findings = tuple(_finding(check, f, i, carriers, alpha) for i, f in enumerate(raw_findings, 1))
    ids = [f.id for f in findings]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        check.fail(f"finding {twice[0]}", "id", "each id once")
    errors = tuple(_errors(check, e, i) for i, e in enumerate(data.get("errors", []), 1))
    misses = tuple(_miss(check, m, i, strategies) for i, m in enumerate(data.get("miss", []), 1))
    return Reference(
        name=check.string(data, "name", ""),
        title=check.string(data, "title", ""),
        file=label,
        sha256=digest,
        alpha=alpha,
        strategies=strategies,
        carriers=carriers,
        runs_per_group=check.whole(protocol, "runs_per_group", "protocol."),
        duration_s=check.number(protocol, "duration_s", "protocol."),
        held_out=tuple(held),
        findings=findings,
        errors=errors,
        misses=misses,
    )


def _finding(check: _Checker, f: Any, i: int, carriers: tuple[int, ...], alpha: float) -> Finding:
    if not isinstance(f, dict):
        check.fail(f"finding {i}", "", "a table")
    where = f"finding {f.get('id', i)}: "
    check.keys(f, _FINDING, where)
    kind = check.string(f, "kind", where)
    if kind not in _TESTS:
        check.fail(f"{where}kind", repr(kind), "pair or omnibus")
    metric = check.string(f, "metric", where)
    if metric not in DEFAULT_METRICS:
        check.fail(f"{where}metric", repr(metric), f"one of {', '.join(DEFAULT_METRICS)}")
    direction = check.string(f, "direction", where)
    shapes = [*_OMNIBUS_SHAPES, *(f"{t} at {c}" for t in ("peaks", "dips") for c in carriers[1:-1])]
    allowed = PAIR_DIRECTIONS if kind == "pair" else tuple(shapes)
    if direction not in allowed:
        check.fail(f"{where}direction", repr(direction), f"one of {', '.join(allowed)}")
    p = check.p(f, "p", where)
    test = check.string(f, "test", where)
    if test not in _TESTS[kind]:
        check.fail(f"{where}test", repr(test), f"one of {', '.join(_TESTS[kind])}")
    table = check.table(f, "table", where)
    keys = _TESTS[kind]  # test name -> its cell in the row
    check.keys(table, tuple(keys.values()), f"{where}table.")
    cells = {k: check.p(table, k, f"{where}table.", starred=True) for k in keys.values()}
    # The report applied the parametric test unless its cell is marked *.
    parametric = next(iter(keys.values()))
    marked = str(table[parametric]).endswith("*")
    if (keys[test] == parametric) == marked:
        check.fail(f"{where}test", repr(test), "the test not marked * in its table row")
    if cells[keys[test]] != p:
        check.fail(f"{where}p", repr(p.text), f"its table's {test} cell {table[keys[test]]!r}")
    if p.significant(alpha) == (direction == "none"):
        want = "a direction" if p.significant(alpha) else "direction none"
        check.fail(f"{where}direction", repr(direction), f"{want} for p {p.text}")
    common: dict[str, Any] = {
        "id": check.string(f, "id", where),
        "metric": metric,
        "kind": kind,
        "direction": direction,
        "claim": check.string(f, "claim", where),
        "p": p,
        "test": test,
        "table": {k: str(v) for k, v in table.items()},
        "section": check.string(f, "section", where),
        "source": check.string(f, "source", where),
        "quote": str(f.get("quote", "")),
        "note": str(f.get("note", "")),
    }
    if kind == "pair":
        a, b = check.string(f, "a", where), check.string(f, "b", where)
        if a == b:
            check.fail(f"{where}b", repr(b), "a strategy other than a")
        return Finding(**common, carriers=check.whole(f, "carriers", where), a=a, b=b)
    return Finding(**common, strategy=check.string(f, "strategy", where))


def _errors(check: _Checker, e: Any, i: int) -> ErrorTable:
    where = f"errors {i}: "
    if not isinstance(e, dict):
        check.fail(f"errors {i}", "", "a table")
    check.keys(e, ("table", "carriers", "strategies", "counts"), where)
    strategies = tuple(check.strings(e, "strategies", where))
    counts = check.table(e, "counts", where)
    missing = [c for c in CATEGORIES if c not in counts]
    if missing:
        check.fail(f"{where}counts", repr(missing[0]), "a row for every category")
    check.keys(counts, CATEGORIES, f"{where}counts.")
    rows: dict[str, tuple[int | None, ...]] = {}
    for category in CATEGORIES:
        cells = counts[category]
        ok = isinstance(cells, list) and len(cells) == len(strategies)
        if not ok or not all(c == "-" or (_is_int(c) and c >= 0) for c in cells):
            check.fail(
                f"{where}counts.{category}",
                repr(cells),
                f"{len(strategies)} counts (0 or more, or '-'), one per strategy",
            )
        rows[category] = tuple(None if c == "-" else int(c) for c in cells)
    name, carriers = check.string(e, "table", where), check.whole(e, "carriers", where)
    return ErrorTable(name, carriers, strategies, rows)


def _miss(check: _Checker, m: Any, i: int, strategies: tuple[str, ...]) -> Miss:
    where = f"miss {i}: "
    if not isinstance(m, dict):
        check.fail(f"miss {i}", "", "a table with category and why")
    check.keys(m, ("category", "strategies", "carriers", "why"), where)
    category = check.string(m, "category", where)
    if category not in CATEGORIES:
        check.fail(f"{where}category", repr(category), f"one of {', '.join(CATEGORIES)}")
    named = tuple(check.strings(m, "strategies", where)) if "strategies" in m else ()
    for strategy in named:
        if strategy not in strategies:
            check.fail(f"{where}strategies", repr(strategy), f"one of {', '.join(strategies)}")
    carriers = tuple(check.wholes(m, "carriers", where)) if "carriers" in m else ()
    return Miss(category, check.string(m, "why", where), named, carriers)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


class _Checker:
    """Field checks that fail as one line: file, field, value and what was expected."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, field: str, value: str, expected: str) -> NoReturn:
        got = f" = {value}" if value else ""
        raise ReportError(f"{self.path}: {field}{got}: expected {expected}")

    def keys(self, data: dict[str, Any], known: tuple[str, ...], where: str) -> None:
        for key in data:
            if key not in known:
                self.fail(f"{where}{key}", "", f"a known key ({', '.join(known)})")

    def table(self, data: dict[str, Any], key: str, where: str = "") -> dict[str, Any]:
        value = data.get(key)
        if not isinstance(value, dict):
            self.fail(f"{where}{key}", "" if value is None else repr(value), "a table")
        return value

    def string(self, data: dict[str, Any], key: str, where: str) -> str:
        value = data.get(key)
        if not isinstance(value, str) or not value:
            self.fail(f"{where}{key}", "" if value is None else repr(value), "a string")
        return str(value)

    def whole(self, data: dict[str, Any], key: str, where: str) -> int:
        value = data.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            self.fail(f"{where}{key}", "" if value is None else repr(value), "a whole number")
        return value

    def number(self, data: dict[str, Any], key: str, where: str) -> float:
        value = data.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(f"{where}{key}", "" if value is None else repr(value), "a number")
        return float(value)

    def strings(self, data: dict[str, Any], key: str, where: str) -> list[str]:
        value = data.get(key)
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            self.fail(f"{where}{key}", "" if value is None else repr(value), "a list of names")
        return list(value)

    def wholes(self, data: dict[str, Any], key: str, where: str) -> list[int]:
        value = data.get(key)
        if not isinstance(value, list) or not value or not all(_is_int(v) for v in value):
            self.fail(f"{where}{key}", "" if value is None else repr(value), "a list of counts")
        return sorted(value)

    def p(self, data: dict[str, Any], key: str, where: str, starred: bool = False) -> PValue:
        value = data.get(key)
        text = value.rstrip("*") if isinstance(value, str) and starred else value
        match = _P.match(text.strip()) if isinstance(text, str) else None
        if match is None:
            self.fail(
                f"{where}{key}",
                "" if value is None else repr(value),
                "a p-value as printed, 0.035 or < 0.001" + (" (* allowed)" if starred else ""),
            )
        return PValue(float(match.group(2)), match.group(1) is not None)

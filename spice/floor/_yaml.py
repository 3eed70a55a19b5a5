"""A strict parser for the flat YAML subset that ROS `map_server` map files use.

A map YAML is a handful of `key: value` lines; values are numbers, plain or
quoted strings, `true`/`false` and one-line `[a, b, c]` lists of numbers.
Anything else YAML allows (nesting, block lists, anchors, multi-line strings,
several documents) is refused with the line it was found on, rather than half
understood: PyYAML would be a whole dependency for seven keys.
"""

from __future__ import annotations

import re
from pathlib import Path

from spice.errors import ConfigError

__all__ = ["YamlValue", "parse_flat_yaml"]

YamlValue = str | int | float | bool | list[float]

_KEY = re.compile(r"^(?P<key>[A-Za-z_][A-Za-z0-9_]*)[ \t]*:(?:[ \t]+(?P<value>.*))?$")
_INT = re.compile(r"^[-+]?[0-9]+$")
_FLOAT = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$")
# Characters that start a YAML construct outside the subset when they open a plain value.
_INDICATORS = tuple("{}&*!|>%@`]")
_HINT = "map YAML must be flat 'key: value' lines"


def parse_flat_yaml(path: Path, text: str) -> dict[str, YamlValue]:
    """Parse `text` (the contents of `path`) into a dict of its keys.

    Raises ConfigError naming the file and line for anything outside the
    subset: indented or nested lines, block lists, duplicate keys, flow
    mappings, anchors, tags and multi-line values.
    """
    result: dict[str, YamlValue] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.rstrip()
        if not line or line.lstrip().startswith("#"):
            continue
        where = f"{path}:{number}"
        if line[0] in " \t":
            raise ConfigError(f"{where}: indented lines (nested YAML) are not supported; {_HINT}.")
        match = _KEY.match(line)
        if match is None:
            raise ConfigError(f"{where}: {line!r} is not a 'key: value' line; {_HINT}.")
        key, value = match["key"], match["value"]
        if key in result:
            raise ConfigError(f"{where}: key {key!r} appears twice; give each key once.")
        if value is None or not _strip_comment(value):
            raise ConfigError(f"{where}: {key}: has no value (nested mappings are not supported).")
        result[key] = _value(f"{where}: {key}", _strip_comment(value))
    return result


def _strip_comment(value: str) -> str:
    """`value` without a trailing ` # comment` (a `#` inside quotes is kept)."""
    if value.startswith("#"):
        return ""
    if value[:1] in "'\"":
        end = value.find(value[0], 1)
        if end > 0:
            rest = value[end + 1 :].strip()
            return value[: end + 1] if not rest or rest.startswith("#") else value
        return value
    cut = re.search(r"[ \t]#", value)
    return (value[: cut.start()] if cut else value).strip()


def _value(where: str, text: str) -> YamlValue:
    if text[0] in "'\"":
        if len(text) < 2 or text[-1] != text[0] or text[0] in text[1:-1]:
            raise ConfigError(f"{where}: {text!r} is not a one-line quoted string.")
        return text[1:-1]
    if text.startswith("["):
        return _list(where, text)
    if text.startswith(_INDICATORS) or text.startswith("- ") or text == "-":
        raise ConfigError(f"{where}: {text!r} uses YAML syntax outside the supported subset.")
    if text in ("true", "false"):
        return text == "true"
    if _INT.match(text):
        return int(text)
    if _FLOAT.match(text):
        return float(text)
    return text


def _list(where: str, text: str) -> list[float]:
    if not text.endswith("]") or "[" in text[1:] or "]" in text[:-1]:
        raise ConfigError(f"{where}: {text!r} is not a one-line list of numbers like [0, 0, 0].")
    items = [item.strip() for item in text[1:-1].split(",")]
    if items == [""]:
        return []
    numbers: list[float] = []
    for item in items:
        if not _FLOAT.match(item):
            raise ConfigError(f"{where}: list item {item!r} is not a number.")
        numbers.append(float(item))
    return numbers

"""The strict flat-YAML parser for map_server files."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.errors import ConfigError
from spice.floor._yaml import parse_flat_yaml

P = Path("m.yaml")


def test_map_server_file() -> None:
    text = (
        "# a comment\n"
        "image: 'my map.pgm'  # quoted, with a space\n"
        "mode: trinary\n"
        "resolution: 0.05\n"
        "origin: [-10.0, 2, 1e-3]\n"
        "negate: 0\n"
        "\n"
        "occupied_thresh: .65\n"
        'label: "a # inside quotes"\n'
        "flag: true\n"
    )
    assert parse_flat_yaml(P, text) == {
        "image": "my map.pgm",
        "mode": "trinary",
        "resolution": 0.05,
        "origin": [-10.0, 2.0, 0.001],
        "negate": 0,
        "occupied_thresh": 0.65,
        "label": "a # inside quotes",
        "flag": True,
    }


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("origin:\n  - 0\n  - 0\n", "m.yaml:1: origin: has no value"),
        ("a: 1\n  b: 2\n", "m.yaml:2: indented lines"),
        ("- 1\n", "m.yaml:1: '- 1' is not a 'key: value' line"),
        ("a: 1\na: 2\n", "m.yaml:2: key 'a' appears twice"),
        ("a: {b: 1}\n", "uses YAML syntax outside the supported subset"),
        ("a: &anchor 1\n", "uses YAML syntax outside the supported subset"),
        ("a: |\n", "uses YAML syntax outside the supported subset"),
        ("a: [1, [2]]\n", "is not a one-line list of numbers"),
        ("a: [1, b]\n", "list item 'b' is not a number"),
        ("a: 'open\n", "is not a one-line quoted string"),
        ("---\n", "is not a 'key: value' line"),
        ("a: # only a comment\n", "a: has no value"),
    ],
)
def test_outside_the_subset(text: str, expected: str) -> None:
    with pytest.raises(ConfigError, match=r"m\.yaml") as info:
        parse_flat_yaml(P, text)
    assert expected in str(info.value)

"""`--live [HOST:]PORT` and `--port`: loopback unless a host is given."""

from __future__ import annotations

import argparse

import pytest

from spice.cli._types import address, port


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("8765", ("127.0.0.1", 8765)),
        ("0", ("127.0.0.1", 0)),
        ("0.0.0.0:9000", ("0.0.0.0", 9000)),
        ("localhost:1", ("localhost", 1)),
        ("[::1]:8765", ("::1", 8765)),
    ],
)
def test_addresses(text: str, expected: tuple[str, int]) -> None:
    assert address(text) == expected


@pytest.mark.parametrize("text", ["", "x", "65536", "-1", ":8765", "::1:8765", "host:", "h:p"])
def test_bad_addresses(text: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError, match="is not"):
        address(text)


def test_port() -> None:
    assert port("65535") == 65535
    with pytest.raises(argparse.ArgumentTypeError, match=r"'1\.5' is not a port"):
        port("1.5")

"""DDS on loopback only, a domain of its own per test (xdist workers run side by side)."""

from __future__ import annotations

import itertools
import os

import pytest

_NEXT = itertools.count()


@pytest.fixture
def domain() -> int:
    """A DDS domain id no other test of this session uses at the same time."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw")
    # Workers take ids 40 apart from 100 up: domain ids run to 232.
    return 100 + 40 * (int(worker) % 3) + next(_NEXT) % 40

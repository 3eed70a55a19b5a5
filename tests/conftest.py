"""Test-wide settings: SPICE's local caches go to a temporary folder, not the user's."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest


@pytest.fixture(autouse=True, scope="session")
def _snapshot_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    # Subprocesses (the CLI tests) inherit it through the environment.
    before = os.environ.get("SPICE_CACHE_DIR")
    os.environ["SPICE_CACHE_DIR"] = str(tmp_path_factory.mktemp("spice-cache"))
    yield
    if before is None:
        os.environ.pop("SPICE_CACHE_DIR", None)
    else:
        os.environ["SPICE_CACHE_DIR"] = before

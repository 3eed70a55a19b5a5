"""Two recordings of one short run for `spice view`: with its viewer channels and without."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate

_CONFIG = RunConfig(strategy="stap", carriers=3, duration_s=8, seed=2)


@pytest.fixture(scope="session")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """18.5 s of stap with 3 carriers, with the viewer channels."""
    out = tmp_path_factory.mktemp("live") / "stap-3.mcap"
    simulate(_CONFIG, out)
    return out


@pytest.fixture(scope="session")
def recorded_bare(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same run written with --no-scene."""
    out = tmp_path_factory.mktemp("live") / "stap-3-bare.mcap"
    simulate(_CONFIG, out, scene=False)
    return out

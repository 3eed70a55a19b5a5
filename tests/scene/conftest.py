"""A 5-carrier fpsp-dq run with its viewer channels, shared by the scene tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate


@pytest.fixture(scope="session")
def fpsp_dq(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """60 s of fpsp-dq with 5 carriers (dynamic queue points, plans, contacts)."""
    out = tmp_path_factory.mktemp("scene") / "fpsp-dq-5.mcap"
    simulate(RunConfig(strategy="fpsp-dq", carriers=5, duration_s=60, seed=3), out)
    return out

"""Shared fixtures for the floor tests: the lab maps shipped in `fixtures/maps/`."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.floor import OccupancyMap, load_map

MAPS = Path(__file__).resolve().parents[2] / "fixtures" / "maps"


@pytest.fixture(scope="session")
def lab_map() -> OccupancyMap:
    """The 0.05 m lab map."""
    return load_map(MAPS / "a4_lab.yaml")


@pytest.fixture(scope="session")
def lab_grid_map() -> OccupancyMap:
    """The hand-made 0.5 m reference grid of the lab."""
    return load_map(MAPS / "a4_lab_grid.yaml")

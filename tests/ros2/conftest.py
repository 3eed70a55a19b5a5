"""Bags for the import tests, written once per session with `tests.ros2.bags`."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.ros2.bags import Fixture, write_bag


@pytest.fixture(scope="session")
def humble_bag(tmp_path_factory: pytest.TempPathFactory) -> Fixture:
    """A Humble-style sqlite3 bag of 11 minutes: longer than the report's 600 s window."""
    return write_bag(tmp_path_factory.mktemp("bags") / "humble", duration_s=660.0, seed=7)


@pytest.fixture(scope="session")
def short_bag(tmp_path_factory: pytest.TempPathFactory) -> Fixture:
    """A Humble-style sqlite3 bag of 150 s, for the tests that damage a copy of it."""
    return write_bag(tmp_path_factory.mktemp("bags") / "short", duration_s=150.0, seed=11)


@pytest.fixture(scope="session")
def mcap_bag(tmp_path_factory: pytest.TempPathFactory) -> Fixture:
    """An MCAP bag with embedded definitions and a topic of a type defined nowhere."""
    path = tmp_path_factory.mktemp("bags") / "mcap"
    return write_bag(path, storage="mcap", duration_s=150.0, seed=5, unknown_type=True)


@pytest.fixture
def copy_of(tmp_path: Path):  # type: ignore[no-untyped-def]
    """A fresh copy of a session bag, to damage."""

    def copy(fixture: Fixture) -> Path:
        target = tmp_path / fixture.path.name
        shutil.copytree(fixture.path, target)
        return target

    return copy

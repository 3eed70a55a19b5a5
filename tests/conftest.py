"""Test-wide settings: SPICE's local caches go to a temporary folder, not the user's;
runs start at one fixed instant; hypothesis keeps no deadline."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
from hypothesis import settings

# Speed is measured in bench/, not in tests; and the first call of a compiled kernel
# (numba, FPSP and the queue points) loads or compiles it, a second or more on a clean
# clone, which a per-example deadline would report as a failure.
settings.register_profile("spice", deadline=None)
settings.load_profile("spice")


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


#: The instant every run of the tests starts at (`spice.log.clock`): two runs of one config
#: are then byte for byte the same even when a second ticks between them, as the tests of
#: determinism, resuming and dask compare. `tests/log/test_clock.py` runs without it.
FIXED_START = "1798000000"


@pytest.fixture(autouse=True, scope="session")
def _fixed_start() -> Iterator[None]:
    # Subprocesses inherit it through the environment, as campaign workers do.
    before = os.environ.get("SOURCE_DATE_EPOCH")
    os.environ["SOURCE_DATE_EPOCH"] = FIXED_START
    yield
    if before is None:
        os.environ.pop("SOURCE_DATE_EPOCH", None)
    else:
        os.environ["SOURCE_DATE_EPOCH"] = before


#: Modules of whole-system tests: many 10-minute runs, campaigns, reports, calibrations,
#: parallel replays. `python3 dev.py quick` leaves them out (`-m "not slow"`) for the inner
#: loop; the README's test command and CI run everything.
SLOW_MODULES = frozenset(
    {
        "tests/analysis/test_export.py",
        "tests/calibrate/test_search.py",
        "tests/campaign/test_campaign.py",
        "tests/campaign/test_dask.py",
        "tests/campaign/test_resume.py",
        "tests/cli/test_events_follow.py",
        "tests/kernel/test_purity.py",
        "tests/live/test_live_run.py",
        "tests/live/test_view.py",
        "tests/log/test_roundtrip.py",
        "tests/report/test_report_degenerate.py",
        "tests/report/test_report_origin.py",
        "tests/report/test_report_protocol.py",
        "tests/report/test_report_render.py",
        "tests/report/test_render.py",
        "tests/report/test_report_heat.py",
        "tests/report/test_replication.py",
        "tests/report/test_report_cli.py",
        "tests/report/test_report_replication_files.py",
        "tests/report/test_stats.py",
        "tests/robots/test_live_run.py",
        "tests/ros2/test_export.py",
        "tests/ros2/test_fork_real.py",
        "tests/ros2/test_replan_real.py",
        "tests/ros2/test_roundtrip.py",
        "tests/runtime/test_fpsp_runs.py",
        "tests/runtime/test_lab_runs.py",
        "tests/runtime/test_replay.py",
        "tests/runtime/test_segments.py",
        "tests/runtime/test_strategy_contract.py",
        "tests/test_checks.py",
        "tests/test_profiles.py",
    }
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark every test of `SLOW_MODULES` `slow`."""
    root = config.rootpath
    for item in items:
        if item.path.relative_to(root).as_posix() in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)

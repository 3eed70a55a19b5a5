"""`--executor dask`: the same plan on a dask.distributed cluster, logs in the shared folder.

The cluster is a `LocalCluster` on loopback: two workers, one thread each, in this
process (`processes=False`), so the two runs in flight share one interpreter. Its
logs must be those of local processes byte for byte, apart from the values of the
wall-clock metadata fields (`created_at`, `wall_s`, both fixed width; see
`tests.campaign._compare.log_identity`).
"""

from __future__ import annotations

import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from spice.campaign import CampaignError, load_plan, run_campaign
from spice.cli import main
from spice.errors import UsageError
from tests.campaign._compare import log_identities

distributed = pytest.importorskip("distributed")

PLAN = """
name = "on-dask"
duration_s = 20
repetitions = 1
base_seed = 3

[factors]
strategy = ["fpsp-sq", "fpsp-dq", "stap"]
carriers = [3, 4]
"""


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",  # a real connection on loopback, not in-process calls
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        yield cluster.scheduler_address


def write(tmp_path: Path, text: str = PLAN) -> Path:
    path = tmp_path / "plan.toml"
    path.write_text(text)
    return path


def test_dask_logs_are_the_local_logs_and_resume_the_same(tmp_path: Path, scheduler: str) -> None:
    plan = load_plan(write(tmp_path))
    on_dask = run_campaign(
        plan, tmp_path / "dask", progress=False, executor="dask", scheduler=scheduler
    )
    assert len(on_dask.ran) == len(plan.runs) == 6
    assert set(on_dask.run_wall_s) == {run.file_name for run in plan.runs}
    assert on_dask.ingest is not None and len(on_dask.ingest.added) == 6
    local = run_campaign(plan, tmp_path / "local", jobs=1, progress=False)
    assert len(local.ran) == 6
    assert log_identities(tmp_path / "dask") == log_identities(tmp_path / "local")
    assert not list((tmp_path / "dask").glob(".*"))  # no temporary or probe files left

    # Resume works the same: a log cut short is the only run resubmitted.
    victim = tmp_path / "dask" / plan.runs[2].file_name
    victim.write_bytes(victim.read_bytes()[:5000])
    again = run_campaign(
        plan, tmp_path / "dask", progress=False, executor="dask", scheduler=scheduler
    )
    assert again.ran == [victim] and len(again.skipped) == 5
    assert log_identities(tmp_path / "dask") == log_identities(tmp_path / "local")


def test_cli_runs_on_dask(
    tmp_path: Path, scheduler: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cli"
    args = ["campaign", str(write(tmp_path)), "--reps", "1", "--duration", "10", "-o", str(out)]
    assert main([*args, "--executor", "dask", "--scheduler", scheduler, "--no-progress"]) == 0
    assert "6 runs, 6 simulated" in capsys.readouterr().out
    assert (out / "runs.duckdb").is_file()


def test_a_failed_run_on_a_worker_is_named(tmp_path: Path, scheduler: str) -> None:
    text = PLAN.replace("duration_s = 20", 'duration_s = 20\nscenario = "/no/such/floor.toml"')
    plan = load_plan(write(tmp_path, text))
    with pytest.raises(CampaignError) as err:
        run_campaign(plan, tmp_path / "out", progress=False, executor="dask", scheduler=scheduler)
    message = str(err.value)
    assert "\n" not in message
    assert any(f"run {run.file_name} failed on the dask cluster" in message for run in plan.runs)
    assert "/no/such/floor.toml" in message and scheduler in message


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_an_unreachable_scheduler_is_one_line_with_the_address(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"
    plan = load_plan(write(tmp_path))
    with pytest.raises(CampaignError) as err:
        run_campaign(
            plan, tmp_path / "out", executor="dask", scheduler=address, connect_timeout_s=0.5
        )
    assert "\n" not in str(err.value) and f"--scheduler {address}: cannot reach" in str(err.value)
    args = ["campaign", str(write(tmp_path)), "-o", str(tmp_path / "o"), "--no-progress"]
    assert main([*args, "--executor", "dask", "--scheduler", "nowhere"]) == 2
    stderr = capsys.readouterr().err
    assert stderr.count("\n") == 1 and "--scheduler nowhere: cannot reach" in stderr


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--executor", "dask"], "needs --scheduler"),
        (["--scheduler", "tcp://127.0.0.1:8786"], "only with --executor dask"),
        (["--executor", "dask", "--scheduler", "tcp://h:1", "--jobs", "2"], "--jobs 2"),
        (["--jobs", "0"], "--jobs 0"),
    ],
)
def test_executor_options_that_do_not_fit_are_one_line_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], named: str
) -> None:
    args = ["campaign", str(write(tmp_path)), "-o", str(tmp_path / "o"), "--no-progress"]
    assert main([*args, *extra]) == 2
    stderr = capsys.readouterr().err
    assert stderr.count("\n") == 1 and named in stderr
    with pytest.raises(UsageError):
        run_campaign(load_plan(write(tmp_path)), tmp_path / "o", jobs=0)


WITHOUT_DASK = """
import sys
sys.modules["distributed"] = None  # as if not installed: importing it raises ImportError
from spice.cli import main
plan, out = sys.argv[1:]
args = ["campaign", plan, "--reps", "1", "--duration", "5", "--no-progress", "-o"]
assert main([*args, out + "/local"]) == 0
assert "dask" not in sys.modules, "a local campaign imported dask"
sys.exit(main([*args, out + "/dask", "--executor", "dask", "--scheduler", "tcp://127.0.0.1:1"]))
"""


def test_without_dask_installed(tmp_path: Path) -> None:
    """A local campaign never imports dask; `--executor dask` says how to install it."""
    argv = [sys.executable, "-c", WITHOUT_DASK, str(write(tmp_path)), str(tmp_path)]
    proc = subprocess.run(argv, capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1
    assert proc.stderr.startswith("spice: error: --executor dask needs dask.distributed: pip")
    assert "spice[dask]" in proc.stderr

"""The robot commands refuse bad input in one line (exit 2), before touching DDS or a log;
the plant's commands stay within the PolyBot's limits."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from spice.robots.plant import limited
from spice.sim.kinematics import POLYBOT
from tests.cli.test_cli import spice


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["run", "--fleet", "ros2", "--carriers", "2", "--robots", "a,b,c"], "--robots"),
        (["run", "--fleet", "ros2", "--robots", "a,a"], "named twice"),
        (["run", "--fleet", "ros2", "--robots", "polybot-1"], "not a ROS name"),
        (["run", "--fleet", "ros2", "--domain", "300"], "--domain 300"),
        (["run", "--fleet", "ros2", "--period-ms", "5"], "--period-ms 5"),
        (["run", "--fleet", "ros2", "--live", "8765"], "--live"),
        (["robots", "serve", "--carriers", "2", "--only", "polybot09"], "--only"),
        (["robots", "serve", "--domain", "-1"], "--domain -1"),
    ],
)
def test_bad_robot_arguments_are_one_line(tmp_path: Path, args: list[str], field: str) -> None:
    out = tmp_path / "x.mcap"
    result = spice(*args, *(["-o", str(out)] if args[0] == "run" else []))
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in result.stderr
    assert not out.exists()


@given(
    st.tuples(st.floats(-0.4, 0.4), st.floats(-1.56, 1.56)),
    st.floats(-10, 10),
    st.floats(-10, 10),
)
def test_commands_stay_within_the_polybots_speeds_and_accelerations(
    last: tuple[float, float], v: float, omega: float
) -> None:
    dt = 0.02
    got_v, got_w = limited(last, v, omega, dt, POLYBOT)
    assert abs(got_v) <= POLYBOT.v_max and abs(got_w) <= POLYBOT.omega_max
    assert abs(got_v - last[0]) <= POLYBOT.a_max * dt + 1e-12
    assert abs(got_w - last[1]) <= POLYBOT.alpha_max * dt + 1e-12
    # Where the limits allow the command, it goes out as asked.
    if abs(v - last[0]) <= POLYBOT.a_max * dt and abs(v) <= POLYBOT.v_max:
        assert got_v == v


def test_a_robot_never_heard_from_is_said(domain: int, tmp_path: Path) -> None:
    out = tmp_path / "alone.mcap"
    result = spice("run", "--fleet", "ros2", "--carriers", "2", "--duration", "6",
                   "--domain", str(domain), "--interface", "lo", "-o", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "no pose yet from polybot01, polybot02" in result.stderr
    assert "2 of 2 robots never sent a pose" in result.stderr
    assert "0 commands sent" in result.stdout

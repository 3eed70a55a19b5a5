"""The report's metrics from hand-made runs with answers worked out by hand.

`RICH` is a 700 s run; the default window (the last 600 s) is [100 s, 700 s].
Each group of events below says what it contributes to which metric.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from spice.analysis import CarrierCounts, Metrics, compute_metrics, metrics_of_log
from spice.cli import main
from spice.errors import UsageError
from spice.events import (
    CarrierArrived,
    CarrierCalled,
    Contact,
    Event,
    Heartbeat,
    Pose,
    Registered,
    RunEnded,
    RunStarted,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
)
from spice.log import LogWriter, read_events

S = 1_000_000_000


def ns(s: float) -> int:
    return round(s * S)


def started() -> RunStarted:
    return RunStarted(
        t_ns=0,
        source="runtime",
        run_id="hand-made",
        scenario="test",
        floor="lab",
        strategy="nearest",
        queues="single",
        allocator="fifo",
        carriers=3,
        seed=1,
        duration_ns=ns(700),
        config="{}",
    )


def state(t: float, source: str, old: str, new: str) -> StateChanged:
    return StateChanged(t_ns=ns(t), source=source, old=old, new=new)


def assigned(t: float, carrier: str, task: int) -> TaskAssigned:
    return TaskAssigned(
        t_ns=ns(t), source="allocator", carrier=carrier, task_id=task, variant="a", stages=()
    )


def completed(t: float, carrier: str, task: int) -> TaskCompleted:
    return TaskCompleted(
        t_ns=ns(t), source=carrier, carrier=carrier, task_id=task, variant="a", steps=()
    )


def called(t: float, carrier: str, ws: str) -> CarrierCalled:
    return CarrierCalled(t_ns=ns(t), source=ws, carrier=carrier, workstation=ws)


def arrived(t: float, carrier: str, ws: str, at: str = "exit") -> CarrierArrived:
    return CarrierArrived(t_ns=ns(t), source=carrier, carrier=carrier, workstation=ws, at=at)


def contact(t: float, a: str, b: str) -> Contact:
    return Contact(
        t_ns=ns(t), source="sim", a=a, b=b, relative_speed=0.1, a_can_escape=True, b_can_escape=True
    )


def registered(agent: str, kind: str) -> Registered:
    return Registered(t_ns=0, source="swarm", agent=agent, kind=kind)


def run(*events: Event, end: float | None = 700.0) -> list[Event]:
    """A run in log order: RunStarted, the events by time (ties as given), RunEnded at `end`."""
    body = sorted(events, key=lambda e: e.t_ns)
    return [
        started(),
        *body,
        *([] if end is None else [RunEnded(t_ns=ns(end), source="runtime", reason="completed")]),
    ]


TASKS = [
    assigned(20, "c1", 1), completed(50, "c1", 1),  # outside the window
    assigned(60, "c1", 2), completed(150, "c1", 2),  # 90 s, assigned before the window
    assigned(600, "c2", 7), completed(650, "c2", 7),  # 50 s
    completed(660, "c2", 8),  # no assignment: counted, not timed
]  # fmt: skip
CYCLES = [
    called(40, "c1", "ws_a"), arrived(70, "c1", "ws_a"),  # outside the window
    called(80, "c1", "ws_a"), arrived(100, "c1", "ws_a", "processing"),
    arrived(130, "c1", "ws_a"),  # 50 s, called before the window
    called(500, "c2", "ws_b"), called(520, "c2", "ws_b"), arrived(560, "c2", "ws_b"),  # 40 s
    arrived(570, "c2", "ws_a"),  # never called to ws_a: no cycle
]  # fmt: skip
WORKSTATIONS = [
    registered("ws_a", "lid"), registered("ws_b", "drill"), registered("c1", "carrier"),
    # ws_a busy [50, 250] and [600, 700]: 150 + 100 s of the window's 600 s
    state(0, "ws_a", "STARTUP", "READY_FOR_ROBOT"),
    state(50, "ws_a", "READY_FOR_ROBOT", "ROBOT_ENTERING"),
    state(120, "ws_a", "ROBOT_ENTERING", "PROCESSING"),
    state(200, "ws_a", "PROCESSING", "ROBOT_EXITING"),
    state(250, "ws_a", "ROBOT_EXITING", "READY_FOR_ROBOT"),
    state(600, "ws_a", "READY_FOR_ROBOT", "ROBOT_ENTERING"),
    # ws_b registered, no state: STARTUP throughout, 0 %
    # ws_c not registered, known by its states: busy [400, 460], 10 %
    state(0, "ws_c", "STARTUP", "READY_FOR_ROBOT"),
    state(400, "ws_c", "READY_FOR_ROBOT", "ROBOT_ENTERING"),
    state(460, "ws_c", "ROBOT_ENTERING", "READY_FOR_ROBOT"),
]  # fmt: skip
CARRIERS = [
    state(0, "c1", "STARTUP", "READY_FOR_TASK"),
    state(50, "c1", "REGISTER_WORK", "ENQUEUED"), state(80, "c1", "ENQUEUED", "ENTER_WORKSTATION"),
    state(90, "c1", "REGISTER_WORK", "ENQUEUED"), state(110, "c1", "ENQUEUED", "PROCESSING"),
    state(470, "c2", "REGISTER_WORK", "ENQUEUED"), state(500, "c2", "ENQUEUED", "PROCESSING"),
    state(690, "c2", "REGISTER_WORK", "ENQUEUED"),  # still open at the end: not counted
    # c3's errors: at 95 outside, ERROR -> ERROR is no transition into ERROR
    state(95, "c3", "READY_FOR_TASK", "ERROR"), state(200, "c3", "ERROR", "ERROR"),
    state(300, "c3", "ERROR", "STARTUP"), state(310, "c3", "STARTUP", "ERROR"),
]  # fmt: skip
CONTACTS = [contact(30, "c1", "c2"), contact(300, "c1", "wall"), contact(699, "c2", "ws_a")]
ABORTS = [  # one outside the window, two in it (c3's ERROR, a carrier written off)
    TaskAborted(t_ns=ns(95), source="c3", carrier="c3", task_id=3, variant="v", reason="e"),
    TaskAborted(t_ns=ns(310), source="c3", carrier="c3", task_id=4, variant="v", reason="e"),
    TaskAborted(t_ns=ns(400), source="task_allocator", carrier="c2", task_id=5, variant="v",
                reason="carrier lost: no heartbeat for 10.0 s"),
]  # fmt: skip
RICH = run(*TASKS, *CYCLES, *WORKSTATIONS, *CARRIERS, *CONTACTS, *ABORTS)


def test_the_last_600_s_of_a_run() -> None:
    m = compute_metrics(RICH)
    assert m.window_s == (100.0, 700.0)
    assert m.tasks_completed == 3
    assert m.mean_task_time_s == pytest.approx((90 + 50) / 2)
    assert m.mean_cycle_time_s == pytest.approx((50 + 40) / 2)
    assert m.per_workstation == pytest.approx({"ws_a": 250 / 6, "ws_b": 0.0, "ws_c": 10.0})
    assert m.mean_occupancy_pct == pytest.approx((250 / 6 + 0 + 10) / 3)
    assert m.mean_enqueued_time_s == pytest.approx((20 + 30) / 2)
    assert (m.contacts, m.errors, m.tasks_aborted) == (2, 1, 2)
    assert m.per_carrier == {
        "c1": CarrierCounts(tasks_completed=1, cycles=1, enqueued=1, contacts=1),
        "c2": CarrierCounts(tasks_completed=2, cycles=1, enqueued=1, contacts=1),
        "c3": CarrierCounts(errors=1),
    }


@pytest.mark.parametrize("last_s", [None, 700.0, 1e6, math.inf])
def test_the_whole_run(last_s: float | None) -> None:
    m = compute_metrics(RICH, last_s=last_s)
    assert m.window_s == (0.0, 700.0)
    assert m.tasks_completed == 4
    assert m.mean_task_time_s == pytest.approx((30 + 90 + 50) / 3)
    assert m.mean_cycle_time_s == pytest.approx((30 + 50 + 40) / 3)
    assert m.per_workstation == pytest.approx({"ws_a": 300 / 7, "ws_b": 0.0, "ws_c": 60 / 7})
    assert m.mean_enqueued_time_s == pytest.approx((30 + 20 + 30) / 3)
    assert (m.contacts, m.errors, m.tasks_aborted) == (3, 2, 3)


def test_an_interval_crossing_the_window_start_counts_only_its_part_inside() -> None:
    events = run(state(0, "ws", "STARTUP", "READY_FOR_ROBOT"), state(5, "ws", "x", "PROCESSING"))
    assert compute_metrics(events, last_s=4).per_workstation == {"ws": 100.0}  # [696, 700]
    events = run(state(10, "ws", "STARTUP", "ROBOT_ENTERING"), state(20, "ws", "x", "STARTUP"))
    m = compute_metrics(events, last_s=685)  # [15, 700]: 5 s of [10, 20] inside
    assert m.per_workstation == {"ws": pytest.approx(5 / 685 * 100)}


def test_both_ends_of_the_window_are_included() -> None:
    events = run(assigned(0, "c", 1), completed(100, "c", 1), contact(700, "c", "wall"))
    m = compute_metrics(events)
    assert (m.tasks_completed, m.mean_task_time_s, m.contacts) == (1, 100.0, 1)
    assert compute_metrics(events, last_s=599.5).tasks_completed == 0


def test_no_tasks_gives_none_not_zero() -> None:
    m = compute_metrics(run(state(0, "c1", "STARTUP", "READY_FOR_TASK")))
    assert m.tasks_completed == 0
    assert m.mean_task_time_s is m.mean_cycle_time_s is m.mean_enqueued_time_s is None
    assert m.mean_occupancy_pct is None  # no workstation
    assert m.to_json()["mean_task_time_s"] is None


def test_no_events_at_all() -> None:
    m = compute_metrics([])
    assert m.window_s == (0.0, 0.0) and m.tasks_completed == 0 and m.mean_occupancy_pct is None


def test_without_run_ended_the_window_ends_at_the_last_event_of_any_topic() -> None:
    events = [
        *run(*TASKS, end=None),
        Pose(t_ns=ns(750), source="sim", carrier="c1", x=0, y=0, theta=0),
    ]
    m = compute_metrics(events)
    assert m.window_s == (150.0, 750.0)
    assert (m.tasks_completed, m.mean_task_time_s) == (3, 70.0)


def test_events_after_run_ended_count_nowhere() -> None:
    events = [*RICH, completed(705, "c1", 2), contact(710, "c1", "c2")]
    assert compute_metrics(events) == compute_metrics(RICH)


@pytest.mark.parametrize("last_s", [0.0, -1.0, math.nan])
def test_a_window_of_no_length_is_refused(last_s: float) -> None:
    with pytest.raises(UsageError, match="give seconds above 0"):
        compute_metrics(RICH, last_s=last_s)


NOISE = st.lists(
    st.tuples(
        st.integers(0, ns(700)),
        st.integers(0, len(RICH)),
        st.sampled_from(["pose", "heartbeat"]),
        st.sampled_from(["c1", "c2", "ws_a", "runtime"]),
    ),
    max_size=80,
)


def interleave(base: list[Event], noise: list[tuple[int, int, str, str]]) -> list[Event]:
    """`base` with Pose and Heartbeat events slipped in at any place, even between equal times."""
    cap = base[-1].t_ns
    keyed: list[tuple[tuple[int, int], Event]] = [
        ((e.t_ns, 2 * i + 1), e) for i, e in enumerate(base)
    ]
    for t, slot, kind, source in noise:
        t = min(t, cap)
        extra: Event = (
            Pose(t_ns=t, source="sim", carrier=source, x=1.0, y=2.0, theta=0.0)
            if kind == "pose"
            else Heartbeat(t_ns=t, source=source)
        )
        keyed.append(((t, 2 * slot), extra))
    return [e for _, e in sorted(keyed, key=lambda pair: pair[0])]


@given(
    noise=NOISE,
    last_s=st.one_of(st.none(), st.floats(0.001, 2000.0), st.sampled_from([600.0, 150.0])),
    ended=st.booleans(),
)
def test_unrelated_events_change_nothing(
    noise: list[tuple[int, int, str, str]], last_s: float | None, ended: bool
) -> None:
    base = RICH if ended else RICH[:-1]
    assert compute_metrics(interleave(base, noise), last_s) == compute_metrics(base, last_s)


# -- the log and the command ---------------------------------------------------


def write(path: Path, events: list[Event]) -> Path:
    with LogWriter(path, flush_wall_s=None, flush_run_ns=ns(50)) as log:
        log.write_all(events)
    return path


def test_a_log_gives_the_same_metrics_as_its_events(tmp_path: Path) -> None:
    events = interleave(RICH, [(ns(t), 0, "pose", "c1") for t in range(0, 701, 7)])
    path = write(tmp_path / "run.mcap", events)
    assert metrics_of_log(path) == compute_metrics(read_events(path)) == compute_metrics(RICH)


def json_of(m: Metrics) -> object:
    return json.loads(json.dumps(m.to_json()))


def test_metrics_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path / "run.mcap", RICH)
    assert main(["metrics", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    got = json.loads(out)
    assert list(got)[:8] == [
        "tasks_completed", "mean_task_time_s", "mean_cycle_time_s", "mean_occupancy_pct",
        "mean_enqueued_time_s", "contacts", "errors", "tasks_aborted",
    ]  # fmt: skip
    assert list(got)[8:] == ["window_s", "per_workstation"]
    assert got == json_of(compute_metrics(RICH)) and err == ""
    assert (got["tasks_completed"], got["mean_task_time_s"]) == (3, 70.0)
    assert main(["metrics", str(path), "--json", "--last", "0"]) == 0
    assert json.loads(capsys.readouterr().out) == json_of(compute_metrics(RICH, last_s=None))


def test_metrics_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path / "run.mcap", run(registered("ws_a", "lid")))
    assert main(["metrics", str(path), "--last", "100"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["window", "600.000", "s", "to", "700.000", "s", "(100.000", "s)"]
    assert lines[1].split() == ["tasks", "completed", "0"]
    assert lines[2].split() == ["mean", "task", "time", "none"]
    assert lines[4].split() == ["mean", "occupancy", "0.00", "%"]
    assert lines[-1].split() == ["ws_a", "0.00", "%"]
    rows = [line for line in lines if line != "occupancy per workstation"]
    assert len({line.rindex(re.split(" {2,}", line)[-1]) for line in rows}) == 1  # aligned


def test_a_crashed_run_gives_the_metrics_of_its_readable_part(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    events = [*RICH[:-1], Pose(t_ns=ns(705), source="sim", carrier="c1", x=0, y=0, theta=0)]
    cut = tmp_path / "crashed.mcap"
    with LogWriter(tmp_path / "run.mcap", flush_wall_s=None, flush_run_ns=ns(50)) as log:
        log.write_all(events)
        log.flush()
        cut.write_bytes(log.path.read_bytes())  # what a killed writer leaves: no summary
    assert main(["metrics", str(cut), "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out) == json_of(compute_metrics(events))
    assert json.loads(out)["window_s"] == [105.0, 705.0]
    assert "was not closed cleanly" in err and "readable part, up to 705.000 s" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{missing}"], "missing.mcap: no such file"),
        (["{text}"], "not an MCAP file"),
        (["{log}", "--last", "-1"], "--last -1: expected seconds of 0 or more"),
        (["{log}", "--last", "nan"], "argument --last: 'nan'"),
    ],
)
def test_errors_are_one_line_with_exit_code_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    names = {"missing": tmp_path / "missing.mcap", "text": tmp_path / "notes.txt"}
    names["text"].write_text("not a log\n")
    names["log"] = write(tmp_path / "run.mcap", RICH)
    assert main(["metrics", *(a.format(**names) for a in args)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.splitlines()) == 1 and err.startswith("spice: error: ") and message in err

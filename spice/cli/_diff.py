"""`spice diff A.mcap B.mcap`: two runs side by side: metrics, first divergent decision, fork."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING, Any

import msgspec

from spice.cli._types import seconds

if TYPE_CHECKING:
    from spice.runtime.recording import Recording

__all__ = ["first_divergence", "register"]

_KEYS = (
    "tasks_completed",
    "mean_task_time_s",
    "mean_cycle_time_s",
    "mean_occupancy_pct",
    "mean_enqueued_time_s",
    "contacts",
    "errors",
    "tasks_aborted",
)


def register(commands: Any) -> None:
    """Add the `diff` subcommand."""
    parser = commands.add_parser("diff", help="compare two runs")
    parser.add_argument("a", help="a run log")
    parser.add_argument("b", help="another run log")
    parser.add_argument("--last", type=seconds, default=600.0, metavar="S", help="metrics window")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_run)


def first_divergence(a: Recording, b: Recording) -> tuple[int, Any, Any] | None:
    """The index and events where two runs' decisions first differ, or None.

    Against a real run (an imported recording, or a counterfactual forked from one) every
    event but the header counts: a recording has no decisions of its own to set apart
    from its inputs, and a fork keeps its history verbatim."""
    if _real(a) or _real(b):
        da, db = list(a.events[1:]), list(b.events[1:])
    else:
        da = [e for e in a.events if not a.is_input(e)]
        db = [e for e in b.events if not b.is_input(e)]
    for i, (x, y) in enumerate(zip(da, db, strict=False)):
        if x != y:
            return i, x, y
    if len(da) != len(db):
        i = min(len(da), len(db))
        return i, da[i] if i < len(da) else None, db[i] if i < len(db) else None
    return None


def _run(args: argparse.Namespace) -> int:
    from spice.analysis import metrics_of_log
    from spice.runtime.recording import load_recording

    last = None if args.last == 0 else args.last
    ma, mb = (metrics_of_log(p, last_s=last).to_json() for p in (args.a, args.b))
    ra, rb = load_recording(args.a), load_recording(args.b)
    divergence = first_divergence(ra, rb)
    fork = rb.run.fork_ns if rb.run.fork_ns is not None else ra.run.fork_ns
    rows = [{"metric": k, "a": ma[k], "b": mb[k], "delta": _delta(ma[k], mb[k])} for k in _KEYS]
    result: dict[str, Any] = {
        "a": str(args.a),
        "b": str(args.b),
        "metrics": rows,
        "fork_s": None if fork is None else fork / 1e9,
        "moved": {"a": _moves(ra), "b": _moves(rb)},
        "first_divergence": None
        if divergence is None
        else {
            "decision": divergence[0],
            "t_s": (divergence[1] or divergence[2]).t_ns / 1e9,
            "a": None if divergence[1] is None else msgspec.to_builtins(divergence[1]),
            "b": None if divergence[2] is None else msgspec.to_builtins(divergence[2]),
        },
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{'metric':<22}{'A':>14}{'B':>14}{'B - A':>14}")
    for row in rows:
        print(
            f"{row['metric']:<22}{_fmt(row['a']):>14}{_fmt(row['b']):>14}{_fmt(row['delta']):>14}"
        )
    if result["fork_s"] is not None:
        print(f"forked at {result['fork_s']:.1f} s")
    for side in ("a", "b"):
        for m in result["moved"][side]:
            print(f"{side.upper()} moved {m['carrier']} at {m['t_s']:.1f} s to fit: {m['detail']}")
    d = result["first_divergence"]
    if d is None:
        print("decisions: identical")
    else:
        print(f"first divergent decision: #{d['decision']} at {d['t_s']:.1f} s")
        print(f"  A: {json.dumps(d['a'])}")
        print(f"  B: {json.dumps(d['b'])}")
    return 0


def _real(r: Recording) -> bool:
    return r.run.run_origin(r.path) == "real" or r.run.parent_origin == "real"


def _moves(r: Recording) -> list[dict[str, Any]]:
    """The poses `r` moved to fit its strategy (at a fork or a join): carrier, time, why."""
    from spice.events import FaultInjected
    from spice.runtime.real_fork import MOVED

    return [
        {"carrier": e.target, "t_s": e.t_ns / 1e9, "detail": e.detail}
        for e in r.events
        if isinstance(e, FaultInjected) and e.kind == MOVED
    ]


def _delta(a: Any, b: Any) -> Any:
    return None if a is None or b is None else b - a


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    return f"{value:.3f}" if isinstance(value, float) else str(value)

"""Contact anatomy: what the carriers were doing when two of them touched.

    .venv/bin/python bench/contact_anatomy.py RUN.mcap [RUN.mcap ...] [--list]

For every `Contact` between two carriers: where each one saw the other
(bearing from its heading, degrees; 0 = dead ahead), whether it was driving,
whether its planner had told it to wait (its last answer a `PlanFailed`) and
whether it was on a straight-line leg into or out of a workstation; then how
the contact ended (the pair apart again by itself, or a rescue), and how soon
the same pair touched again. Prints the counts of each kind, so the cause of
the collisions is measured rather than guessed; `--list` prints every contact.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from pathlib import Path

from spice.events import (
    Contact,
    Event,
    FaultInjected,
    GoalSet,
    PlanEmitted,
    PlanFailed,
    Pose,
)
from spice.log import LogReader

_APART = 2 * 0.22 + 0.05
_TOPICS = ["/fleet/pose", "/sim/contact", "/traffic/plan", "/traffic/plan_failed"]
_TOPICS += ["/faults/injected", "/traffic/goal"]


def _bearing(p: Pose, q: Pose) -> float:
    """Degrees from p's heading to the direction of q, in [0, 180]."""
    a = math.atan2(q.y - p.y, q.x - p.x) - p.theta
    return abs(math.degrees(math.atan2(math.sin(a), math.cos(a))))


def _sector(bearing: float) -> str:
    return "ahead" if bearing < 35 else "side" if bearing < 110 else "behind"


def anatomy(path: Path, listing: bool) -> Counter[str]:
    """The counts of the kinds of contact in one log."""
    counts: Counter[str] = Counter()
    pose: dict[str, Pose] = {}
    history: dict[str, list[Pose]] = {}  # the last second of poses, oldest first
    answer: dict[str, str] = {}  # carrier -> last planner answer ("plan", "wait", "straight")
    purpose: dict[str, str] = {}
    open_: dict[frozenset[str], tuple[int, bool]] = {}  # pair -> (t, fatal)
    last_end: dict[frozenset[str], int] = {}
    with LogReader(path) as log:
        for e in log.events(_TOPICS):
            _fold(e, pose, answer, purpose)
            if isinstance(e, Pose) and e.source == "sim":
                history.setdefault(e.carrier, []).append(e)
                del history[e.carrier][:-11]
            if isinstance(e, Pose):
                _maybe_end(e, pose, open_, last_end, counts)
            elif isinstance(e, FaultInjected) and e.kind == "moved_clear":
                for pair in [p for p in open_ if e.target in p]:
                    del open_[pair]
                    counts["ended by a rescue"] += 1
                    last_end[pair] = e.t_ns
            elif isinstance(e, Contact) and e.b in pose and e.a in pose:
                pair = frozenset((e.a, e.b))
                counts["contacts"] += 1
                if pair in last_end and e.t_ns - last_end[pair] < 5_000_000_000:
                    counts["same pair again within 5 s of parting"] += 1
                open_[pair] = (e.t_ns, not e.a_can_escape and not e.b_can_escape)
                kinds = []
                for me, other in ((e.a, e.b), (e.b, e.a)):
                    # As they were a tick before: the contact tick's poses are already stalled.
                    p, q = history[me][-2], history[other][-2]
                    driving = abs(p.v) > 0.02
                    sector = _sector(_bearing(p, q))
                    kinds.append(
                        f"{'driving' if driving else 'standing'} "
                        f"{sector if driving else ''}".strip()
                    )
                    counts[f"side: {kinds[-1]}"] += 1
                    counts[f"answer: {answer.get(me, '-')}"] += 1
                    counts[f"purpose: {purpose.get(me, '-')}"] += 1
                counts["pair: " + " + ".join(sorted(kinds))] += 1
                # A second before: was either in the other's stop cone, and how far apart?
                p1, q1 = history[e.a][0], history[e.b][0]
                gap = math.hypot(p1.x - q1.x, p1.y - q1.y)
                cone = [b < 34.4 for b in (_bearing(p1, q1), _bearing(q1, p1))]
                counts[
                    f"1 s before: {'within' if gap < 0.6 else 'beyond'} 0.6 m, "
                    f"in {sum(cone)} cone(s)"
                ] += 1
                if listing:
                    pa, pb = pose[e.a], pose[e.b]
                    print(
                        f"{e.t_ns / 1e9:8.1f} {e.a} {kinds[0]:<16} {answer.get(e.a, '-'):<8} "
                        f"{purpose.get(e.a, '-'):<10} | {e.b} {kinds[1]:<16} "
                        f"{answer.get(e.b, '-'):<8} {purpose.get(e.b, '-'):<10} "
                        f"d={math.hypot(pa.x - pb.x, pa.y - pb.y):.3f} "
                        f"({pa.x:.2f},{pa.y:.2f}) ({pb.x:.2f},{pb.y:.2f})"
                    )
    return counts


def _fold(e: Event, pose: dict[str, Pose], answer: dict[str, str], purpose: dict[str, str]) -> None:
    if isinstance(e, Pose):
        pose[e.carrier] = e
    elif isinstance(e, PlanEmitted):
        answer[e.carrier] = "straight" if e.planner == "straight" else "plan"
    elif isinstance(e, PlanFailed):
        answer[e.carrier] = e.reason
    elif isinstance(e, GoalSet):
        purpose[e.carrier] = e.purpose
        answer[e.carrier] = "asked"


def _maybe_end(
    e: Pose,
    pose: dict[str, Pose],
    open_: dict[frozenset[str], tuple[int, bool]],
    last_end: dict[frozenset[str], int],
    counts: Counter[str],
) -> None:
    for pair in [p for p in open_ if e.carrier in p]:
        a, b = sorted(pair)
        if a in pose and b in pose:
            pa, pb = pose[a], pose[b]
            if math.hypot(pa.x - pb.x, pa.y - pb.y) >= _APART:
                t0, fatal = open_.pop(pair)
                took = (e.t_ns - t0) / 1e9
                bucket = next(f"<{b} s" for b in (1, 5, 20, math.inf) if took < b)
                counts[f"parted by themselves after {bucket}"] += 1
                counts[f"parted by themselves, flagged {'fatal' if fatal else 'small'}"] += 1
                last_end[pair] = e.t_ns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", nargs="+", type=Path)
    parser.add_argument("--list", action="store_true", help="print every contact")
    args = parser.parse_args()
    total: Counter[str] = Counter()
    for path in args.logs:
        total += anatomy(path, args.list)
    for key, n in sorted(total.items()):
        print(f"{n:6d}  {key}")


if __name__ == "__main__":
    main()

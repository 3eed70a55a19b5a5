"""What every counterfactual shares: the settings it may swap, its run id, its parent.

A counterfactual keeps a recorded run's inputs and swaps a setting
(`spice.runtime.replan` for a simulated run, `spice.runtime.replan_real` for
an imported recording); its log's metadata names its parent and the swap.
"""

from __future__ import annotations

import json

import msgspec

from spice.errors import UsageError
from spice.log import RunMetadata

__all__ = ["SWAPPABLE", "check_swap", "child_id", "with_parent"]

#: The settings a counterfactual may swap.
SWAPPABLE = ("strategy", "queues", "allocator", "priority")


def check_swap(swap: dict[str, str]) -> None:
    """UsageError for a setting a counterfactual cannot swap."""
    unknown = set(swap) - set(SWAPPABLE)
    if unknown:
        raise UsageError(
            f"cannot swap {', '.join(sorted(unknown))}; "
            "swap strategy, queues, allocator or priority"
        )


def child_id(
    parent: str, swap: dict[str, str], from_s: float | None, seed: int | None = None
) -> str:
    """The run id of a counterfactual: its parent's, the swap, the fork and the simulator's
    seed where one was chosen (a real run's counterfactuals, one per seed)."""
    what = "-".join(f"{k}={v}" for k, v in sorted(swap.items())) or "same"
    fork = "" if from_s is None else f"@{from_s:g}s"
    return f"{parent}+{what}{fork}" + ("" if seed is None else f"-s{seed}")


def with_parent(
    metadata: RunMetadata,
    *,
    run: str,
    digest: str,
    file: str,
    swap: dict[str, str],
    origin: str | None = None,
    derived: str | None = None,
) -> RunMetadata:
    """`metadata` naming its parent run, the parent's digest and file, and the swap."""
    return msgspec.structs.replace(
        metadata,
        parent_run=run,
        parent_digest=digest,
        parent_file=file,
        parent_origin=origin,
        derived=derived,
        swapped=json.dumps(swap, sort_keys=True),
    )

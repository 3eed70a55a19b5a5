"""What an import did with each topic of a bag: the counts `spice import` prints."""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["ImportReport", "TopicCounts"]


@dataclass
class TopicCounts:
    """One topic's messages by what became of them; `read` = mapped + raw + unreadable + skipped."""

    msgtype: str
    mapped: int = 0
    """Turned into catalog events (and nothing of them is only in the raw bytes)."""
    raw: int = 0
    """Kept as `RawMessage` (CDR bytes), possibly beside events made from part of them."""
    unreadable: int = 0
    """Did not deserialize as their type; kept as `RawMessage` with reason `undecodable`."""
    skipped: int = 0
    """Left out on request: before the `--last` window, or of a carrier not in `--robots`."""
    declared: int | None = None
    """What the bag's metadata says the topic holds; None where it says nothing."""

    @property
    def read(self) -> int:
        """Messages read from the bag."""
        return self.mapped + self.raw + self.unreadable + self.skipped

    @property
    def lost(self) -> int:
        """Declared but not readable (a cut bag); 0 where nothing was declared."""
        return max(0, (self.declared or 0) - self.read)


@dataclass
class ImportReport:
    """The outcome of one `import_bag`."""

    bag: Path
    out: Path
    storage: str
    topics: dict[str, TopicCounts] = field(default_factory=dict)
    """Topic name -> its counts, in the bag's order."""
    unknown_types: dict[str, str] = field(default_factory=dict)
    """Topic -> message type no definition was found for (its messages are kept raw)."""
    unknown_states: Counter[str] = field(default_factory=Counter)
    """Recorded state names that match none of the stack's (kept as recorded)."""
    notes: list[str] = field(default_factory=list)
    """Lines about what the reader worked around: no metadata, a cut file, definitions."""
    carriers: tuple[str, ...] = ()
    workstations: tuple[str, ...] = ()
    events: int = 0
    """Events written to the log."""
    window_s: tuple[float, float] = (0.0, 0.0)
    """The kept window, seconds of run time."""

    def totals(self) -> TopicCounts:
        """The counts of all topics together."""
        total = TopicCounts("", declared=0)
        for c in self.topics.values():
            total.mapped += c.mapped
            total.raw += c.raw
            total.unreadable += c.unreadable
            total.skipped += c.skipped
            total.declared = (total.declared or 0) + (
                c.declared if c.declared is not None else c.read
            )
        return total

    def as_json(self) -> str:
        """The per-topic counts as canonical JSON (for the log's `spice.import` metadata)."""
        topics = {
            name: {
                "type": c.msgtype,
                "mapped": c.mapped,
                "raw": c.raw,
                "unreadable": c.unreadable,
                "skipped": c.skipped,
                "lost": c.lost,
            }
            for name, c in self.topics.items()
        }
        return json.dumps(topics, sort_keys=True, separators=(",", ":"))

    def lines(self) -> list[str]:
        """The table `spice import` prints: one line per topic, then the totals."""
        width = max([len(n) for n in self.topics] + [5])
        head = (
            f"{'topic':<{width}}  {'mapped':>7} {'raw':>7} {'unread':>7} {'skipped':>7} {'lost':>6}"
        )
        rows = [head]
        for name, c in self.topics.items():
            rows.append(
                f"{name:<{width}}  {c.mapped:>7} {c.raw:>7} {c.unreadable:>7} "
                f"{c.skipped:>7} {c.lost:>6}"
            )
        t = self.totals()
        rows.append(
            f"{'total':<{width}}  {t.mapped:>7} {t.raw:>7} {t.unreadable:>7} {t.skipped:>7} "
            f"{sum(c.lost for c in self.topics.values()):>6}"
        )
        return rows

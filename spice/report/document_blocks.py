"""The blocks a report is drawn from (headings, paragraphs, figures, tables), and fmt_p.

Kept apart from `document_model` so each section's module (the protocol, the
replication) builds blocks without importing the module that orders them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Block", "Figure", "Heading", "Paragraph", "Table", "fmt_num", "fmt_p"]


@dataclass(frozen=True)
class Heading:
    """A section title; level 1 is the document's title."""

    text: str
    level: int


@dataclass(frozen=True)
class Paragraph:
    """Plain text."""

    text: str
    note: bool = False
    """Set for notes on what was not computable (shown in a muted style)."""


@dataclass(frozen=True)
class Figure:
    """A PNG image with its caption."""

    png: bytes
    caption: str
    wide: bool = False
    """Set for a figure of several panels: the PDF gives it the page's whole width."""


@dataclass(frozen=True)
class Table:
    """A titled table: header rows, body rows of text, a note under it."""

    title: str
    header: list[list[str]]
    rows: list[list[str]]
    note: str = ""
    numeric_from: int = 1
    """Columns from this index on hold numbers (right-aligned)."""
    spans: list[tuple[int, int, int]] = field(default_factory=list)
    """Header cells spanning columns: (header row, first column, last column)."""


Block = Heading | Paragraph | Figure | Table


def fmt_p(p: float | None, mark: str = "") -> str:
    """A p-value as in appendix A (three decimals, `< 0.001`), with its mark; `n/a` if None."""
    if p is None:
        return "n/a"
    return ("< 0.001" if p < 0.001 else f"{p:.3f}") + mark


def fmt_num(x: float | None, digits: int = 3) -> str:
    """A number to `digits` significant digits; `n/a` if None."""
    return "n/a" if x is None else f"{x:.{digits}g}"

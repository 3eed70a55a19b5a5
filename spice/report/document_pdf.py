"""report.pdf: the same blocks typeset with reportlab's platypus.

reportlab lays tables out as tables (column widths from the page, header rows
repeated when a table breaks across pages, cells that wrap) and writes text
as text, so the PDF can be searched and copied; matplotlib's PdfPages could
only draw tables as pictures of text. `invariant=True` leaves out the
creation date and the random document id, so the same report gives the same
bytes. Text is set in the base-14 Helvetica (no font files embedded), whose
encoding covers the ASCII the report's text is written in.
"""

from __future__ import annotations

import io
from html import escape
from pathlib import Path
from typing import Any

from reportlab.lib import colors
from reportlab.lib.enums import TA_RIGHT
from reportlab.lib.pagesizes import A4, landscape
from reportlab.lib.styles import ParagraphStyle, getSampleStyleSheet
from reportlab.lib.units import mm
from reportlab.pdfbase.pdfmetrics import stringWidth
from reportlab.platypus import (
    Image,
    KeepTogether,
    Paragraph,
    SimpleDocTemplate,
    TableStyle,
)
from reportlab.platypus import Table as RLTable

from spice.report.document_model import Block, Figure, Heading, Table
from spice.report.document_model import Paragraph as Para

__all__ = ["render_pdf"]

_PAGE = landscape(A4)
_MARGIN = 14 * mm
_CELL = 7.0
"""Font size of table cells, points."""


def render_pdf(blocks: list[Block], path: Path, title: str, *, compress: bool = True) -> None:
    """Write the PDF to `path`; `compress=False` leaves page streams readable (for tests)."""
    styles = _styles()
    doc = SimpleDocTemplate(
        str(path),
        pagesize=_PAGE,
        leftMargin=_MARGIN,
        rightMargin=_MARGIN,
        topMargin=_MARGIN,
        bottomMargin=_MARGIN,
        title=title,
        author="spice report",
        invariant=True,
        pageCompression=1 if compress else 0,
    )
    width = _PAGE[0] - 2 * _MARGIN
    story: list[object] = []
    pending: list[object] = []  # a heading waits to be kept on one page with what follows
    for block in blocks:
        flowables = _flowables(block, styles, width)
        if isinstance(block, Heading) and block.level > 1:
            pending.extend(flowables)
            continue
        if pending:
            story.append(KeepTogether([*pending, flowables[0]]))
            flowables, pending = flowables[1:], []
        story.extend(flowables)
    story.extend(pending)
    doc.build(story, onFirstPage=_footer, onLaterPages=_footer)


def _styles() -> dict[str, ParagraphStyle]:
    base = getSampleStyleSheet()
    body = ParagraphStyle("body", parent=base["BodyText"], fontSize=9, leading=11.5)
    return {
        "h1": base["Title"],
        "h2": ParagraphStyle("h2", parent=base["Heading2"], spaceBefore=10, keepWithNext=1),
        "body": body,
        "note": ParagraphStyle("note", parent=body, textColor=colors.HexColor("#8a4b00")),
        "caption": ParagraphStyle("caption", parent=body, fontSize=8, textColor=colors.grey),
        "title": ParagraphStyle(
            "ttitle",
            parent=body,
            fontName="Helvetica-Bold",
            spaceBefore=6,
            spaceAfter=2,
            keepWithNext=1,
        ),
        "cell": ParagraphStyle("cell", parent=body, fontSize=_CELL, leading=_CELL + 1.5),
        "num": ParagraphStyle(
            "num", parent=body, fontSize=_CELL, leading=_CELL + 1.5, alignment=TA_RIGHT
        ),
        "head": ParagraphStyle(
            "head", parent=body, fontSize=_CELL, leading=_CELL + 1.5, fontName="Helvetica-Bold"
        ),
    }


def _flowables(block: Block, styles: dict[str, ParagraphStyle], width: float) -> list[object]:
    if isinstance(block, Heading):
        return [Paragraph(escape(block.text), styles["h1" if block.level == 1 else "h2"])]
    if isinstance(block, Para):
        return [Paragraph(escape(block.text), styles["note" if block.note else "body"])]
    if isinstance(block, Figure):
        image = Image(io.BytesIO(block.png))
        # At most the page's height (less room for the caption), so a tall grid of
        # panels shrinks instead of failing the layout.
        tall = _PAGE[1] - 2 * _MARGIN - 40
        share = 1.0 if block.wide else 0.62
        scale = min(1.0, width * share / image.drawWidth, tall / image.drawHeight)
        image.drawWidth *= scale
        image.drawHeight *= scale
        return [KeepTogether([image, Paragraph(escape(block.caption), styles["caption"])])]
    return _table(block, styles, width)


def _table(t: Table, styles: dict[str, ParagraphStyle], width: float) -> list[object]:
    header = [h for h in t.header if any(h)]
    data = [[Paragraph(escape(c), styles["head"]) for c in row] for row in header]
    data += [
        [Paragraph(escape(c), styles["num" if i >= t.numeric_from else "cell"]) for i, c in
         enumerate(row)]
        for row in t.rows
    ]  # fmt: skip
    ncols = max(len(r) for r in data) if data else 1
    style = [
        ("GRID", (0, 0), (-1, -1), 0.4, colors.HexColor("#999999")),
        ("VALIGN", (0, 0), (-1, -1), "TOP"),
        ("TOPPADDING", (0, 0), (-1, -1), 1.5),
        ("BOTTOMPADDING", (0, 0), (-1, -1), 1.5),
        ("LEFTPADDING", (0, 0), (-1, -1), 3),
        ("RIGHTPADDING", (0, 0), (-1, -1), 3),
    ]
    if header:
        style.append(("BACKGROUND", (0, 0), (-1, len(header) - 1), colors.HexColor("#eeeeee")))
    for row, first, last in t.spans:
        style.append(("SPAN", (first, row), (last, row)))
    table = RLTable(
        data,
        colWidths=_widths(t, ncols, width),
        repeatRows=len(header),
        hAlign="LEFT",
        style=TableStyle(style),
    )
    out: list[object] = [Paragraph(escape(t.title), styles["title"]), table]
    if t.note:
        out.append(Paragraph(escape(t.note), styles["caption"]))
    return out


def _widths(t: Table, ncols: int, width: float) -> list[float]:
    """Column widths: each column's longest line if the page has room, else wrapped.

    A column never gets narrower than its longest word; the room left over is
    shared in proportion to how much more each column would need unwrapped.
    """
    pad = 7.0  # 3 pt of padding each side, and a little slack
    natural = [0.0] * ncols
    least = [0.0] * ncols
    for r, row in enumerate([*t.header, *t.rows]):
        font = "Helvetica-Bold" if r < len(t.header) else "Helvetica"
        for c, text in enumerate(row):
            if r < len(t.header) and any(c == first for row_, first, _ in t.spans if row_ == r):
                continue  # a spanning header cell sets no single column's width
            words = text.split() or [""]
            natural[c] = max(natural[c], stringWidth(text, font, _CELL) + pad)
            least[c] = max(least[c], max(stringWidth(w, font, _CELL) for w in words) + pad)
    if sum(natural) <= width:
        return natural
    room = width - sum(least)
    extra = [n - m for n, m in zip(natural, least, strict=True)]
    if room <= 0 or not sum(extra):
        return [m * width / sum(least) for m in least]
    return [m + room * e / sum(extra) for m, e in zip(least, extra, strict=True)]


def _footer(canvas: Any, doc: Any) -> None:
    canvas.saveState()
    canvas.setFont("Helvetica", 7)
    canvas.drawRightString(_PAGE[0] - _MARGIN, 8 * mm, f"spice report - page {doc.page}")
    canvas.restoreState()

"""report.html: one self-contained file (inline CSS, figures as base64 PNG, no URLs).

A Content-Security-Policy forbids every load that is not inline or a data:
image, so a browser shows exactly what the file holds. A small inline script
sets `data-figures` on <body> to `loaded N/M` once every image has decoded
(`complete` and a natural width), and records script errors in
`data-errors`: a headless browser's `--dump-dom` shows both.
"""

from __future__ import annotations

import base64
from html import escape

from spice.report.document_model import Block, Figure, Heading, Paragraph, Table

__all__ = ["render_html"]

_CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'"

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 70em; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 2em;
     border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.85em; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: 0.3em 0; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
p.note { color: #8a4b00; font-size: 0.9em; }
p.tnote { font-size: 0.8em; color: #555; margin-top: -0.5em; max-width: 60em; }
figure { margin: 1em 0; } figcaption { font-size: 0.85em; color: #555; }
img { max-width: 100%; height: auto; }
"""

_SCRIPT = """
(function () {
  var errors = [];
  window.addEventListener("error", function (e) {
    errors.push(String(e.message || (e.target && e.target.tagName) || "error"));
    document.body.setAttribute("data-errors", errors.join(" | "));
  }, true);
  window.addEventListener("load", function () {
    var imgs = Array.prototype.slice.call(document.images);
    var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; });
    document.body.setAttribute("data-figures", "loaded " + ok.length + "/" + imgs.length);
    document.body.setAttribute("data-errors", errors.join(" | "));
  });
})();
"""


def render_html(blocks: list[Block], title: str) -> str:
    """The whole document as one HTML string."""
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{escape(title)}</title><style>{_CSS}</style>",
        f"<script>{_SCRIPT}</script></head>",
        '<body data-figures="pending" data-errors="">',
    ]
    parts.extend(_block(b) for b in blocks)
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _block(block: Block) -> str:
    if isinstance(block, Heading):
        return f"<h{block.level}>{escape(block.text)}</h{block.level}>"
    if isinstance(block, Paragraph):
        cls = ' class="note"' if block.note else ""
        return f"<p{cls}>{escape(block.text)}</p>"
    if isinstance(block, Figure):
        data = base64.b64encode(block.png).decode("ascii")
        alt = escape(block.caption, quote=True)
        return (
            f'<figure><img src="data:image/png;base64,{data}" alt="{alt}">'
            f"<figcaption>{escape(block.caption)}</figcaption></figure>"
        )
    return _table(block)


def _table(t: Table) -> str:
    rows = [f"<table><caption>{escape(t.title)}</caption>"]
    header = [h for h in t.header if any(h)]
    if header:
        rows.append("<thead>")
        for r, cells in enumerate(header):
            rows.append("<tr>" + "".join(_header_row(t, r, cells)) + "</tr>")
        rows.append("</thead>")
    rows.append("<tbody>")
    for cells in t.rows:
        tds = []
        for c, text in enumerate(cells):
            cls = ' class="num"' if c >= t.numeric_from else ""
            tds.append(f"<td{cls}>{escape(text)}</td>")
        rows.append("<tr>" + "".join(tds) + "</tr>")
    rows.append("</tbody></table>")
    if t.note:
        rows.append(f'<p class="tnote">{escape(t.note)}</p>')
    return "\n".join(rows)


def _header_row(t: Table, r: int, cells: list[str]) -> list[str]:
    spans = {first: last for row, first, last in t.spans if row == r}
    out, c = [], 0
    while c < len(cells):
        last = spans.get(c, c)
        span = f' colspan="{last - c + 1}"' if last > c else ""
        out.append(f"<th{span}>{escape(cells[c])}</th>")
        c = last + 1
    return out

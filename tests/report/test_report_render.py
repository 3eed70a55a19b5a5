"""report.html in a real browser, report.pdf as a PDF, and the same bytes every time.

The browser is Debian's Chromium, headless. Without it the HTML test is
skipped with the reason, unless SPICE_REQUIRE_BROWSER is set (CI sets it, and
installs chromium), where a missing browser fails.
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
import zlib
from pathlib import Path
from typing import Any

import pytest

from spice.report.document import make_report
from spice.report.document_errors import categories
from tests.report.conftest import EXTRA

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-logging=stderr",
    "--v=0",
)


def chromium() -> str:
    found = shutil.which("chromium") or (
        "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None
    )
    if found is None:
        why = "chromium is not installed (apt-get install -y --no-install-recommends chromium)"
        if os.environ.get("SPICE_REQUIRE_BROWSER"):
            pytest.fail(f"{why}, and SPICE_REQUIRE_BROWSER is set")
        pytest.skip(f"{why}; set SPICE_REQUIRE_BROWSER=1 to make this a failure")
    return found


def render(page: Path, tmp_path: Path) -> tuple[dict[str, str], list[str]]:
    """The <body> attributes after load, and the page's console messages."""
    profile = tmp_path / "profile"
    result = subprocess.run(
        [chromium(), *FLAGS, f"--user-data-dir={profile}", "--dump-dom", page.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    body = re.search(r"<body([^>]*)>", result.stdout)
    assert body is not None, result.stdout[:500]
    attrs = dict(re.findall(r'([\w-]+)="([^"]*)"', body.group(1)))
    console = [line for line in result.stderr.splitlines() if ":CONSOLE" in line]
    return attrs, console


def test_html_renders_with_every_figure_and_no_error(report_dir: Path, tmp_path: Path) -> None:
    page = report_dir / "report.html"
    html = page.read_text(encoding="utf-8")
    images = html.count("<img ")
    assert images == 5 + len(EXTRA) + 1  # one box plot per metric, the heat map
    attrs, console = render(page, tmp_path)
    assert attrs["data-figures"] == f"loaded {images}/{images}"
    assert attrs["data-errors"] == ""
    assert console == []


def test_the_check_sees_a_broken_page(tmp_path: Path) -> None:
    # The same check on a page with a missing figure and a script error must fail.
    page = tmp_path / "broken.html"
    html = (Path(__file__).parent / "broken.html.txt").read_text(encoding="utf-8")
    page.write_text(html, encoding="utf-8")
    attrs, console = render(page, tmp_path)
    assert attrs["data-figures"] == "loaded 0/1"
    assert "nope" in attrs["data-errors"]
    assert console


def test_html_is_self_contained(report_dir: Path) -> None:
    html = (report_dir / "report.html").read_text(encoding="utf-8")
    assert not re.search(r"(https?:)?//[\w.-]+\.\w", html.replace("file://", ""))
    sources = re.findall(r'\s(?:src|href)="([^"]*)"', html)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "<link" not in html and "@import" not in html
    for data in sources:
        assert base64.b64decode(data.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def pdf_text(pdf: bytes) -> str:
    """The text shown by the PDF's page streams, decoded here (ASCII85, then Flate)."""
    shown = []
    for head, body in re.findall(rb"<<(.*?)>>\s*stream\r?\n(.*?)endstream", pdf, re.S):
        if b"/Subtype /Image" in head:
            continue
        data = body.strip()
        if b"/ASCII85Decode" in head:
            data = base64.a85decode(data, adobe=True)
        if b"/FlateDecode" in head:
            data = zlib.decompress(data)
        for text in re.findall(rb"\(((?:\\.|[^\\)])*)\)\s*Tj", data):
            shown.append(re.sub(rb"\\(.)", rb"\1", text).decode("latin-1"))
    return "\n".join(shown)


def test_pdf_is_a_pdf_with_the_tables_and_figures(report_dir: Path) -> None:
    pdf = (report_dir / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-1.")
    assert pdf.rstrip().endswith(b"%%EOF")
    pages = len(re.findall(rb"/Type /Page\b(?!s)", pdf))
    declared = re.search(rb"/Count (\d+)", pdf)
    assert declared is not None and int(declared.group(1)) == pages
    report: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    assert pages >= len(report["metrics"])
    assert len(re.findall(rb"/Subtype /Image", pdf)) >= len(report["metrics"])
    text = pdf_text(pdf)
    for i, metric in enumerate(report["metrics"], 1):
        assert f"Table {i}.1: groups of {metric['label']}" in text
        assert f"Table {i}.2: pairwise comparisons of {metric['label']}" in text
        assert f"Table {i}.3: across levels, {metric['label']}" in text
    assert "Table A.1: strategy fpsp-sq vs stap" in text
    assert "Table A.2: across carriers" in text
    assert "Table E.1: errors for carriers = 3" in text
    assert "Table E.2: errors for carriers = 5" in text
    for category in categories():
        assert category in text
    first = report["metrics"][0]["finding"].split()[:4]
    assert " ".join(first) in text


def test_the_same_database_gives_the_same_bytes(campaign: Path, tmp_path: Path) -> None:
    _, one = make_report(campaign, tmp_path / "one", metrics=EXTRA, compare_with="paper")
    _, two = make_report(campaign, tmp_path / "two", metrics=EXTRA, compare_with="paper")
    assert [p.name for p in one] == ["report.json", "report.html", "report.pdf"]
    for a, b in zip(one, two, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name

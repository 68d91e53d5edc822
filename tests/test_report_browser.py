"""The report in a real browser: Debian's Chromium driven by Playwright (sync API).

The sample report of test_report_html.py is written to a temporary directory and opened by file:// URL
with the launch flags of scripts/report_screenshot.py (a closed network: no background connections).
It must load with no console or page error and no request other than its own file, show every image
at the size of its PNG, hold one body row per region and case, apply its print styles, print on A4 and
give the screenshot the docs gallery uses. Without the browser or Playwright the test is skipped,
saying what to install, except under CI=true, where it fails: a report that was never opened in a
browser has not been tested.
"""

from __future__ import annotations

import contextlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from scripts_module import load_script
from test_report_html import CASES, REGIONS, sample_report

from vphri_mj.report.html import write_html

ROOT = Path(__file__).resolve().parents[1]
shot = load_script("report_screenshot")  # the launch flags, viewport and screenshot are shared


def _need_browser():
    """playwright.sync_api, or a skip (a failure under CI=true) that says what to install."""
    missing = []
    try:
        from playwright import sync_api
    except ImportError:
        sync_api = None
        missing.append("the Python package playwright (pip install -e '.[dev]')")
    if not Path(shot.CHROMIUM).exists():
        missing.append(f"Debian's Chromium at {shot.CHROMIUM} (as root: apt-get install chromium)")
    if missing:
        why = ("the report's browser test needs " + " and ".join(missing)
               + "; never `playwright install`: the test uses Debian's browser, and there is no download here")
        if os.environ.get("CI") == "true":
            pytest.fail(why)
        pytest.skip(why)
    return sync_api


@contextlib.contextmanager
def open_page(sync_api, html: Path):
    """`html` open in Chromium (scripts/report_screenshot.py's launch): (page, console messages, page errors,
    requests), each list filled as the page loads; the browser closed afterwards."""
    messages, errors, requests = [], [], []
    with sync_api.sync_playwright() as p:
        browser = shot.launch(p)
        try:
            page = browser.new_page(viewport=shot.VIEWPORT, device_scale_factor=1)
            page.on("console", lambda m: messages.append((m.type, m.text)))
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            page.goto(html.resolve().as_uri(), wait_until="load")
            yield page, messages, errors, requests
        finally:
            browser.close()


#: The tests that open the report in Chromium: the slow tier (a browser's process tree, about 4-5 s of CPU with
#: Chromium's own; the assessment report's browser test, test_assess_browser.py, is slow too). CI runs them.
BROWSER = pytest.mark.slow


@pytest.fixture(scope="module")
def opened(tmp_path_factory):
    """The sample report open in Chromium: (page, report, html path, console messages, page errors, requests)."""
    sync_api = _need_browser()
    report = sample_report()
    html = write_html(report, tmp_path_factory.mktemp("report") / "report.html")
    with open_page(sync_api, html) as (page, messages, errors, requests):
        yield page, report, html, messages, errors, requests


@BROWSER
def test_loads_cleanly_and_offline(opened):
    page, _, html, messages, errors, requests = opened
    assert [m for m in messages if m[0] in ("error", "warning")] == []
    assert errors == []
    assert [u for u in requests if not u.startswith("data:")] == [html.resolve().as_uri()]
    assert page.title() == "Collision assessment: UR3 pick & place <sample>"  # escaped text reads as written


@BROWSER
def test_every_image_loads_at_its_size(opened):
    page, report, *_ = opened
    loaded = page.evaluate("Array.from(document.images, i => [i.complete, i.naturalWidth, i.naturalHeight])")
    assert loaded == [[True, *im.size] for im in report.images()]
    assert all(w > 0 for _, w, _ in loaded)


@BROWSER
def test_tables_hold_one_row_per_region_and_case(opened):
    page, report, *_ = opened
    rows = page.evaluate("Array.from(document.querySelectorAll('table.data'), t => t.tBodies[0].rows.length)")
    assert rows == [len(REGIONS) * len(CASES), 2] == [len(t.rows) for t in report.tables()]
    first = page.evaluate("Array.from(document.querySelector('table.data').tBodies[0].rows[0].cells, c => "
                          "c.textContent)")
    assert first == ["skull", "A", "130", "52.0", "60.0 %", "24", "1"]
    assert page.locator("script").count() == 0  # the hostile text stayed text


@BROWSER
def test_print_styles_apply(opened):
    """In print media: table headers repeat on every page, figures and rows do not split, the page break holds."""
    page, *_ = opened
    page.emulate_media(media="print")
    try:
        styles = page.evaluate("""[getComputedStyle(document.querySelector('thead')).display,
            getComputedStyle(document.querySelector('figure')).breakInside,
            getComputedStyle(document.querySelector('tbody tr')).breakInside,
            getComputedStyle(document.querySelector('section.page-break')).breakBefore,
            getComputedStyle(document.querySelector('caption')).breakAfter]""")
    finally:
        page.emulate_media(media="screen")
    assert styles == ["table-header-group", "avoid", "avoid", "page", "avoid"]


@BROWSER
def test_prints_on_a4(opened):
    """The page's own @page size (prefer_css_page_size) is A4, 210 x 297 mm = 595.28 x 841.89 pt, to Chromium's
    rounding of a page to whole CSS pixels (1/96 in = 0.75 pt). At least 2 pages (the second section starts a
    new one), at most 5 (the sample is about 2.5 A4 pages of content at the print sizes)."""
    page, *_ = opened
    pdf = page.pdf(prefer_css_page_size=True, print_background=True)
    assert pdf.startswith(b"%PDF-")
    boxes = {tuple(float(x) for x in b.split()) for b in re.findall(rb"/MediaBox\s*\[([^\]]*)\]", pdf)}
    assert len(boxes) == 1
    (x0, y0, w, h), = boxes
    assert (x0, y0) == (0, 0)
    assert w == pytest.approx(210 / 25.4 * 72, abs=0.75) and h == pytest.approx(297 / 25.4 * 72, abs=0.75)
    pages = len(re.findall(rb"/Type\s*/Page\b(?!s)", pdf))
    assert 2 <= pages <= 5


@BROWSER
def test_screenshot_for_the_gallery(opened, tmp_path):
    page, *_ = opened
    png = shot.screenshot(page, tmp_path / "report.png")
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(data[16:20], "big") == shot.VIEWPORT["width"]
    assert int.from_bytes(data[20:24], "big") == shot.VIEWPORT["height"]


@pytest.mark.slow  # a second browser in a new Python process: about 5 s
def test_the_script_writes_the_same_screenshot(opened, tmp_path):
    """scripts/report_screenshot.py, run as the docs gallery runs it, gives the test's screenshot, byte for byte
    (the same browser, flags, viewport and page)."""
    page, _, html, *_ = opened
    ours = shot.screenshot(page, tmp_path / "ours.png").read_bytes()
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "report_screenshot.py"), str(html),
                           str(tmp_path / "script.png")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "script.png").read_bytes() == ours


@pytest.mark.parametrize(("ci", "outcome"), [("true", pytest.fail.Exception), ("", pytest.skip.Exception)])
def test_a_missing_browser_skips_or_fails_saying_what_to_install(monkeypatch, ci, outcome):
    monkeypatch.setattr(shot, "CHROMIUM", "/nonexistent/chromium")
    monkeypatch.setenv("CI", ci)
    with pytest.raises(outcome, match=r"Debian's Chromium at /nonexistent/chromium \(as root: apt-get install "
                                      r"chromium\); never `playwright install`"):
        _need_browser()

"""A real `vphri assess` report in Chromium, as tests/test_report_browser.py opens the sample one: the short
place task of tests/test_assess.py in cases A and B, and the same task without its hand (the generated body parts:
two regions x two mounts at one position, case A, and all 144), and the UR5e's task whose refinement lowers a
segment (tests/test_assess_refine.py, case B), each report.html opened offline. It loads with no console or page
error and no request but its own file, every image (the flange path, the risk map, then each case's worst
episode) loads at the size of its PNG (the same PNGs report.md links), the verdict tables hold one row per body
part (or region and mount) and case, the decision and the per-case table give each segment's and case's decided
value, bound and round (the refinement's where it lowered one), and a screenshot of the first page is written
(the docs gallery's docs/img/assess-report.png is this screenshot of the UR3's full assessment:
scripts/report_screenshot.py).

The first screen (A4's proportions) shows the decision table whole; no cell is wider than the page, on screen
and printed on A4; and the body of the assessment of the short task without body parts at every region, mount and
position (144 generated parts, case A) holds table rows that do not grow with the parts (BODY_ROWS)."""

from __future__ import annotations

import pytest
from test_assess import short_place_task
from test_assess_parts import without_parts
from test_assess_refine import ur5e_to_the_place
from test_report_browser import _need_browser, open_page, shot

from vphri_mj.report.document import png_size
from vphri_mj.studies.assess.parts import generated_parts
from vphri_mj.studies.assess.records import NOT_REACHED
from vphri_mj.studies.assess.write import write_assessment

#: Three assessments and a browser (Chromium) for each: the slow tier's (CI runs it), not the inner loop's.
pytestmark = pytest.mark.slow

#: The cases of each report: the scenario's own hand in A and B; the generated parts in A (two regions at one
#: position, and all 144); the refined UR5e task in B.
CASES = {"own": ("A", "B"), "generated": ("A",), "refined": ("B",), "all-144": ("A",)}
REGIONS = ("hand", "lower_arm")
#: The tables of the report's body (before its appendices) hold, however many generated parts: a row per segment in
#: the decision, the task and the speeds (3 x segments), one per case (the re-run), one per warning, one per position
#: (what was assessed) and one per region and mount (the verdicts, each row the worst of its positions): the 144
#: parts' detail is in the appendix and parts.csv. Before, the body held twelve region tables of six rows each and a
#: row per segment and case (19,704 px in Chromium, 15.5 screens; 15,986 px with the tables per region; 7,124 px
#: now, of which 1,350 the decision, docs/measurements.md).
BODY_ROWS = "3 x segments + cases + warnings + positions + regions x mounts"
#: A4's width less the print margins (210 - 2 x 14 mm, report.html's @page) [px] at CSS's 96 px/in.
A4_TEXT_WIDTH = round((210 - 2 * 14) / 25.4 * 96)


@pytest.fixture(scope="module", params=tuple(CASES))
def opened(request, tmp_path_factory):
    sync_api = _need_browser()
    out = tmp_path_factory.mktemp("assess") / "out"
    cfg = {"own": short_place_task, "generated": without_parts, "refined": ur5e_to_the_place,
           "all-144": without_parts}[request.param]()
    parts = (generated_parts(cfg, grid=((0.5, 0.0, 0.0),), regions=REGIONS) if request.param == "generated" else
             generated_parts(cfg) if request.param == "all-144" else None)
    _, doc, _ = write_assessment(cfg, out, cases=CASES[request.param], tol=0.3, parts=parts, workers=2)
    html = out / "report.html"
    with open_page(sync_api, html) as (page, messages, errors, requests):
        yield page, cfg, doc, out, messages, errors, requests


def test_the_report_loads_cleanly_and_offline(opened):
    page, cfg, _, out, messages, errors, requests = opened
    assert [m for m in messages if m[0] in ("error", "warning")] == []
    assert errors == []
    assert [u for u in requests if not u.startswith("data:")] == [(out / "report.html").resolve().as_uri()]
    assert page.title() == f"Collision assessment: {cfg.name}"


def test_every_image_loads_at_its_png_size(opened):
    page, _, doc, out, *_ = opened
    loaded = page.evaluate("Array.from(document.images, i => [i.complete, i.naturalWidth, i.naturalHeight])")
    worst = [out / f"worst-episode-{c}.png" for c in doc["cases"] if (out / f"worst-episode-{c}.png").exists()]
    pngs = [out / "flange-path.png", out / "risk-map.png", *worst]
    assert worst and loaded == [[True, *png_size(p.read_bytes())] for p in pngs]
    assert all(f"]({p.name})" in (out / "report.md").read_text() for p in pngs)


TABLES = ("Array.from(document.querySelectorAll('table.data'), t => [t.caption.textContent, "
          "Array.from(t.tHead.rows[0].cells, c => c.textContent), "
          "Array.from(t.tBodies[0].rows, r => Array.from(r.cells, c => c.textContent))])")


def tables(page, first: str) -> list[tuple[str, list[list[str]]]]:
    """(caption, body rows) of every data table whose header begins with the column `first`."""
    return [(cap, rows) for cap, head, rows in page.evaluate(TABLES) if head[0] == first]


def test_one_row_per_region_and_case(opened):
    """The verdicts: one row per body part and case (the scenario's own), or one table per region with a row per
    mount and case (generated parts), each criterion's worst value beside its limit."""
    page, cfg, doc, *_ = opened
    if doc["generated_parts"] is None:
        ((_, rows),) = tables(page, "region")
        assert [(r[0], r[1], r[2]) for r in rows] == [(p.body_region, p.mount, c) for _, p in cfg.body_parts
                                                       for c in doc["cases"]]
    else:
        regions = doc["generated_parts"]["regions"]
        mounts = ("clamped", "transient")
        ((_, summary),) = tables(page, "region, mount")  # the body's: a row per region and mount, a column per case
        assert [r[0] for r in summary] == [f"{g}, {m}" for g in regions for m in mounts]
        assert all(r[1].startswith("F ") and "; p " in r[1] and len(r) == 2 + len(doc["cases"]) for r in summary)
        ((_, rows),) = tables(page, "region")  # the appendix's: each criterion's worst value / its limit
        assert [(r[0], r[1], r[2]) for r in rows] == [(g, m, c) for g in regions for c in doc["cases"] for m in mounts]
        assert all("\u00a0/\u00a0" in cell for r in rows for cell in r[3:7])


def _f(value, digits: int) -> str:
    return "–" if value is None else f"{value:.{digits}f}"  # report.document's MISSING for None


def test_the_speed_tables_give_the_decided_values(opened):
    """The decision (per segment) and the table per segment and case show the value, TCP speed, bound and round
    that assessment.json's per-case entries give (the refinement's where it lowered a scale, never the first
    round's bound beside a refined value); a case that never reaches a segment says which run its time is from."""
    page, _, doc, *_ = opened
    ((_, decision),) = tables(page, "segment")[:1]
    per_case = next(rows for cap, rows in tables(page, "segment")[1:] if "Per segment and case" in cap)
    rows = [(seg, case, c) for seg in doc["segments"] for case, c in seg["cases"].items()]
    assert len(per_case) == len(rows)
    brief = next(rows for cap, rows in tables(page, "segment")[1:] if cap.split(". ", 1)[1].startswith("Each segment"))
    words = {"not-exercised": "not exercised", "not-reached": "not reached"}
    for got, seg in zip(brief, doc["segments"], strict=True):  # the body's: a row a segment, a column a case
        for cell, c in zip(got[1:], seg["cases"].values(), strict=True):
            want = (words.get(c["status"]) or ("no safe scale" if c["highest_safe_scale"] is None else
                                                f"{c['highest_safe_scale']:.3f} ({c['tcp_speed_mm_s']:.0f} mm/s)"))
            assert cell.startswith(want) and (c["decided_by"] == "search") == (c["decided_by"] not in cell)
    for got, (seg, case, c) in zip(per_case, rows, strict=True):
        b = c["bounded_by"]
        bound = (b["reason"] if b else c["summary"] if c["status"] in ("not-reached", "not-exercised") else
                 "whole bracket safe")
        first = c["rounds"][0]["highest_safe_scale"] if c["decided_by"] != "search" else None
        assert got[:5] == [str(seg["segment"]), case, c["status"], _f(c["highest_safe_scale"], 4),
                           _f(c["tcp_speed_mm_s"], 0)]
        assert got[5] == bound or got[5].endswith("(note 1)") or "(note " in got[5]
        assert got[6:] == [c["decided_by"], _f(first, 4)]
        if c["status"] == "not-reached":
            assert got[5].startswith(NOT_REACHED) and (b is None or "in the search's run" in got[5])
    assert len(decision) == len(doc["segments"])
    for got, seg in zip(decision, doc["segments"], strict=True):
        if seg.get("status") == "not-exercised":  # no run of any case touched a body part in it: no speed
            assert got[2:5] == ["not exercised", "–", "–"]
            continue
        reached = {k: v for k, v in seg["cases"].items() if v["status"] not in ("not-reached", "not-exercised")}
        rec = seg["recommended_scale"]
        if not reached:
            assert got[2] == "not reached"
            continue
        case, c = min(reached.items(), key=lambda kv: kv[1]["highest_safe_scale"] or 0.0)
        assert got[0] == str(seg["segment"]) and got[4] == ("–" if rec is None else f"{rec:.3f}")
        assert got[2] == ("NOT SAFE" if rec is None else "set")
        if c["bounded_by"] is None:
            assert got[5] == "–" and got[7].startswith("safe to the top of the bracket")
        else:
            assert got[5] == case and (got[7] == c["bounded_by"]["reason"] or "(note " in got[7])
    # a value decided by a refinement is one a refinement lowered (none on these fixtures since segment 3 of the
    # UR5e task, untouched, keeps the scenario's speed: test_assess_refine)
    lowered = {(r["segment"], r["case"]) for r in doc["refinements"] if r["now"] != r["was"]}
    assert {(seg["segment"], case) for seg, case, c in rows if c["decided_by"] != "search"} <= lowered
    for v in doc["recommended_run"].values():
        assert ("in this re-run the task stopped" in v["verdict"]) == bool(v["segments_not_run"])


def test_the_first_screen_shows_the_decision(opened):
    """The decision table is whole on the first screen (A4's proportions): the page a reader sees first."""
    page, *_ = opened
    box = page.evaluate("(() => { const t = document.querySelector('table.data'); const r = t.getBoundingClientRect();"
                        " return [t.caption.textContent, r.top, r.bottom]; })()")
    assert box[0].startswith("Table 1. The decision per segment")
    assert 0 < box[1] < box[2] <= shot.VIEWPORT["height"]


WIDEST = ("Math.max(...Array.from(document.querySelectorAll('td, th, table, figure, pre'), "
          "c => c.getBoundingClientRect().right))")


def test_no_cell_is_wider_than_the_page(opened):
    """On screen (900 px) and printed on A4 (its text width at 96 px/in), no cell, table, figure or block
    reaches past the page's right edge."""
    page, *_ = opened
    assert page.evaluate(WIDEST) <= page.evaluate("document.documentElement.clientWidth")
    page.emulate_media(media="print")
    page.set_viewport_size({"width": A4_TEXT_WIDTH, "height": shot.VIEWPORT["height"]})
    try:
        assert page.evaluate(WIDEST) <= A4_TEXT_WIDTH + 0.5
    finally:
        page.set_viewport_size(shot.VIEWPORT)
        page.emulate_media(media="screen")


BODY = ("(() => { const end = Array.from(document.querySelectorAll('h2')).find(h => "
        "h.textContent.startsWith('Appendix')); return Array.from(document.querySelectorAll('table.data'))"
        ".filter(t => !end || (t.compareDocumentPosition(end) & Node.DOCUMENT_POSITION_FOLLOWING))"
        ".reduce((n, t) => n + t.tBodies[0].rows.length, 0); })()")


def test_the_body_s_tables_do_not_grow_with_the_body_parts(opened):
    """The body's table rows (BODY_ROWS), counted in the page: fixed by the task, the cases and Annex A's regions,
    whatever the number of positions and parts (the 144-part report's body: 57 rows for 144 parts, where its twelve
    region tables alone held 72)."""
    page, _, doc, *_ = opened
    if doc["generated_parts"] is None:
        pytest.skip("the bound is the generated parts' report's")
    g = doc["generated_parts"]
    rows = page.evaluate(BODY)
    bound = (3 * len(doc["segments"]) + len(doc["cases"]) + len(doc["warnings"]) + len(g["positions"])
             + len(g["regions"]) * len(g["mounts"]))
    assert 0 < rows <= bound
    if g["count"] == 144:
        assert rows < g["count"] / 2


def test_a_screenshot_of_the_first_page(opened, tmp_path):
    page, *_ = opened
    data = shot.screenshot(page, tmp_path / "assess-report.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert png_size(data) == (shot.VIEWPORT["width"], shot.VIEWPORT["height"])

"""A real `vphri assess` report in Chromium (issue 23), as tests/test_report_browser.py opens the sample one:
the short place task of tests/test_assess.py in cases A and B, and the same task without its hand (the
generated body parts: two regions x two mounts at one position, case A), and the UR5e's task whose refinement
lowers a segment (tests/test_assess_refine.py, case B), each report.html opened offline. It loads with no
console or page error and no request but its own file, every image (the risk map, then each case's worst
episode) loads at the size of its PNG (the same PNGs report.md links), the verdict table holds one row per body
region, mount and case, the speed tables give each segment's and case's decided value, bound and round (the
refinement's where it lowered one), and a screenshot of the first page is written (the docs gallery's
docs/img/assess-report.png is this screenshot of the UR3's full assessment: scripts/report_screenshot.py)."""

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

#: The cases of each report: the scenario's own hand in A and B; the generated parts in A; the refined UR5e task in B.
CASES = {"own": ("A", "B"), "generated": ("A",), "refined": ("B",)}
REGIONS = ("hand", "lower_arm")


@pytest.fixture(scope="module", params=tuple(CASES))
def opened(request, tmp_path_factory):
    sync_api = _need_browser()
    out = tmp_path_factory.mktemp("assess") / "out"
    cfg = {"own": short_place_task, "generated": without_parts, "refined": ur5e_to_the_place}[request.param]()
    parts = generated_parts(cfg, grid=((0.5, 0.0, 0.0),), regions=REGIONS) if request.param == "generated" else None
    _, doc, _ = write_assessment(cfg, out, cases=CASES[request.param], tol=0.3, parts=parts)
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
    pngs = [out / "risk-map.png", *worst]
    assert worst and loaded == [[True, *png_size(p.read_bytes())] for p in pngs]
    assert all(f"]({p.name})" in (out / "report.md").read_text() for p in pngs)


def test_one_row_per_region_and_case(opened):
    page, cfg, doc, *_ = opened
    rows = page.evaluate("Array.from(document.querySelector('table.data').tBodies[0].rows, r => "
                         "Array.from(r.cells, c => c.textContent))")
    if doc["generated_parts"] is None:
        expected = [(p.body_region, "clamped", c) for c in doc["cases"] for _, p in cfg.body_parts]
    else:
        expected = [(r, m, c) for c in doc["cases"] for r in REGIONS for m in ("clamped", "transient")]
    assert [(r[0], r[1], r[2]) for r in rows] == expected
    segs = page.evaluate("document.querySelectorAll('table.data')[1].tBodies[0].rows.length")
    assert segs == len(doc["segments"]) == len(cfg.task.durations)


def _f(value, digits: int) -> str:
    return "–" if value is None else f"{value:.{digits}f}"  # report.document's MISSING for None


def test_the_speed_tables_give_the_decided_values(opened):
    """Table 2 (per segment) and Table 3 (per segment and case) show the value, TCP speed, bound and round that
    assessment.json's per-case entries give (the refinement's where it lowered a scale, never the first round's
    bound beside a refined value); a case that never reaches a segment says which run its time is from."""
    page, _, doc, *_ = opened
    cells = "Array.from(document.querySelectorAll('table.data')[K].tBodies[0].rows, r => " \
            "Array.from(r.cells, c => c.textContent))"
    per_segment, per_case = (page.evaluate(cells.replace("K", k)) for k in ("1", "2"))
    rows = [(seg, case, c) for seg in doc["segments"] for case, c in seg["cases"].items()]
    assert len(per_case) == len(rows)
    for got, (seg, case, c) in zip(per_case, rows, strict=True):
        b = c["bounded_by"]
        bound = (c["summary"] if c["status"] == "not-exercised" else b["reason"] if b else
                 c["summary"] if c["status"] == "not-reached" else "whole bracket safe")
        first = c["rounds"][0]["highest_safe_scale"] if c["decided_by"] != "search" else None
        assert got == [str(seg["segment"]), case, c["status"], _f(c["highest_safe_scale"], 4),
                       _f(c["tcp_speed_mm_s"], 0), bound, c["decided_by"], _f(first, 4)]
        if c["status"] == "not-reached":
            assert bound.startswith(NOT_REACHED) and (b is None or "in the search's run" in bound)
    for got, seg in zip(per_segment, doc["segments"], strict=True):
        reached = {k: v for k, v in seg["cases"].items() if v["status"] not in ("not-reached", "not-exercised")}
        if not reached:  # untested: no recommendation, the segment's status and why
            assert got[3] == "–" and got[6] == seg["note"]
            continue
        case, c = min(reached.items(), key=lambda kv: kv[1]["highest_safe_scale"] or 0.0)
        rec = seg["recommended_scale"]
        assert got[3] == ("–" if rec is None else f"{rec:.4f}") and got[5] == case and got[7] == c["decided_by"]
        assert got[6].startswith("whole bracket safe" if c["bounded_by"] is None else c["bounded_by"]["reason"])
    # a value decided by a refinement is one a refinement lowered (none on these fixtures since segment 3 of the
    # UR5e task, untouched, keeps the scenario's speed: test_assess_refine)
    lowered = {(r["segment"], r["case"]) for r in doc["refinements"] if r["now"] != r["was"]}
    assert {(seg["segment"], case) for seg, case, c in rows if c["decided_by"] != "search"} <= lowered
    for v in doc["recommended_run"].values():
        assert ("in this re-run of recommended.toml the task stopped" in v["verdict"]) == bool(v["segments_not_run"])


def test_a_screenshot_of_the_first_page(opened, tmp_path):
    page, *_ = opened
    data = shot.screenshot(page, tmp_path / "assess-report.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert png_size(data) == (shot.VIEWPORT["width"], shot.VIEWPORT["height"])

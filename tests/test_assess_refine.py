"""`vphri assess`'s refinement (issue 23, studies/assess/rounds.py): where the recommendation's re-run is not
safe, a segment searched again with the others at their recommended scales may find a lower highest safe
scale; then that value, its TCP speed and the bound that limits it are what every output gives (assessment.json,
segment_speeds.csv, report.md, report.html), with the round that decided it, and the first round's value only
labelled as such; a refinement that finds more changes nothing. Unit: which round decides. End to end, on the
UR5e's pick-and-place without its return home, case B, with synthetic runs (tests/synthetic_runs.py: the
assessment's whole path, each run's contacts a formula of its scales), where segment 2's safe scale falls once
segment 1 runs at its recommended 1.0, so the recommendation's re-run is over a limit and the refinement lowers
segment 2, and segment 4's rises once segment 2 runs faster, which the refinement must not give. (The real run of
that task no longer refines: its untouched segment 3 is not exercised and keeps the scenario's speed, so the re-run
never drives it at the full speed that made segment 4 invalid; that run still gives the cycle time's sign.)"""

from __future__ import annotations

import csv
import dataclasses
from html.parser import HTMLParser

import pytest
from synthetic_runs import synthetic

import vphri_mj
from vphri_mj import resolve
from vphri_mj.studies.assess import assess as A
from vphri_mj.studies.assess.records import NOT_REACHED
from vphri_mj.studies.assess.rounds import decide
from vphri_mj.studies.assess.scales import at_scales, tcp_peaks_mm_s
from vphri_mj.studies.assess.search import Outcome, Verdict, highest_safe
from vphri_mj.studies.assess.write import write_assessment


def _search(case: str, threshold: float | None, segment: int = 0) -> A.Search:
    """A search whose runs are safe up to `threshold` (None: none safe; "unreached": never reaches it)."""
    if threshold == "unreached":
        run = lambda a: Outcome(Verdict.INVALID, f"{NOT_REACHED} {segment} (...)")  # noqa: E731
    else:
        run = lambda a: Outcome(Verdict.SAFE if threshold is not None and a <= threshold else Verdict.UNSAFE)  # noqa: E731
    return A.Search(case, segment, highest_safe(run, 0.05, 1.0, 0.05))


def test_a_refinement_decides_only_where_it_lowers_the_value():
    """0.88 first, 0.73 refined: the refinement's; a refinement that finds more (0.95) changes nothing; none
    safe lowers everything; a refinement that never reaches the segment has no say; of two, the lower; a
    refinement of case B leaves case A's value; the recommendation is the lowest decided value."""
    first = [_search("A", 0.97), _search("B", 0.88)]
    assert decide(first, []) == [("search", first[0]), ("search", first[1])]
    low, high = _search("B", 0.73), _search("B", 0.95)
    assert [label for label, _ in decide(first, [(1, (), low)])] == ["search", "refinement 1"]
    assert decide(first, [(1, (), low)])[1][1] is low
    assert decide(first, [(1, (), high)]) == [("search", first[0]), ("search", first[1])]
    assert decide(first, [(1, (), _search("B", None))])[1][0] == "refinement 1"
    assert decide(first, [(1, (), _search("B", "unreached"))])[1][0] == "search"
    none = [_search("A", None)]  # no safe scale: a refinement (e.g. of some body parts only) cannot raise it
    assert decide(none, [(1, (), _search("A", 0.05))]) == [("search", none[0])]
    assert A.recommend([s for _, s in decide(none, [(1, (), _search("A", 0.05))])], 1) == [None]
    lower = _search("B", 0.6)
    assert decide(first, [(1, (), low), (2, (), lower)])[1] == ("refinement 2", lower)
    assert decide(first, [(1, (), lower), (2, (), low)])[1] == ("refinement 1", lower)
    assert decide(first, [(1, (), _search("B", 0.5, segment=1))])[1][0] == "search"  # another segment's
    assert A.recommend([s for _, s in decide(first, [(1, (), low)])], 1) == [low.result.safe_scale]


def ur5e_to_the_place():
    """ur5e-pick-place-B without its return home: five segments, the fifth down onto the clamped hand."""
    cfg = vphri_mj.preset("ur5e-pick-place-B")
    task = dataclasses.replace(cfg.task, waypoints=cfg.task.waypoints[:5], joints=None, durations=None,
                               return_home=False)
    return resolve(dataclasses.replace(cfg, name="ur5e-place-B", task=task, duration=None)).config


@pytest.fixture(scope="module")
def refined(tmp_path_factory):
    out = tmp_path_factory.mktemp("assess-refine") / "out"
    # A coarse tolerance (2 + 2 bisections a search): 16 runs, about 5 s.
    return write_assessment(ur5e_to_the_place(), out, cases=("B",), tol=0.3)


class _Tables(HTMLParser):
    """The cells' text of every `table.data` of an HTML page, row by row (the body rows only)."""

    def __init__(self):
        super().__init__()
        self.tables, self.row, self.cell, self.data, self.body = [], None, None, False, False

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.data = ("class", "data") in attrs
            if self.data:
                self.tables.append([])
        elif tag == "tbody":
            self.body = True
        elif self.data and self.body and tag == "tr":
            self.row = []
        elif self.row is not None and tag == "td":
            self.cell = ""

    def handle_endtag(self, tag):
        if tag == "td" and self.cell is not None:
            self.row.append(self.cell)
            self.cell = None
        elif tag == "tr" and self.row is not None:
            self.tables[-1].append(self.row)
            self.row = None
        elif tag == "tbody":
            self.body = False
        elif tag == "table":
            self.data = False

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data


def html_tables(text: str) -> list[list[list[str]]]:
    parser = _Tables()
    parser.feed(text)
    return parser.tables


def md_rows(text: str, first: str) -> list[list[str]]:
    """The rows of report.md's table whose header begins `| first |`, unescaped, cell by cell."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith(f"| {first} |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip().replace("\\", "") for c in line.strip("|").split(" | ")])
    return rows


@pytest.fixture(scope="module")
def synthetic_refined(tmp_path_factory):
    """ur5e_to_the_place in case B on synthetic runs (tests/synthetic_runs.py: segment 2's safe scale falls once
    segment 1 runs faster; segment 4's rises once segment 2 does), to the default tolerance: (out, doc, a, cfg)."""
    with pytest.MonkeyPatch.context() as mp:
        synthetic(mp)
        cfg = ur5e_to_the_place()
        out, doc, a = write_assessment(cfg, tmp_path_factory.mktemp("assess-synthetic") / "out", cases=("B",))
    return out, doc, a, cfg


def test_a_refined_scale_is_what_every_output_gives(synthetic_refined):
    """Segment 2 lowered by the refinement (searched again with segment 1 at its recommended 1.0, not the
    scenario's 0.5): the CSV row, the JSON entry and both reports give the refinement's value, its TCP speed and its
    own bound (not the first round's), and say that refinement 1 decided it; the first round's value is kept only
    as first_round_highest_safe_scale / the round labelled "search". The other refinements of the round (segments
    1 and 4, where the re-run also made contact) lowered nothing, and decide nothing."""
    out, doc, _, cfg = synthetic_refined
    assert [(r["round"], r["case"], r["segment"]) for r in doc["refinements"]] == [(1, "B", 1), (1, "B", 2),
                                                                                   (1, "B", 4)]
    (r,) = [r for r in doc["refinements"] if r["now"] != r["was"]]
    assert r["segment"] == 2 and r["now"] < r["was"]
    # the synthetic ratio s2 (1 + s1) / 1.2: safe to 0.8 with s1 = 0.5, to 0.6 with s1 = 1, each to the tolerance
    assert r["was"] == pytest.approx(0.8, abs=A.TOL) and r["was"] <= 0.8
    assert r["now"] == pytest.approx(0.6, abs=A.TOL) and r["now"] <= 0.6
    assert r["others_at"] == [0.5, 1.0, r["was"], 0.5, doc["segments"][4]["recommended_scale"]]
    assert r["now"] == doc["segments"][2]["recommended_scale"]
    rows = {(row["segment"], row["case"]): row for row in csv.DictReader((out / "segment_speeds.csv").open())}
    row = rows["2", "B"]
    assert float(row["highest_safe_scale"]) == r["now"] and float(row["recommended_scale"]) == r["now"]
    assert row["bounded_by"] == r["bounded_by"]["reason"]
    assert r["highest_safe_scale"] == r["now"]
    assert row["decided_by"] == "refinement 1" and float(row["first_round_highest_safe_scale"]) == r["was"]
    # The TCP speed is that of the refined scale (the desired motion's peak in segment 2).
    seg = doc["segments"][2]
    tcp = tcp_peaks_mm_s(at_scales(cfg, "B", (0.5, 0.5, r["now"], 0.5, 0.5)))[2]
    assert float(row["tcp_speed_mm_s"]) == pytest.approx(tcp, rel=1e-12)
    # The recommendation's is sampled over the recommended task (the others at theirs, another time grid): to the
    # 0.1 % assess.tcp_peaks_mm_s resolves a peak to.
    assert seg["recommended_tcp_speed_mm_s"] == pytest.approx(tcp, rel=1e-3)
    c = seg["cases"]["B"]
    assert (c["highest_safe_scale"], c["bounded_by"], c["decided_by"]) == (r["now"], r["bounded_by"], "refinement 1")
    assert c["tcp_speed_mm_s"] == pytest.approx(tcp, rel=1e-12)
    assert [x["round"] for x in c["rounds"]] == ["search", "refinement 1"]
    assert c["rounds"][0]["highest_safe_scale"] == r["was"] and c["rounds"][0]["others_at"] == [0.5] * 5
    assert c["rounds"][1]["others_at"] == r["others_at"]
    assert c["runs"] == sum(x["runs"] for x in c["rounds"]) == len(c["evaluations"])
    assert {e["round"] for e in c["evaluations"]} == {"search", "refinement 1"}
    # Every other segment: decided by the search, the CSV's first round equal to its value.
    for (k, _), other in rows.items():
        if k != "2":
            assert other["decided_by"] == "search" and other["first_round_highest_safe_scale"] == \
                other["highest_safe_scale"]
    # report.md and report.html: the decision's row 2 (speed to set, scale, bounding case, body part, bound) and
    # the per-case table's row (segment 2, case B) give the refinement's value and bound; the first round's bound
    # is nowhere.
    first_bound = c["rounds"][0]["bounded_by"]["reason"]
    assert first_bound != r["bounded_by"]["reason"]
    b = r["bounded_by"]
    part = f"{b['body_part']} ({b['body_region']}, {b['mount']})"
    decision = ["2", "w1\u00a0→\u00a0w2", "set", f"{seg['recommended_tcp_speed_mm_s']:.0f}", f"{r['now']:.3f}", "B",
                part, b["reason"]]
    per_case = ["2", "B", "found", f"{r['now']:.4f}", f"{tcp:.0f}", b["reason"], "refinement 1", f"{r['was']:.4f}"]
    md = (out / "report.md").read_text()
    assert md_rows(md, "segment | move")[2] == decision
    assert md_rows(md, "segment | case")[2] == per_case
    html = (out / "report.html").read_text()
    rows = [row for t in html_tables(html) for row in t]
    assert decision in rows and per_case in rows
    assert first_bound not in md and first_bound not in html


def test_a_refinement_that_finds_more_keeps_the_first_value(synthetic_refined):
    """Segment 4's refinement, with segment 2 at its first recommendation (0.79), finds a higher safe scale
    (the synthetic 1.5 s4 / (0.5 + s2): 0.85) than the first round (2/3 with segment 2 at 0.5): the value stays
    the first round's, decided by the search, in the recommendation and in recommended.toml."""
    out, doc, a, _ = synthetic_refined
    (r,) = [r for r in doc["refinements"] if r["segment"] == 4]
    assert r["highest_safe_scale"] > r["was"] == r["now"]
    assert r["was"] == pytest.approx(2 / 3, abs=A.TOL) and r["was"] <= 2 / 3
    c = doc["segments"][4]["cases"]["B"]
    assert c["decided_by"] == "search" and c["highest_safe_scale"] == r["was"]
    assert doc["segments"][4]["recommended_scale"] == r["was"] == a.recommended_config.task.segment_speed_scales[4]
    for r in doc["refinements"]:  # no refinement raises a value
        assert r["now"] is None or (r["was"] is not None and r["now"] <= r["was"]), r


@pytest.mark.slow
def test_the_cycle_time_change_is_recommended_minus_scenario(refined):
    """Faster at the recommendation: the change is negative, and the report calls it a change, not a cost."""
    out, doc, _ = refined
    ct = doc["cycle_time_s"]
    assert ct["change"] == ct["recommended"] - ct["scenario"] < 0
    md = (out / "report.md").read_text()
    assert f"**cycle time change, recommended - scenario \\[s\\] (negative: faster):** {ct['change']:.4g}" in md
    assert "cost" not in md

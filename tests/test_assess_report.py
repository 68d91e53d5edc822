"""The assessment report's decision, on a synthetic assessment (no run made): the speed to set per segment with
the case and body part that bound it, the segments not exercised listed as such (never a speed), a body part
still clamped at the end of the re-run named as trapped (never "within the limits"), both limits of every
criterion shown per region (force and pressure, transient and quasi-static), the warnings once with their
counts, long texts folded into the appendix, and the worst-episode figure naming its episode and drawing both
limits under labels of their own."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from vphri_mj.studies.assess import assessment as AS
from vphri_mj.studies.assess.figures import UNTOUCHED, margin_of, risk_map, worst_figure
from vphri_mj.studies.assess.records import EpisodeRecord, PartRecord, RunRecord
from vphri_mj.studies.assess.report import region_rows
from vphri_mj.studies.assess.report_decision import (
    FOLD_AT,
    Notes,
    decision_rows,
    decision_section,
    rerun_rows,
    trapped,
)
from vphri_mj.studies.assess.search import Evaluation, Outcome, SearchResult, Status, Verdict

#: What a run's warning says, and how many runs said it (the assessment's warnings).
WARNINGS = (("PD on the rotor of shoulder_lift_joint: stability number 0.64 > 0.5, integrated coarsely", 45),)
#: A divergence's diagnosis as long as the real ones (about a thousand characters).
DIVERGED = ("invalid run: diverged: SimulationError: the simulation became unstable at t = 0.5130 s (step 513): "
            + "link speed of wrist_3_joint = 101. " * 30)
HAND_EPISODE = {"start_s": 5.458, "end_s": 8.994, "kind": "quasi-static", "transient_peak_N": 112.4,
                "transient_limit_N": 280.0, "peak_force_N": 10.1, "limit_N": 140, "transient_peak_pressure_N_per_cm2":
                86.7, "transient_pressure_limit_N_per_cm2": 380.0, "peak_pressure_N_per_cm2": 38.8,
                "pressure_limit_N_per_cm2": 190.0, "within": True, "ratio": 0.401, "governing_limit":
                "force transient", "contact_permitted": True}


class _Later(AS.Assessment):
    """The assessment as it reads once it says which segments are not exercised and which warnings the runs
    gave (the report reads both with getattr); where Assessment gives them itself, it is used as it is."""

    @property
    def not_exercised(self):
        return tuple(s.index for s in self.segments
                     if all(not (e.outcome.detail or {}).get("touched", True)
                            for cs in s.cases for r in cs.rounds for e in r.search.result.evaluations))

    @property
    def warnings(self):
        return WARNINGS


def _search(case, seg, status, scale, bound, evaluations=()):
    result = SearchResult(status, 0.05, 1.0, 0.05, scale, bound, tuple(evaluations) or ((bound,) if bound else ()),
                          ())
    return AS.Search(case, seg, result)


def _cs(search):
    return AS.CaseSegment(search.case, search.segment, (AS.Round("search", (0.5,) * 3, search, None),), "search")


def _final(case, released, verdict="safe by construction: a valid run, every body part within its limits"):
    ep = EpisodeRecord(0, 5.458, 5.458, True, 0.401, "force transient", True, None, dict(HAND_EPISODE))
    part = PartRecord("wall", "hand", "clamped", True, (ep,), released)
    run = RunRecord(f"{case}:final", True, (), (part,), 9.0, True, verdict)
    worst = AS.WorstEpisode("wall", "wall", "hand", "clamped", "wall", None, True, "", True, dict(HAND_EPISODE))
    return AS.FinalRun(case, {case: run}, AS.FinalVerdict(True, True, True, verdict, ()), (worst,), worst)


def synthetic(later: bool = True):
    """Three segments: 0 found at 0.6 in case A (the hand's episode bounds it), 1 touched by no run (not
    exercised), 2 with no safe speed in case B (an invalid run whose reason is a thousand characters long);
    the re-run: case A holds the clamped hand to the end (trapped), case B releases it."""
    hit = Evaluation(0.65, Outcome(Verdict.UNSAFE, "wall (hand, clamped), episode 0: force transient at 1.02 x its "
                                   "limit", 1.02, {"body_part": "wall", "body_region": "hand", "mount": "clamped",
                                                   "run": "A:0.65", "valid": True, "touched": True}))
    idle = Evaluation(1.0, Outcome(Verdict.SAFE, "no contact in the segment", 0.0,
                                   {"run": "x", "valid": True, "touched": False}))
    broke = Evaluation(0.05, Outcome(Verdict.INVALID, DIVERGED, None, {"run": "B:0.05", "valid": False,
                                                                        "touched": True}))
    segs = (
        AS.Segment(0, 0.5, 300.0, 0.6, 350.0, (_cs(_search("A", 0, Status.FOUND, 0.6, hit)),
                                                _cs(_search("B", 0, Status.ALL_SAFE, 1.0, None, (idle,))))),
        AS.Segment(1, 0.5, 250.0, 1.0, 500.0, (_cs(_search("A", 1, Status.ALL_SAFE, 1.0, None, (idle,))),
                                                _cs(_search("B", 1, Status.ALL_SAFE, 1.0, None, (idle,))))),
        AS.Segment(2, 0.5, 280.0, None, None, (_cs(_search("A", 2, Status.ALL_SAFE, 1.0, None, (hit,))),
                                                _cs(_search("B", 2, Status.NONE_SAFE, None, broke)))),
    )
    cfg = SimpleNamespace(name="synthetic", task=SimpleNamespace(waypoints=((0, 0, 0), (1, 0, 0)), return_home=True))
    fields = dict(config=cfg, cases=("A", "B"), lo=0.05, hi=1.0, tol=0.05, base=(0.5,) * 3, parts=None,
                  screening_runs=0, segments=segs, refinements=(), finals={"A": _final("A", False),
                                                                            "B": _final("B", True)},
                  recommended_config=cfg, cycle_time_s=(10.0, 9.0), runs=5, runs_in_process=2, run_counts=None,
                  wall_time_s=1.0)
    names = {f.name for f in dataclasses.fields(AS.Assessment)}
    if "warnings" in names:
        fields["warnings"] = WARNINGS if later else ()
    if not later:
        return AS.Assessment(**fields)
    return AS.Assessment(**fields) if hasattr(AS.Assessment, "not_exercised") else _Later(**fields)


def test_the_decision_per_segment():
    rows = decision_rows(synthetic(), Notes())
    assert [r[:3] for r in rows] == [(0, "home\u00a0→\u00a0w0", "set"), (1, "w0\u00a0→\u00a0w1", "not exercised"),
                                     (2, "w1\u00a0→\u00a0home", "NOT SAFE")]
    assert rows[0][3:7] == (350.0, 0.6, "A", "wall (hand, clamped)")
    assert rows[0][7].startswith("wall (hand, clamped), episode 0: force transient at 1.02")
    # Not exercised: no speed to set, no bounding case, the scenario's speed said with its condition.
    assert rows[1][3:7] == (None, None, None, None) and rows[1][7].startswith("untested: the scenario's 250 mm/s only")
    assert rows[2][3:6] == (None, None, "B") and rows[2][6] == "none: an invalid run"


def test_an_untested_segment_is_listed_not_recommended():
    text = " ".join(b.text for b in decision_section(synthetic(), Notes()).blocks if hasattr(b, "text"))
    assert "Not exercised: segments 1:" in text and "no recommended speed" in text
    assert "NOT SAFE: segments 2 have no safe speed" in text
    # Before the assessment says which segments are not exercised, the report says nothing of it.
    plain = synthetic(later=False)
    if not hasattr(AS.Assessment, "not_exercised"):
        assert decision_rows(plain, Notes())[1][2] == "set"


def test_a_part_clamped_at_the_end_is_trapped_not_within():
    a = synthetic()
    assert trapped(a.finals["A"]) == ["wall (hand, clamped): still clamped at the end, quasi-static peak 10.1 N, "
                                      "from 5.46 s to the end (8.99 s)"]
    # With the worst episode's series (the part's own), the force at the run's end.
    t = np.linspace(5.0, 9.0, 5)
    held = dataclasses.replace(a.finals["A"], series=AS.Series(t, np.array([0, 0, 9.0, 9.5, 10.0]), 0 * t))
    assert trapped(held) == ["wall (hand, clamped): still clamped at the end at 10.0 N, from 5.46 s to the end "
                             "(8.99 s)"]
    assert trapped(a.finals["B"]) == []
    (case_a, finding, text, _), (case_b, finding_b, text_b, _) = rerun_rows(a, Notes())
    assert (case_a, finding) == ("A", "trapped (1)") and text.startswith("TRAPPED: wall (hand, clamped)")
    assert "within" not in text and "safe by construction" not in text
    assert (case_b, finding_b) == ("B", "safe where exercised") and "within its limits" in text_b  # segment 1 untested
    rows = region_rows(a)["hand"]
    assert rows[0][7].startswith("TRAPPED: wall still clamped at the end")
    assert rows[1][7] == "within: force transient (wall)"


def test_a_part_struck_again_and_again_says_how_often():
    """A part struck several times (case B's wrist bouncing on a clamped hand: seven transient episodes, none
    detected) is judged by its worst strike, and its finding says how many there were; one episode, nothing
    added."""
    a = synthetic()
    final = a.finals["B"]
    run = final.runs["B"]
    eps = tuple(EpisodeRecord(k, 5.458 + 0.15 * k, 5.458 + 0.15 * k, True, 0.401, "force transient", True, None,
                              dict(HAND_EPISODE, start_s=5.458 + 0.15 * k)) for k in range(3))
    part = dataclasses.replace(run.parts[0], episodes=eps)
    struck = dataclasses.replace(a, finals={**a.finals, "B": dataclasses.replace(
        final, runs={"B": dataclasses.replace(run, parts=(part,))})})
    assert region_rows(struck)["hand"][1][7] == "within: force transient (wall); 3 contact episodes"
    assert region_rows(a)["hand"][1][7] == "within: force transient (wall)"


def test_both_limits_per_region():
    """Every criterion's worst value beside its limit (Annex A's hand: 280 N transient and 140 N quasi-static when
    clamped, 380 and 190 N/cm² of pressure), not only the governing one."""
    (_, row) = region_rows(synthetic())["hand"]
    assert row[:6] == ("clamped", "B", "112\u00a0/\u00a0280", "10\u00a0/\u00a0140", "87\u00a0/\u00a0380",
                       "39\u00a0/\u00a0190")
    assert row[6] == pytest.approx(1 - 0.401) and row[7].startswith("within: force transient")


def test_warnings_once_with_counts_and_long_texts_folded():
    notes = Notes()
    section = decision_section(synthetic(), notes)
    tables = [b for b in section.blocks if hasattr(b, "header")]
    assert tables[-1].header == ("warning", "runs") and tables[-1].rows == WARNINGS
    cells = [c for t in tables for r in t.cells() for c in r]
    folded = [c for c in cells if "(note 1)" in c]
    assert folded and all(len(c) <= FOLD_AT for c in cells)
    assert list(notes.texts) == [DIVERGED]
    (note,) = notes.section().blocks
    assert note.text == DIVERGED and note.caption == "Note 1"


def test_the_worst_episode_figure_names_it_and_draws_both_limits():
    t = np.arange(5.2, 9.0, 0.001)
    series = AS.Series(t, np.where(t > 5.458, 10.0, 0.0), np.where(t > 5.458, 38.0, 0.0))
    fig = worst_figure("A", series, dict(HAND_EPISODE), "wall", "hand", "clamped", 0)
    top, low = fig.axes[:2]
    assert "case A: wall (hand, clamped), episode 0 (5.46-8.99 s)" in top.get_title()
    for ax, transient, quasi in ((top, "280 N", "140 N"), (low, "380 N/cm²", "190 N/cm²")):
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        limits = [x for x in labels if "limit" in x]
        assert len(limits) == 2 and len(set(limits)) == 2
        assert any(x.startswith(f"transient limit ({transient}") for x in limits)
        assert any(x.startswith(f"quasi-static limit ({quasi}") for x in limits)
        lines = sorted(float(line.get_ydata()[0]) for line in ax.get_lines() if list(line.get_xdata()) == [0, 1])
        assert lines == sorted({280.0: [140.0, 280.0], 380.0: [190.0, 380.0]}[float(transient.split()[0])])


def test_safe_to_the_top_names_the_cases_that_tested_it_never_every_case():
    """A segment safe to the top of the bracket in case A, where case B touched no body part in it, is safe in A:
    the row names A and says B was not exercised (not "in every case")."""
    touched = Evaluation(1.0, Outcome(Verdict.SAFE, "wall (hand, clamped), episode 0 within its limits", 0.5,
                                      {"body_part": "wall", "run": "A:1", "valid": True, "touched": True}))
    idle = Evaluation(1.0, Outcome(Verdict.SAFE, "no contact in the segment", 0.0,
                                   {"run": "B:1", "valid": True, "touched": False}))
    seg = AS.Segment(0, 0.5, 300.0, 1.0, 600.0, (_cs(_search("A", 0, Status.ALL_SAFE, 1.0, None, (touched,))),
                                                  _cs(_search("B", 0, Status.ALL_SAFE, 1.0, None, (idle,)))))
    a = dataclasses.replace(synthetic(), segments=(seg,))
    ((*_, why),) = decision_rows(a, Notes())
    assert why.startswith("safe to the top of the bracket, the rated joint limits, in A (")
    assert why.endswith("; not exercised in B") and "every case" not in why
    both = dataclasses.replace(seg, cases=(seg.cases[0], dataclasses.replace(seg.cases[0], case="B")))
    ((*_, why),) = decision_rows(dataclasses.replace(a, segments=(both,)), Notes())
    assert why == "safe to the top of the bracket, the rated joint limits, in every case"


def test_an_untouched_part_has_no_margin_and_is_drawn_untested_not_green():
    """A valid run that never touched its body part tested nothing: no margin (not 100 %), and the risk map
    fills its cell with the untested grey, not the colour scale's green."""
    a = synthetic()
    hit = a.finals["A"].worst
    idle = dataclasses.replace(hit, body_part="arm", run_part="arm", body_region="upper arm", position="arm",
                               within_limits=True, episode=None)
    assert margin_of(hit) == pytest.approx(1.0 - HAND_EPISODE["ratio"]) and margin_of(idle) is None
    final = dataclasses.replace(a.finals["A"], worst_episodes=(hit, idle))
    fig = risk_map(dataclasses.replace(a, finals={"A": final}))
    from matplotlib.colors import to_rgba
    fills = [p.get_facecolor() for p in fig.axes[0].patches]
    assert to_rgba(UNTOUCHED) in fills
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts == [f"{1.0 - HAND_EPISODE['ratio']:.0%}"]  # one margin written: the touched hand's


def test_the_assumptions_state_the_safety_system_with_per_joint_and_switched_off_limits():
    """The safety system's limits as the scenario holds them: one number, one per joint (joint speeds) or a word
    ("off": the stopping time and distance limits); the factory UR3 limits of ur3-pick-place-B-safety."""
    import vphri_mj
    from vphri_mj.scenario.resolve import resolve
    from vphri_mj.studies.assess.report_assessed import safety_said

    cfg = resolve(vphri_mj.preset("ur3-pick-place-B-safety")).config
    said = safety_said(cfg)
    assert said.startswith("on, stop category 0: ")
    assert "joint_speed_limit_deg_s = 180, 180, 180, 360, 360, 360" in said
    assert "tcp_force_limit_N = 150" in said and "stopping_time_limit_ms = off" in said
    assert safety_said(resolve(vphri_mj.preset("paper-B")).config).startswith("off")  # the paper's idealised arm


def test_the_speeds_per_segment_in_a_word():
    """The body's speed table: a row per segment, a column per case: the scale (a bound below the bracket's top),
    "whole bracket" where the top is safe, "not exercised" where no run touched a part, and where no scale is safe
    whether the bottom of the bracket was OVER or invalid."""
    from vphri_mj.studies.assess.report_summary import speed_header, speed_rows

    a = synthetic()
    assert speed_header(a) == ("segment", "case A: scale [-] (TCP)", "case B: scale [-] (TCP)")
    assert speed_rows(a) == ((0, "0.600", "not exercised"), (1, "not exercised", "not exercised"),
                             (2, "1.000, whole bracket", "no safe scale (invalid at 0.05)"))


def _worst(name, ratio=None, valid=True, crit="force transient", position="0.5 along"):
    ep = None if ratio is None else {**HAND_EPISODE, "ratio": ratio, "governing_limit": crit}
    return AS.WorstEpisode(name, "wall", "hand", "clamped", position, 0.5, valid, "" if valid else "diverged",
                           None if not valid else (ratio is None or ratio <= 1.0), ep)


def test_a_region_s_worst_finding_names_trapped_and_invalid_runs_and_reads_true():
    """One cell of the body's verdict table: the worst of a region and mount's parts, OVER or within with the
    ratio printed to the digits that keep it on its side of 1 (1.004 is OVER, never "OVER 1.00"), the criterion and
    where; the runs that left a part trapped and those that were invalid, counted; untouched parts untested."""
    from vphri_mj.studies.assess.report_summary import finding

    ws = [_worst("a", 0.5), _worst("b", 1.004, crit="force quasi-static", position="0.7 along"), _worst("c"),
          _worst("d", valid=False)]
    assert finding(ws, {"a"}) == "TRAPPED 1/4; OVER 1.004\u00a0x F q.-s. at 0.7; 1/4 invalid"
    assert finding(ws[:1], set()) == "within 0.50\u00a0x F trans. at 0.5"
    assert finding([_worst("f", 2.9, crit="no transient contact")], set()) == \
        "OVER 2.90\u00a0x no contact permitted at 0.5"
    assert finding([_worst("c")], set()) == "not touched (untested)"
    assert finding([_worst("e", 1 + 1e-12)], set()) == "OVER 1.000000000001\u00a0x F trans. at 0.5"  # 6 digits: repr
    assert finding([_worst("d", valid=False)], {"d"}) == "no valid run; 1/1 invalid"


def test_the_worst_episode_title_stays_inside_the_figure():
    """A free face's episode: its reason (no transient contact permitted, ISO/TS 15066 Annex A) is a long line;
    drawn, the title's box lies inside the figure's (it ran off its right edge when not folded)."""
    t = np.arange(1.0, 3.0, 0.001)
    series = AS.Series(t, np.where(t > 1.3, 60.0, 0.0), np.where(t > 1.3, 20.0, 0.0))
    face = {"start_s": 1.3, "end_s": 1.6, "kind": "transient", "transient_peak_N": 60.0, "transient_limit_N": 0.0,
            "peak_force_N": 60.0, "limit_N": 0.0, "within": False, "ratio": math.inf, "contact_permitted": False,
            "governing_limit": "force transient",
            "reason": "ISO/TS 15066 permits no transient contact with the face (free): any contact is over the limit"}
    fig = worst_figure("B", series, face, "generated_face_free_12", "face", "free", 0)
    fig.canvas.draw()
    box = fig.axes[0].title.get_window_extent()
    page = fig.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1, (box, page)
    assert "no transient contact with the face" in fig.axes[0].get_title().replace("\n", " ")

"""`vphri assess` never calls untested "safe": a segment in which no run touched a body part is "not-exercised"
(no highest safe scale, no recommendation, the scenario's speed kept and said); an invalid run is charged to the
segment it broke in, as a contact episode is; every warning a run gives is counted once; a reason too long for a
table cell is folded, its full text kept for the appendix. Unit tests on synthetic records (studies/assess/
records.py, assessment.py, rounds.py); the refusals of a body part in mm or out of reach on the shipped UR5e."""

from __future__ import annotations

import dataclasses
import json
import logging
from types import SimpleNamespace

import pytest

import vphri_mj
from vphri_mj import resolve
from vphri_mj.core.errors import ConfigError
from vphri_mj.scenario.parts import BodyConfig, WallConfig
from vphri_mj.studies.assess import assess as A
from vphri_mj.studies.assess.assessment import NOT_EXERCISED, UNTOUCHED, CaseSegment, Round, Segment, final_verdict
from vphri_mj.studies.assess.reach import TOOL_MARGIN_M, check_reach, unreachable
from vphri_mj.studies.assess.records import (
    FOLD_AT,
    EpisodeRecord,
    PartRecord,
    RunRecord,
    captured_warnings,
    folded,
    segment_of,
    segment_outcome,
    touched,
    touched_count,
)
from vphri_mj.studies.assess.rounds import decide
from vphri_mj.studies.assess.search import Status, Verdict, highest_safe

WIN = [(0.0, 1.0, 1.25), (1.25, 2.0, 2.25), (2.25, 3.0, float("inf"))]  # three segments, 0.25 s dwells [s]
OVERSPEED = "joint speed: wrist_1_joint reached 4.39 rad/s, 1.40x its rated 3.14 rad/s"


def _ep(start, within=True, ratio=0.5, index=0):
    return EpisodeRecord(index, start, start, within, ratio, "force transient", True, None, {"kind": "transient"})


def _rec(eps=(), reasons=(), times=(), end=3.5, key="k"):
    return RunRecord(key, not reasons, tuple(reasons), (PartRecord("hand", "hand", "clamped", None, tuple(eps)),),
                     end, reason_times_interp_s=tuple(times))


def _search(case, segment, run) -> A.Search:
    return A.Search(case, segment, highest_safe(run, 0.05, 1.0, 0.05))


def _of(rec_at, segment):
    """run(scale) of segment `segment` from records: rec_at(scale) -> RunRecord, judged by segment_outcome."""
    return lambda a: segment_outcome(rec_at(a), WIN, segment, {"run": f"r{a:g}", "valid": rec_at(a).valid})


# -- not exercised ------------------------------------------------------------------------------------------------

def test_a_run_says_whether_it_touched_the_segment():
    rec = _rec([_ep(1.1), _ep(2.3, index=1)])
    assert [segment_outcome(rec, WIN, i, {}).detail["touched"] for i in range(3)] == [True, False, True]
    # touched even where the run gives no verdict (an invalid run's episodes still say the part is within reach)
    bad = _rec([_ep(1.1)], reasons=[OVERSPEED], times=[0.5])
    assert segment_outcome(bad, WIN, 0, {}).detail["touched"] is True


def test_a_search_that_touched_nothing_is_not_exercised_never_safe():
    """Every run safe with no contact: the old "whole bracket safe" (all-safe, scale 1) is now not-exercised, with no
    highest safe scale, and it has no say in the recommendation; one run with a contact makes it exercised."""
    untouched = _search("B", 1, _of(lambda a: _rec(), 1))
    assert untouched.result.status is Status.ALL_SAFE  # what the bisection alone says
    assert not untouched.exercised and untouched.status == NOT_EXERCISED and untouched.safe_scale is None
    assert untouched.said == ("not exercised: no body part touched in the segment in the search's 2 runs: no "
                              "highest safe scale (not tested)")
    assert "safe" not in untouched.said.replace("highest safe scale", "")
    assert A.recommend([untouched], 2) == [None, None]
    hit = _search("B", 1, _of(lambda a: _rec([_ep(1.5, within=a <= 0.5, ratio=a / 0.5)]), 1))
    assert hit.exercised and hit.status == "found" and 0.45 <= hit.safe_scale <= 0.5
    assert A.recommend([untouched, hit], 2)[1] == hit.safe_scale


def test_a_segment_exercised_in_one_case_is_exercised_and_says_which():
    """Case A touches the hand in segment 1, case B never does: the segment is exercised (in A), its
    recommendation A's; case B's row is not-exercised, no scale; a segment no case touched is NOT_EXERCISED, its
    note says it was not tested, and the Assessment lists it."""
    a = _search("A", 1, _of(lambda s: _rec([_ep(1.5, within=s <= 0.6, ratio=s / 0.6)]), 1))
    b = _search("B", 1, _of(lambda s: _rec(), 1))

    def segment(i, searches):
        cases = tuple(CaseSegment(s.case, i, (Round("search", (0.5,) * 3, s, None),), "search") for s in searches)
        rec = A.recommend(searches, 3)[i]
        return Segment(i, 0.5, 300.0, rec, None if rec is None else 400.0, cases)

    one = segment(1, [a, b])
    assert one.exercised_in == ("A",) and one.status == "recommended" and one.recommended_scale == a.safe_scale
    assert b.status == NOT_EXERCISED
    zero = segment(0, [_search("A", 0, _of(lambda s: _rec(), 0)), _search("B", 0, _of(lambda s: _rec(), 0))])
    assert zero.status == NOT_EXERCISED and zero.recommended_scale is None
    assert zero.note == "not exercised: no run of any case touched a body part in it; the scenario's speed kept"
    assessment = SimpleNamespace(segments=(zero, one))
    assert A.Assessment.not_exercised.fget(assessment) == (0,)


def test_a_refinement_that_touched_nothing_has_no_say():
    """A refinement whose runs never touched the segment (all "safe" without contact) does not decide it."""
    first = [_search("B", 1, _of(lambda s: _rec([_ep(1.5, within=s <= 0.6, ratio=s / 0.6)]), 1))]
    empty = _search("B", 1, _of(lambda s: _rec(), 1))
    assert decide(first, [(1, (), empty)])[0][0] == "search"


def test_generated_parts_count_the_parts_touched_in_a_segment():
    """The generated-parts path: a segment's screening runs at the scenario's speeds decide whether it was
    touched (touched_count); with none touched the search is not-exercised, its note says so."""
    parts = [SimpleNamespace(name="p1"), SimpleNamespace(name="p2")]
    records = {"p1": _rec([_ep(0.5)]), "p2": _rec()}
    assert [touched_count(records, parts, WIN, i) for i in range(3)] == [1, 0, 0]
    reached, subjects = touched(records, parts, WIN, 1)
    assert len(reached) == 2 and subjects == []
    s = A.Search("B", 1, A.SearchResult(Status.ALL_SAFE, 0.05, 1.0, 0.05, 1.0, None, (), ()), True, 2, 0,
                 "none of the 2 body parts that reach the segment is touched in it", parts_touched=0)
    assert s.status == NOT_EXERCISED and s.safe_scale is None
    assert A.Search("B", 0, s.result, True, 2, 1, "", parts_touched=1).status == "all-safe"


def test_a_re_run_that_touched_nothing_is_no_verdict_of_safe():
    r = dataclasses.replace(_rec(), within_limits=True, verdict="within the limits")
    assert final_verdict({"B": r}, WIN, generated=False).verdict == UNTOUCHED
    assert final_verdict({"p1": r, "p2": r}, WIN, generated=True).verdict == UNTOUCHED


# -- an invalid run charged where it broke --------------------------------------------------------------------------

def test_an_invalid_run_bounds_the_segment_it_broke_in_not_the_later_ones():
    """The overspeed breaks at 1.6 s of the task's time, in segment 1: segment 1 gets no verdict (INVALID, the
    reason charged there); segment 2, after it, and segment 0, before it, are judged on their own episodes, the
    break said; a reason without a time, or one that holds for the whole run, is charged to every segment."""
    # an invalid run's summary withholds its episodes' verdicts (within None: analysis.summarize.withhold)
    rec = _rec([_ep(0.5, None, ratio=0.4), _ep(2.5, None, ratio=0.7, index=1)], reasons=[OVERSPEED], times=[1.6])
    assert rec.broke_in(WIN) == [1]
    one = segment_outcome(rec, WIN, 1, {})
    assert one.verdict is Verdict.INVALID and one.reason == "invalid run: " + OVERSPEED
    two = segment_outcome(rec, WIN, 2, {})
    assert two.verdict is Verdict.SAFE and two.ratio == 0.7
    assert "the run is invalid from a break in segment 1 (charged there)" in two.reason
    assert segment_outcome(rec, WIN, 0, {}).verdict is Verdict.SAFE
    over = _rec([_ep(2.5, None, ratio=1.2)], reasons=[OVERSPEED], times=[1.6])  # over its limit, judged by its ratio
    assert segment_outcome(over, WIN, 2, {}).verdict is Verdict.UNSAFE
    for times in ((None,), ()):  # a time unknown (or a record of before the times): every segment
        unknown = dataclasses.replace(rec, reason_times_interp_s=times)
        assert all(segment_outcome(unknown, WIN, i, {}).verdict is Verdict.INVALID for i in range(3))
    whole = _rec([_ep(2.5)], reasons=["joint speed: the robot's rated joint speeds are unknown (...)"], times=[0.0])
    assert whole.broke_in(WIN) == [0, 1, 2]


def test_a_break_in_a_dwell_is_the_segment_before_it():
    assert [segment_of(WIN, t) for t in (0.0, 1.1, 1.25, 2.2, 2.25, 9.0, -1.0)] == [0, 0, 1, 1, 2, 2, 0]


def test_the_search_of_a_later_segment_is_not_bounded_by_an_earlier_overspeed():
    """The example of a 7-DoF arm, in records: segment 0 at the scenario's speed overspeeds a joint in every run,
    segment 1 touches the hand with a force proportional to its scale (limit at 0.6). Charged where it broke,
    segment 1's search finds 0.6 to the tolerance (before: every run invalid, "no safe speed"); segment 0's own
    search is bounded by its runs that break in it."""
    def run(a):
        return _rec([_ep(1.5, within=None, ratio=a / 0.6)], reasons=[OVERSPEED], times=[0.7])

    later = _search("B", 1, _of(run, 1))
    assert later.status == "found" and 0.55 <= later.safe_scale <= 0.6 and not later.result.invalid
    earlier = _search("B", 0, _of(run, 0))
    assert earlier.result.status is Status.NONE_SAFE and earlier.result.bound.outcome.verdict is Verdict.INVALID


def test_times_and_warnings_cross_to_a_worker_and_back():
    rec = dataclasses.replace(_rec([_ep(0.5)], reasons=[OVERSPEED], times=[1.6]), warnings=("stability 0.64",))
    back = RunRecord.from_dict(json.loads(json.dumps(rec.as_dict())))
    assert back == rec and back.reason_times_interp_s == (1.6,) and back.warnings == ("stability 0.64",)


# -- warnings, long reasons -----------------------------------------------------------------------------------------

def test_a_run_s_warnings_are_captured_once_each_and_not_printed(capsys):
    log = logging.getLogger("vphri_mj.run.stability")
    with captured_warnings() as warned:
        for _ in range(3):
            log.warning("stability number %.2f > 0.5", 0.64)
        log.warning("another")
        log.info("not a warning")
    assert warned == ["stability number 0.64 > 0.5", "another"]
    assert "stability number" not in capsys.readouterr().err


def test_each_thread_captures_its_own_run_s_warnings(caplog):
    """Two runs in two threads at once (the search threads, a Dask worker's threads): each collects its own
    warnings; a thread that does not capture, meanwhile, logs as before (its record reaches the root's handlers)."""
    import threading

    log = logging.getLogger("vphri_mj.run.stability")
    inside, done = threading.Barrier(3), threading.Barrier(3)
    got = {}

    def run(name):
        with captured_warnings() as warned:
            inside.wait()
            log.warning("from %s", name)
            done.wait()
        got[name] = list(warned)

    threads = [threading.Thread(target=run, args=(n,)) for n in ("one", "two")]
    for t in threads:
        t.start()
    inside.wait()
    with caplog.at_level(logging.WARNING):
        log.warning("from the main thread")
    done.wait()
    for t in threads:
        t.join()
    assert got == {"one": ["from one"], "two": ["from two"]}
    assert [r.getMessage() for r in caplog.records] == ["from the main thread"]
    assert logging.getLogger("vphri_mj").propagate is True  # restored when the last capture ends


def test_every_warning_is_counted_once_per_run():
    """Assessment.warnings: each message once, with the number of distinct runs that gave it, most first."""
    futs = {1: {"warnings": ["a", "b"]}, 2: {"warnings": ["a"]}, 3: {"warnings": []}}
    runner = SimpleNamespace(futures={k: SimpleNamespace(result=lambda v=v: v) for k, v in futs.items()},
                             executor=SimpleNamespace(finished=lambda f: True))
    final = SimpleNamespace(runs={"B": dataclasses.replace(_rec(key="B:final"), warnings=("b", "c"))})
    assert A.warnings_of(runner, {"B": final}) == (("a", 2), ("b", 2), ("c", 1))


def test_a_diverged_run_s_message_is_folded_for_a_table_cell():
    long = "invalid run: diverged: SimulationError: " + "qacc is not finite at step 4512; " * 30
    short, full = folded(long)
    assert full == long and len(short) <= FOLD_AT + 40
    assert short == "invalid run: diverged: SimulationError (the full text: the appendix)"
    assert folded("invalid run: " + OVERSPEED) == ("invalid run: " + OVERSPEED, None)
    said = "highest safe scale 0.5 (tolerance 0.05): 0.55 is invalid (" + long + "); 7 evaluations"
    assert folded(said)[0] == ("highest safe scale 0.5 (tolerance 0.05): 0.55 is invalid (invalid run: diverged: "
                               "SimulationError) (the full text: the appendix)")
    clause = "wall (face, transient), episode 0: no contact permitted (" + "a free head may not be touched " * 9 + ")"
    short, _ = folded(clause + "; 2 evaluations")
    assert short.startswith("wall (face, transient), episode 0: no contact permitted (a free head may")
    assert short.endswith(" ...) (the full text: the appendix)") and len(short) <= FOLD_AT + 40


# -- refusals -------------------------------------------------------------------------------------------------------

PRESET_POS = "pos = [0.6338, -0.1522, 0.1711]"  # ur5e-pick-place-B's hand


def _preset_text() -> str:
    from vphri_mj.scenario.toml import PRESET_DIR

    text = (PRESET_DIR / "ur5e-pick-place-B.toml").read_text()
    assert PRESET_POS in text
    return text


@pytest.mark.parametrize("where", ["wall", "body.hand"])
def test_a_position_typed_in_mm_is_refused_naming_key_value_and_unit(tmp_path, where):
    """A scenario file (or --set) with a body part's coordinate over 10 m: refused, naming the key, the value,
    the unit (metres) and the value read as mm; the same keys in metres, however far, are accepted."""
    text = _preset_text()

    def load(pos="[0.6338, -0.1522, 0.1711]", size="[0.045, 0.015, 0.095]"):
        if where == "wall":
            body = text.replace(PRESET_POS, f"pos = {pos}").replace("size = [0.045, 0.015, 0.095]", f"size = {size}")
        else:
            body = text + f'\n[[body]]\nname = "hand"\npos = {pos}\nsize = {size}\n'
        path = tmp_path / "s.toml"
        path.write_text(body)
        return vphri_mj.load_scenario(path)

    with pytest.raises(ConfigError) as e:
        load(pos="[634, 0, 300]")
    msg = str(e.value)
    assert f"{where}.pos: [634.0, 0.0, 300.0] has 634 m, more than 10 m: the key is in metres (m)" in msg
    assert "[0.634, 0.0, 0.3] m" in msg
    with pytest.raises(ConfigError, match=rf"{where}.size: .* the key is in metres"):
        load(size="[45, 15, 95]")
    load(pos="[9.9, -0.35, 0.25]")  # metres, however far: the unit is plausible (assess then refuses its reach)
    WallConfig(pos=(0.0, 0.0, 1000.0))  # the sweeps' shared free motion moves parts 1 km up: a config may
    BodyConfig(name="hand", pos=(0.0, 0.0, 1000.0))


@pytest.fixture(scope="module")
def ur5e():
    return resolve(vphri_mj.preset("ur5e-pick-place-B")).config


def test_a_body_part_no_motion_can_reach_is_refused_by_assess(ur5e):
    """The shipped hand is within reach; moved to 2.5 m from the UR5e's base (datasheet reach 0.85 m) it is
    refused before anything runs, naming the key, the value and the unit; the bound (the chain straightened out)
    lies above the datasheet reach and below twice it."""
    assert unreachable(ur5e) == []
    far = dataclasses.replace(ur5e, wall=dataclasses.replace(ur5e.wall, pos=(2.5, 0.0, 0.3)))
    ((key, dist, bound),) = unreachable(far)
    assert key == "wall" and dist == pytest.approx(2.5 - 0.045, abs=0.05)
    assert 0.85 < bound - TOOL_MARGIN_M < 1.7
    with pytest.raises(ConfigError, match=r"assess: wall.pos = \[2.5, 0.0, 0.3\] m .* no motion of the arm can "
                                          r"touch it .* Positions are in metres"):
        check_reach(far)
    with pytest.raises(ConfigError, match="no motion of the arm can touch it"):
        A.check(far, ("B",), A.LO, A.HI, A.TOL)
    # just inside the bound: not refused (the bound is a bound, the search then says what it touched)
    near = dataclasses.replace(ur5e, wall=dataclasses.replace(ur5e.wall, pos=(bound - 0.05, 0.0, 0.3)))
    assert unreachable(near) == []


def test_the_unreachable_example_exits_2_from_the_command_line(tmp_path, capsys):
    """A copy of the preset with `pos = [634, 0, 300]` (mm): `vphri assess` exits 2 naming the file and key."""
    from vphri_mj import cli

    path = tmp_path / "mm.toml"
    path.write_text(_preset_text().replace(PRESET_POS, "pos = [634, 0, 300]"))
    assert cli.main(["assess", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: wall.pos: [634.0, 0.0, 300.0] has 634 m" in err and "metres (m)" in err
    assert not (tmp_path / "out").exists()


# -- end to end (slow) ----------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_a_later_segment_is_judged_after_an_earlier_overspeed_on_the_ur5e(ur5e):
    """The issue's 7-DoF example built on a shipped robot: ur5e-pick-place-B, its safety system off, with
    segment 4 (down onto the hand) at the full rated speed, where case B's wrist 1 passes its rated speed
    (4.39 rad/s, 1.40x) in segment 4. Segment 5's search (the others at that speed) is then judged on
    segment 5's own contacts, both its runs invalid from the break in segment 4 (before: every run invalid,
    "no safe speed" in segment 5)."""
    task = dataclasses.replace(ur5e.task, segment_speed_scales=(1.0, 1.0, 1.0, 1.0, 2.0, 1.0, 1.0), durations=None,
                               joints=None)
    # Without the robot's safety system (the rated-speed rule's setting): with it, the joint speed limit stops
    # the swinging wrist and the run is valid.
    idealised = dataclasses.replace(ur5e.safety, enabled=False)
    cfg = resolve(dataclasses.replace(ur5e, task=task, duration=None, safety=idealised)).config
    runner = A.Runner(1, None, None)
    try:
        s = A.search_segment(runner, cfg, "B", 5, A.LO, A.HI, A.TOL)
    finally:
        runner.close()
    assert s.status == "all-safe" and s.safe_scale == 1.0 and s.exercised
    assert [e.outcome.detail["valid"] for e in s.result.evaluations] == [False, False]
    assert all("the run is invalid from a break in segment 4 (charged there)" in e.outcome.reason
               for e in s.result.evaluations)


@pytest.fixture(scope="module")
def ur5e_assessed(tmp_path_factory):
    from vphri_mj.studies.assess.write import write_assessment

    out = tmp_path_factory.mktemp("assess-ur5e") / "out"
    return out, *write_assessment(resolve(vphri_mj.preset("ur5e-pick-place-B")).config, out,
                                  cases=("A", "B", "B-physical"), workers=2)[1:]


@pytest.mark.slow
def test_ur5e_pick_place_segments_no_part_comes_near_are_not_exercised(ur5e_assessed):
    """ur5e-pick-place-B, the whole assessment (47 runs): the hand lies on the place spot, so segments 0-3 (home
    to above the place spot) and 6 (back home) touch it in no run of any case. They are not-exercised in
    assessment.json, segment_speeds.csv, recommended.toml and the report, with no highest safe scale and the
    scenario's 0.5 kept (before: "whole bracket safe", scale 1, segment 3 at 1161 mm/s, segment 6 at 1298 mm/s);
    segment 5 is exercised in B-physical only, and says so per case. The stability warning every run gives
    appears once, with its count."""
    out, doc, a = ur5e_assessed
    assert a.not_exercised == (0, 1, 2, 3, 6) and doc["not_exercised"] == [0, 1, 2, 3, 6]
    for i in (3, 6):
        seg = doc["segments"][i]
        assert seg["status"] == "not-exercised" and seg["recommended_scale"] is None and seg["exercised_in"] == []
        assert all(c["highest_safe_scale"] is None and c["status"] in ("not-exercised", "not-reached")
                   for c in seg["cases"].values())
        assert not any(e["verdict"] == "safe" and e["touched"] for c in seg["cases"].values()
                       for e in c["evaluations"])
    five = doc["segments"][5]
    assert five["exercised_in"] == ["B-physical"] and five["cases"]["B"]["status"] == "not-exercised"
    assert five["cases"]["B-physical"]["exercised"] is True and five["recommended_scale"] is not None
    rows = [r.split(",") for r in (out / "segment_speeds.csv").read_text().splitlines()[1:]]
    assert {r[2] for r in rows if r[0] in ("3", "6")} <= {"not-exercised", "not-reached"}
    assert all(r[3] == "" and r[7] == "" for r in rows if r[0] in ("3", "6"))
    again = resolve(vphri_mj.load_scenario(out / "recommended.toml")).config
    assert again.task.segment_speed_scales[3] == again.task.segment_speed_scales[6] == 0.5
    toml = (out / "recommended.toml").read_text()
    assert "# Segment 3: NOT ASSESSED, the scenario's own scale 0.5 kept: not tested by any body part" in toml
    md = (out / "report.md").read_text()

    def rows_of(start: str, end: str) -> list[str]:
        return [line for line in md.split(start)[1].split(end)[0].splitlines() if line.startswith(("| 3 |", "| 6 |"))]

    decision = rows_of("## Decision", "## What was assessed")  # Table 1: a row a segment, no speed where untested
    assert len(decision) == 2 and all("| not exercised | – | – |" in line for line in decision)
    body = rows_of("## Speeds per segment and case", "## Risk map")  # a row a segment, a column a case
    assert len(body) == 2 and all({c.strip() for c in line.strip().strip("|").split("|")[1:]} <=
                                  {"not exercised", "not reached"} for line in body)
    per_case = rows_of("## Appendix: speeds in detail", "## Appendix: the folded texts")  # a row per case of each
    assert len(per_case) == 2 * 3
    assert all(any(w in line for w in ("not-exercised", "not-reached")) for line in per_case)
    assert sum("not exercised: no body part touched in the segment" in line for line in per_case) >= 2 * 2
    assert not any("whole bracket" in line or "no contact in the segment" in line
                   for line in decision + body + per_case)
    assert "Not exercised: segments 0, 1, 2, 3, 6: no run of any case touched a body part in them" in md
    ((message, count),) = [w for w in a.warnings if "stability number" in w[0]]
    # every distinct run of the two cases with a rotor PD (B, B-physical) warns once, their re-runs included
    keys = {e["run"] for seg in doc["segments"] for c, entry in seg["cases"].items() if c != "A"
            for e in entry["evaluations"]}
    assert count == len(keys) + 2 and doc["warnings"] == [{"message": message, "runs": count}]
    assert md.count(message.split(":")[0].replace("_", "\\_")) == 1 and f"| {count} |" in md


@pytest.mark.slow
def test_a_segment_unsafe_at_every_speed_gives_no_cycle_time_and_no_none_to_none(tmp_path):
    """A free face on the place spot (no transient contact with a free head is permitted): segment 1 has no safe
    speed (NOT SAFE in recommended.toml), so no recommended cycle time is given beside it, and the failing re-run
    refines nothing (a refinement only lowers: never "kept from None to None"); segment 0 (no contact) is
    not-exercised, not safe."""
    from test_assess import short_place_task

    from vphri_mj.studies.assess.write import write_assessment

    cfg = short_place_task()
    cfg = dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, body_region="face", mount="transient"))
    out, doc, a = write_assessment(resolve(cfg).config, tmp_path / "out", cases=("B",), tol=0.3)
    assert [s["status"] for s in doc["segments"]] == ["not-exercised", "none-safe"] and a.not_safe == (1,)
    assert doc["cycle_time_s"]["recommended"] is None and doc["cycle_time_s"]["change"] is None
    assert "segments [1] have no safe speed" in doc["cycle_time_s"]["why_none"]
    assert "# NOT SAFE: segments [1] have no safe speed in the bracket" in (out / "recommended.toml").read_text()
    md = (out / "report.md").read_text()
    assert "from None to None" not in md and "none: segments \\[1\\] have no safe speed" in md
    assert a.refinements == ()  # the re-run fails on segment 1, which has no safe speed already: not searched again

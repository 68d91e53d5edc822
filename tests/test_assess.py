"""`vphri assess` (issue 23): which episodes judge a segment (unit), and the whole search end to end on a
short task: the UR3's place motion onto the clamped hand of ur3-pick-place-B, two segments, case B."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import pytest
from dask_cluster import local_cluster

import vphri_mj
from vphri_mj import resolve
from vphri_mj.core.errors import ConfigError
from vphri_mj.studies.assess import assess as A
from vphri_mj.studies.assess.records import EpisodeRecord, PartRecord, RunRecord, segment_outcome, windows
from vphri_mj.studies.assess.scales import at_scales, tcp_peaks_mm_s
from vphri_mj.studies.assess.search import Verdict, evaluations_needed
from vphri_mj.studies.assess.write import write_assessment

WIN = [(0.0, 1.0, 1.25), (1.25, 2.0, float("inf"))]  # two segments, a 0.25 s dwell after the first [s]


def _ep(start_interp, within, ratio, index=0):
    return EpisodeRecord(index, start_interp, start_interp, within, ratio, "force transient", True, None,
                         {"kind": "transient"})


def _rec(eps, valid=True, end=2.5):
    return RunRecord("k", valid, () if valid else ("joint 2 at 1.2x its rated speed",),
                     (PartRecord("hand", "hand", "clamped", None, tuple(eps)),), end)


def test_an_episode_judges_the_segment_it_begins_in():
    """A contact in the dwell after segment 0 is segment 0's; one after 1.25 s segment 1's."""
    rec = _rec([_ep(1.1, False, 1.4), _ep(1.3, True, 0.5, 1)])
    assert segment_outcome(rec, WIN, 0, {}).verdict is Verdict.UNSAFE
    one = segment_outcome(rec, WIN, 1, {})
    assert one.verdict is Verdict.SAFE and one.ratio == 0.5 and one.detail["episode"].index == 1


def test_no_contact_is_safe_and_an_invalid_run_gives_no_verdict():
    assert segment_outcome(_rec([]), WIN, 1, {}).verdict is Verdict.SAFE
    bad = segment_outcome(_rec([], valid=False), WIN, 0, {})
    assert bad.verdict is Verdict.INVALID and "rated speed" in bad.reason


def test_a_task_stopped_before_the_segment_gives_no_verdict_on_it():
    """Frozen at 0.8 s in segment 0: segment 1 was never run (INVALID, the reason naming the search's run whose
    time it gives: the re-run of recommended.toml stops elsewhere), segment 0 is judged, the stop said."""
    rec = _rec([_ep(0.5, True, 0.9)], end=0.8)
    one = segment_outcome(rec, WIN, 1, {"run": "B:0.5,0.05"})
    assert one.verdict is Verdict.INVALID
    assert one.reason == ("the task never reached segment 1 (in the search's run B:0.5,0.05, the task's time stopped "
                          "at 0.800 s; the segment starts at 1.250 s)")
    zero = segment_outcome(rec, WIN, 0, {})
    assert zero.verdict is Verdict.SAFE and "stopped in the segment at 0.800 s" in zero.reason


def test_a_record_crosses_to_a_worker_and_back_unchanged():
    """What a worker sends (RunRecord.as_dict, JSON-ready) reads back to the same record, the episode's summary
    with it (assessment.json's worst episode); json round trip included, as Dask may serialise it so."""
    rec = _rec([_ep(1.1, False, 1.4), _ep(1.3, True, 0.5, 1)], end=1.9)
    back = RunRecord.from_dict(json.loads(json.dumps(rec.as_dict())))
    assert back == rec and back.parts[0].episodes[0].summary == {"kind": "transient"}
    assert rec.contact_segments(WIN) == [0, 1] and rec.reached(WIN, 1) and not _rec([], end=1.0).reached(WIN, 1)


def test_the_final_verdict_is_said_of_the_records_in_one_place():
    """The recommendation's re-run: safe by construction only for the segments it ran where the task stopped
    for good (the sentence composed, not patched); over a limit is not safe, with the run's own verdict; an
    invalid run's episodes are no worst episode; generated parts count the invalid runs and the parts over."""
    from vphri_mj.studies.assess.assessment import final_verdict, worst_episodes

    def run(valid=True, within=True, end=2.5, verdict="within the limits"):
        r = _rec([_ep(0.5, within, 0.9 if within else 1.2)], valid=valid, end=end)
        return dataclasses.replace(r, within_limits=within if valid else None, verdict=verdict)

    stopped = final_verdict({"B": run(end=1.0)}, WIN, generated=False)
    assert stopped.safe and stopped.segments_not_run == (1,)
    assert stopped.verdict.startswith("safe by construction for the segments it ran: a valid run, every body part")
    assert "the task stopped at 1.000 s of its time" in stopped.verdict
    over = final_verdict({"B": run(within=False, verdict="OVER the limits: hand")}, WIN, generated=False)
    assert not over.safe and over.verdict == "not safe: OVER the limits: hand" and over.segments_not_run == ()
    (w,) = worst_episodes({"B": run(valid=False)}, None)
    assert w.episode is None and w.within_limits is None and w.reason == "joint 2 at 1.2x its rated speed"
    gen = final_verdict({"p1": run(), "p2": run(valid=False), "p3": run(within=False)}, WIN, generated=True)
    assert (gen.safe, gen.invalid_runs, gen.over_limit) == (False, 1, 1)
    assert gen.verdict == ("not safe: 1 of 3 runs invalid (first: p2, joint 2 at 1.2x its rated speed); "
                           "1 of 3 body parts over a limit (first: p3)")


def test_a_scenario_without_a_task_is_refused_and_generated_parts_only_without_body_parts():
    with pytest.raises(ConfigError, match=r"assess: the scenario has no \[task\]"):
        A.assess(vphri_mj.preset("paper-B"))
    cfg = short_place_task()  # it has a hand: generated parts would be a second, unasked set
    with pytest.raises(ConfigError, match=r"assess: generated body parts are for a scenario without any; this one "
                                          r"has wall \(disable them: wall.enabled = false\)"):
        A.assess(cfg, parts=())


def short_place_task():
    """ur3-pick-place-B cut to two segments: home to above the place spot, then down onto the hand."""
    cfg = vphri_mj.preset("ur3-pick-place-B")
    task = dataclasses.replace(cfg.task, waypoints=cfg.task.waypoints[3:5], joints=None, durations=None,
                               return_home=False)
    return resolve(dataclasses.replace(cfg, name="ur3-place-B", task=task, duration=None)).config


@pytest.fixture(scope="module")
def assessed(tmp_path_factory):
    out = tmp_path_factory.mktemp("assess") / "out"
    cfg = short_place_task()
    # A coarse tolerance keeps it to 2 + 2 bisections a segment (the CLI's default is TOL = 0.05).
    return cfg, write_assessment(cfg, out, cases=("B",), tol=0.3)


def test_the_search_finds_the_place_segment_and_recommended_re_runs_safe(assessed):
    cfg, (out, doc, a) = assessed
    for name in ("assessment.json", "segment_speeds.csv", "recommended.toml", "run.json"):
        assert (out / name).is_file()
    assert json.loads((out / "assessment.json").read_text())["runs"] == doc["runs"]
    # Segment 0 ends 10 cm above the hand's top (the place waypoint is 0.1 m lower): no contact at any speed, so
    # it is not exercised (untested: no highest safe scale, no recommendation, the scenario's scale kept).
    s0, s1 = (seg["cases"]["B"] for seg in doc["segments"])
    assert s0["status"] == "not-exercised" and s0["runs"] == 2 and s0["highest_safe_scale"] is None
    assert s0["exercised"] is False and s1["exercised"] is True and s1["status"] in ("found", "all-safe")
    assert doc["not_exercised"] == [0] and a.not_exercised == (0,)
    assert doc["segments"][0]["status"] == "not-exercised" and doc["segments"][0]["recommended_scale"] is None
    # The runs: at most 2 + bisections per search, one per distinct scenario.
    assert doc["runs"] <= 2 * evaluations_needed(A.LO, A.HI, 0.3)
    assert all(v["safe"] for v in doc["recommended_run"].values())
    assert a.finals["B"].verdict.within_limits is True and a.finals["B"].runs["B"].within_limits is True
    rows = list(csv.DictReader((out / "segment_speeds.csv").open()))
    assert [(r["segment"], r["case"]) for r in rows] == [("0", "B"), ("1", "B")]
    # recommended.toml is the scenario at the recommended scales; its cycle time their durations + dwell.
    text = (out / "recommended.toml").read_text()
    assert ("# Segment 0: NOT ASSESSED, the scenario's own scale 0.5 kept: not tested by any body part (no run of "
            "any case touched one in it).") in text
    again = resolve(vphri_mj.load_scenario(out / "recommended.toml")).config
    rec = [seg["recommended_scale"] or seg["scenario_scale"] for seg in doc["segments"]]
    assert again.task.speed_scale == 1.0 and list(again.task.segment_speed_scales) == rec
    assert doc["cycle_time_s"]["recommended"] == pytest.approx(sum(again.task.durations) + again.task.dwell,
                                                               rel=1e-12)


def test_a_faster_segment_has_a_proportionally_faster_tcp(assessed):
    """The path is fixed; a speed-bound segment's duration goes as 1/a, so its peak TCP speed as a: between
    a (speed-bound) and sqrt(a) (acceleration-bound) times the scenario's, by robots/task.py's closed form."""
    cfg, (_, doc, _) = assessed
    seg = doc["segments"][0]  # not exercised (no recommendation): segment 0 at the full rated speed instead
    k = 1.0 / seg["scenario_scale"]
    faster = tcp_peaks_mm_s(at_scales(cfg, "B", (1.0, doc["segments"][1]["scenario_scale"])))[0]
    ratio = faster / seg["scenario_tcp_speed_mm_s"]
    # 4000 samples resolve the peak to 0.1 % (assess.tcp_peaks_mm_s).
    assert math.sqrt(k) * (1 - 2e-3) <= ratio <= k * (1 + 2e-3)


def test_a_case_that_never_reaches_a_segment_has_no_say_in_it():
    """Case A stops for good on the hand in segment 0 (its freeze never releases): segment 1 is not run in
    case A at any speed, so segment 1's recommendation is case B's highest safe scale, 0.5 to the tolerance."""
    from vphri_mj.studies.assess.records import NOT_REACHED
    from vphri_mj.studies.assess.search import Outcome, highest_safe

    unreached = highest_safe(lambda a: Outcome(Verdict.INVALID, f"{NOT_REACHED} 1 (...)"), 0.05, 1.0, 0.05)
    limited = highest_safe(lambda a: Outcome(Verdict.SAFE if a <= 0.5 else Verdict.UNSAFE), 0.05, 1.0, 0.05)
    none = highest_safe(lambda a: Outcome(Verdict.UNSAFE), 0.05, 1.0, 0.05)
    searches = [A.Search("A", 1, unreached), A.Search("B", 1, limited)]
    assert searches[0].not_reached and not searches[1].not_reached
    rec = A.recommend(searches, 2)
    assert rec[0] is None and 0.5 - 0.05 <= rec[1] <= 0.5
    assert A.recommend([A.Search("A", 0, none)], 1) == [None]  # unsafe even at the slowest: no recommendation


def test_the_recommendation_s_contacts_are_in_the_place_segment(assessed):
    """The re-run touches the hand only while coming down onto it (segment 1), and being safe it needs no
    refinement (assess.refine searches again only where the re-run is not safe)."""
    _, (_, doc, a) = assessed
    assert a.finals["B"].runs["B"].contact_segments(windows(a.recommended_config)) == [1]
    assert doc["refinements"] == []


@pytest.mark.slow
def test_a_dask_scheduler_gives_the_local_assessment(assessed, tmp_path):
    """--scheduler: the same searches on a real Dask LocalCluster (two worker processes) as on local
    processes: the same runs, scales, verdicts and recommendation (each run is deterministic)."""
    pytest.importorskip("distributed")
    cfg, (_, local, _) = assessed
    with local_cluster() as cluster:
        _, dask, a = write_assessment(cfg, tmp_path / "dask", cases=("B",), tol=0.3,
                                           scheduler=cluster.scheduler_address)

    def searched(doc):
        return [[(c, v["status"], v["highest_safe_scale"], [(e["scale"], e["verdict"], e["ratio"])
                                                            for e in v["evaluations"]])
                 for c, v in seg["cases"].items()] for seg in doc["segments"]]

    assert dask["runs"] == local["runs"] and searched(dask) == searched(local)
    assert [s["recommended_scale"] for s in dask["segments"]] == [s["recommended_scale"] for s in local["segments"]]
    assert dask["recommended_run"]["B"]["safe"] is True and a.finals["B"].verdict.within_limits is True


def test_the_runner_s_workers_outlive_the_threads_that_submit_to_them():
    """The searches submit from threads that end before the refinement submits again; a forked worker ends
    with the thread that forked it (core.parallel), so the Runner forks its workers itself, at once: a run
    submitted from a thread that has ended, then another, both come back (not a broken pool)."""
    import threading

    cfg = short_place_task()
    runner = A.Runner(1, None, None)
    got = []
    try:
        for scales in ((0.5, 0.5), (0.5, 0.6)):
            t = threading.Thread(target=lambda s=scales: got.append(runner.record(cfg, "B", s)))
            t.start()
            t.join()
    finally:
        runner.close()
    assert [r["key"] for r in got] == ["B:0.5,0.5", "B:0.5,0.6"] and all(r["valid"] for r in got)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"lo": -1.0}, r"assess.lo \(--lo\): a speed scale above 0 \(a segment at 0 never moves\), got -1.0"),
    ({"hi": 0.01}, r"assess.hi: must be above assess.lo = 0.05, got 0.01"),
    ({"tol": 0.0}, r"assess.tol: the tolerance must be above 0, got 0.0"),
    ({"lo": 0.0}, r"assess.lo \(--lo\): a speed scale above 0 \(a segment at 0 never moves\), got 0.0"),
    ({"hi": 1.5}, r"assess.hi \(--hi\): at most 1, got 1.5 \(a segment's speed scale is the fraction of the "
                  r"joints' rated speeds and accelerations it runs at"),
    ({"cases": ("A", "C")}, r"assess.cases: 'C' is not one of A, B, B-physical"),
    ({"cases": ()}, r"assess.cases: give at least one of A, B, B-physical"),
])
def test_bad_input_is_refused_before_anything_runs_or_is_written(tmp_path, kwargs, message):
    out = tmp_path / "out"
    with pytest.raises(ConfigError, match=message):
        write_assessment(short_place_task(), out, **({"cases": ("B",)} | kwargs))
    assert not out.exists() and list(tmp_path.iterdir()) == []

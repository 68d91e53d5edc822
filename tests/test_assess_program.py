"""`vphri assess` of a robot program (studies/assess/program.py): each move is a segment, named by its line, its
window the move's (start to the next move's start), its scale the factor on the move's v and a; recommended.script
changes only the recommended moves' v and a (each with a comment), says where a move was not assessed, and leaves
every other line byte-identical; a not-exercised move gets no safe v. Fast tests on the planned test program
(tests/data/place.script) and synthetic assessments; one slow end-to-end `write_assessment` of it."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from types import SimpleNamespace

import pytest

from vphri_mj.core.errors import ConfigError
from vphri_mj.robots.motion import program
from vphri_mj.robots.program.recommend import round_down
from vphri_mj.scenario.resolve import load_resolved
from vphri_mj.studies.assess import assess as A
from vphri_mj.studies.assess import program as P
from vphri_mj.studies.assess.assessment import NOT_EXERCISED, Search
from vphri_mj.studies.assess.records import EpisodeRecord, PartRecord, RunRecord, segment_of, windows
from vphri_mj.studies.assess.scales import at_scales, base_scales, tcp_peaks_mm_s
from vphri_mj.studies.assess.search import Evaluation, Outcome, SearchResult, Status, Verdict

DATA = Path(__file__).resolve().parent / "data"
SCRIPT = (DATA / "place.script").read_text()
#: The end-to-end test's descent onto the hand [m/s]: fast enough that the hand bounds it below x1.
V_DOWN, A_DOWN = 0.5, 2.5  # [m/s], [m/s^2]: the hand at 341 N against its 280 N at x1


@pytest.fixture(scope="module")
def cfg():
    return load_resolved(DATA / "place.toml").config


def test_segments_are_the_moves(cfg):
    """Segment i is move i: its window from its start to the next move's (the sleep after a move in its window),
    the program's own speed the base (factor 1), the peak TCP speed its v in mm/s (a movel's plateau)."""
    traj = program(cfg)
    assert [w.name for w in traj.windows] == ["line 8, movel to place", "line 10, movel to place_above"]
    win = windows(cfg)
    assert win == [(traj.windows[0].start, traj.windows[0].end, traj.windows[1].start),
                   (traj.windows[1].start, traj.windows[1].end, math.inf)]
    assert win[0][2] - win[0][1] == pytest.approx(0.2, abs=2e-3)  # the sleep(0.2) belongs to the descent
    assert base_scales(cfg) == (1.0, 1.0)
    assert tcp_peaks_mm_s(cfg) == pytest.approx([250.0, 250.0], rel=1e-6)
    slow = at_scales(cfg, "A", (0.5, 1.0))
    assert slow.task.speed_scale == cfg.task.speed_scale  # a program's speed_scale is never set (it refuses any)
    assert slow.task.segment_speed_scales == (0.5, 1.0)
    assert tcp_peaks_mm_s(slow) == pytest.approx([125.0, 250.0], rel=1e-6)
    w_slow = windows(slow)
    assert w_slow[0][1] - w_slow[0][0] > win[0][1] - win[0][0] + 0.3  # 0.18 m at half the speed
    # an episode is charged to the move whose window it begins in: the one that started last
    assert [segment_of(win, t) for t in (0.0, win[0][1] + 0.1, win[1][0] + 1e-3)] == [0, 0, 1]
    ep = EpisodeRecord(0, 1.0, win[1][0] + 0.05, True, 0.5, "force transient", True, None, {})
    rec = RunRecord("A:1,1", True, (), (PartRecord("hand", "hand", "clamped", True, (ep,)),), win[1][1] + 1.0)
    assert rec.contact_segments(win) == [1]


def test_blended_windows_follow_the_program(cfg):
    """The pick-and-place example's blended movels: their motions overlap, their windows (start to the next start)
    do not, and the windows' names are the lines."""
    pp = load_resolved(Path(__file__).resolve().parents[1] / "examples" / "pick-place.toml").config
    traj, win = program(pp), windows(pp)
    assert len(win) == 8 and traj.windows[3].r == 0.05
    assert win[3][1] > win[3][2]  # line 17's blend: its motion runs past the next move's start
    assert all(a[2] == b[0] for a, b in zip(win, win[1:], strict=False))
    assert [P.move_cells(traj, i, None)[:4] for i in (1, 5)] == [
        [13, "movej", "line 13, movej to pick_above", "rad/s"], [19, "movel", "line 19, movel to place", "m/s"]]


def _search(case: str, i: int, status: Status, safe: float | None, touched: bool, reason: str = "") -> Search:
    evals = (Evaluation(1.0, Outcome(Verdict.UNSAFE if touched else Verdict.SAFE, reason, 1.1 if touched else 0.0,
                                     {"touched": touched})),)
    bound = evals[0] if status is Status.FOUND else None
    return Search(case, i, SearchResult(status, 0.05, 1.0, 0.05, safe, bound, evals, ()))


def test_not_exercised_has_no_safe_v(cfg):
    """A move no run touched a body part in: no highest safe v (its scale is None), whatever the bracket said."""
    s = _search("A", 1, Status.ALL_SAFE, 1.0, touched=False)
    assert s.status == NOT_EXERCISED and s.safe_scale is None
    line, kind, name, unit, v, safe_v, rec_v = P.move_cells(program(cfg), 1, s.safe_scale)
    assert (line, unit, v, safe_v, rec_v) == (10, "m/s", 0.25, None, None)
    assert P.move_cells(program(cfg), 0, 0.7625)[5:] == [0.25 * 0.7625, 0.19]  # safe v exact, recommended rounded


def _segment(i, rec, status, note, searches):
    cases = tuple(SimpleNamespace(case=s.case, decided=SimpleNamespace(search=s)) for s in searches)
    return SimpleNamespace(index=i, recommended_scale=rec, status=status, note=note, cases=cases)


def test_recommended_script_changes_only_recommended_moves(cfg):
    """The descent recommended at x0.5 (case A's bound named), the way up not exercised: the descent's v and a
    halved with the old values and why, the way up's code unchanged with a comment that it was not assessed, every
    other line byte-identical; a none-safe move says NOT SAFE and keeps its v."""
    found = _search("A", 0, Status.FOUND, 0.5, True, "hand (hand, clamped), episode 0: force transient at 1.1 x")
    idle = _search("A", 1, Status.ALL_SAFE, 1.0, False)
    a = SimpleNamespace(config=cfg, lo=0.05, hi=1.0, segments=(
        _segment(0, 0.5, "recommended", "", [found]),
        _segment(1, None, NOT_EXERCISED, "not exercised: no run of any case touched a body part in it", [idle])))
    out = P.script_text(a)
    old, new = SCRIPT.splitlines(keepends=True), out.splitlines(keepends=True)
    changed = [k + 1 for k, (x, y) in enumerate(zip(old, new, strict=True)) if x != y]
    assert changed == [8, 10]
    assert new[7].startswith("  movel(place, a=0.6, v=0.125)  # vphri: v was 0.25, a was 1.2: x0.5 of the program's ")
    assert "case A (x1 unsafe: hand (hand, clamped), episode 0: force transient at 1.1 x)" in new[7]
    assert new[9] == ("  movel(place_above, a=1.2, v=0.25)  # vphri: not assessed: no body part touched in this move "
                      "in any case; v and a kept\n")
    low = _search("B", 0, Status.NONE_SAFE, None, True, "invalid run: joint speed: wrist_3_joint reached 19.8 rad/s")
    low = Search("B", 0, SearchResult(Status.NONE_SAFE, 0.05, 1.0, 0.05, None, low.result.evaluations[0],
                                      low.result.evaluations, ()))
    a.segments = (_segment(0, None, "none-safe", "", [found, low]), _segment(1, 1.0, "recommended", "", [idle]))
    new = P.script_text(a).splitlines(keepends=True)
    assert new[7] == ("  movel(place, a=1.2, v=0.25)  # vphri: NOT SAFE: no safe speed in [x0.05, x1] of it in case B "
                      "(x1 unsafe: invalid run: joint speed: wrist_3_joint reached 19.8 rad/s); v and a kept\n")
    assert new[9] == old[9]  # safe at the program's speed: untouched


def test_a_timed_move_is_refused(tmp_path, cfg):
    """A move timed by t: assess refuses the program before anything runs, naming the line (its recommendation
    would be a longer t, which recommended.script does not write); a bracket above the program's speed is refused
    in a program's words."""
    (tmp_path / "place.script").write_text(SCRIPT.replace("movel(place_above, a=1.2, v=0.25)",
                                                          "movel(place_above, t=1.5)"))
    (tmp_path / "place.toml").write_text((DATA / "place.toml").read_text())
    timed = load_resolved(tmp_path / "place.toml").config
    with pytest.raises(ConfigError, match=r"line 10, movel to place_above has t = 1.5 s"):
        A.check(timed, ("A",), A.LO, A.HI, A.TOL)
    A.check(cfg, ("A",), A.LO, A.HI, A.TOL)
    with pytest.raises(ConfigError, match=r"at most 1, got 1.5 \(a move's speed scale is the factor on its v and a"):
        A.check(cfg, ("A",), A.LO, 1.5, A.TOL)


@pytest.mark.slow
def test_assess_a_program_end_to_end(tmp_path):
    """`write_assessment` of tests/data/place.toml with its descent at 0.5 m/s and 2.5 m/s^2, case A, to 0.25
    (about 35 s on a loaded machine): the descent onto the clamped hand is bounded below the program's speed (at
    0.25 m/s it is safe: the hand's transient force 0.67 x its limit), recommended.script gives it the rounded-down v
    and a with a comment, the way up (never reached: case A's stop on the hand holds) keeps its code with a comment,
    every other line byte-identical; recommended.toml runs the script, safe; segment_speeds.csv names the moves."""
    from vphri_mj.run.simulate import simulate
    from vphri_mj.studies.assess.write import write_assessment

    script = SCRIPT.replace("movel(place, a=1.2, v=0.25)", f"movel(place, a={A_DOWN}, v={V_DOWN})")
    (tmp_path / "place.script").write_text(script)
    (tmp_path / "place.toml").write_text((DATA / "place.toml").read_text())
    cfg = load_resolved(tmp_path / "place.toml").config
    out, doc, a = write_assessment(cfg, tmp_path / "out", cases=("A",), tol=0.25)
    seg0 = doc["segments"][0]
    scale = seg0["recommended_scale"]
    assert seg0["move"]["name"] == "line 8, movel to place" and 0.05 <= scale < 1
    assert doc["segments"][1]["recommended_scale"] is None
    text = (out / "recommended.script").read_text()
    assert text == a.script
    old, new = script.splitlines(keepends=True), text.splitlines(keepends=True)
    changed = [k + 1 for k, (x, y) in enumerate(zip(old, new, strict=True)) if x != y]
    assert changed == [8, 10]
    down = f"  movel(place, a={round_down(A_DOWN * scale)!r}, v={round_down(V_DOWN * scale)!r})  "
    assert new[7].startswith(down + f"# vphri: v was {V_DOWN}, a was {A_DOWN}: x{scale:.3g} of the program's speed, "
                             "the highest safe in case A (x")
    assert seg0["move"]["recommended_v"] == round_down(V_DOWN * scale)
    assert new[9].startswith("  movel(place_above, a=1.2, v=0.25)  # vphri: not assessed")
    assert doc["recommended_script_run"]["A"]["safe"]
    written = json.loads((out / "assessment.json").read_text())
    assert written["recommended_script_run"]["A"]["safe"]
    import hashlib  # the program assessed, by its bytes (provenance), in the document and the report's assumptions

    digest = hashlib.sha256((tmp_path / "place.script").read_bytes()).hexdigest()
    assert (written["program_file"], written["program_sha256"]) == (str((tmp_path / "place.script").resolve()), digest)
    assert digest in (out / "report.md").read_text()
    rows = list(csv.DictReader((out / "segment_speeds.csv").open()))
    assert [(r["line"], r["kind"], r["unit"], r["program_v"]) for r in rows] == [("8", "movel", "m/s", str(V_DOWN)),
                                                                                ("10", "movel", "m/s", "0.25")]
    assert float(rows[0]["highest_safe_v"]) == pytest.approx(V_DOWN * scale) and rows[1]["highest_safe_v"] == ""
    rerun = load_resolved(out / "recommended.toml").config
    assert Path(rerun.task.program) == (out / "recommended.script").resolve()
    s = simulate(rerun).summary()
    assert s["valid"] and s["within_limits"]

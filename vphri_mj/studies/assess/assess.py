"""The per-segment search of ``vphri assess``: for every case (A, B, B-physical) and every segment of the
task, the highest fraction of the joint speed and acceleration limits at which every valid run stays within
all limits of every body part, by ``search.highest_safe``; and the refinement of that recommendation, and its
re-run in every case. ``assess`` does all of it and returns a frozen assessment.Assessment, which the writers
(write.py, report.py) only write.

- The scale searched is the segment's own fraction of the robot's rated joint speed and acceleration
  limits, a = task.speed_scale x its segment_speed_scales factor. Every run sets task.speed_scale = 1
  and each segment's factor to its fraction a (the product is then exactly a, and each other segment's
  duration exactly the scenario's own: robots/task.py).
- Bracket [LO, HI] = [0.05, 1.0], tolerance TOL = 0.05: HI is the rated limits themselves (no segment can
  be timed faster); LO 5 % of them, a crawl (a UR3's wrist at 0.3 rad/s) below which a speed is no
  setting a cell would run at; TOL 5 % of the rated speed, the step a speed override is set in on a teach
  pendant's slider in practice, chosen so that a search is 7 runs (search.evaluations_needed) where a grid
  of the same resolution is 20 (search.grid_evaluations).
- While segment i is searched, every other segment runs at the scenario's own speed, and each body part
  is judged only on the contact episodes that begin during segment i (run.segment_outcome). The task's
  segments are rest to rest (robots/task.py), so the motion within segment i, and any contact it makes,
  depends on segment i's timing alone (up to the tracking error carried over a dwell); an episode that
  began in another segment is that segment's search's to judge. An invalid run, or one whose task never
  reached segment i, bounds segment i's search from above (search.py) and is reported.
- The premise that a segment's motion depends on its own timing alone is checked, not trusted: the
  recommendation is run once more in every case (``final_runs``), and where that run is not safe, every
  segment it made contact in is searched again with the other segments at their recommended scales
  (``refine``, up to REFINE_ROUNDS times), and lowered to what that finds (rounds.py).
- Every search is one path (``search_segment``) over the runs' body parts: the scenario's own (one run each
  scale, all its parts in it) or, for a scenario without body parts, every Annex A region, both mounts, at
  the risk map's positions along the task (parts.py), one run each: each is run once at the scenario's speeds
  (``runs_at``), and segment i's search takes the parts touched in it (``touched``), the worst first, in one
  bracket shared among them (search.highest_safe_over, which for one run is exactly highest_safe).
- The recommended scale of a segment is the lowest over the cases of their highest safe scales: one
  setting that is safe whichever of the three drive models the robot is. A case whose task never reaches
  the segment (it stops for good on a contact in an earlier one: Search.not_reached) has no say in it.
- Untested is not safe: a segment's search in a case is exercised only if one of its runs touched a body part in
  the segment (an episode began in it: Search.exercised); one that touched nothing has no say either, and a
  segment no case touched is "not-exercised" (assessment.NOT_EXERCISED): no highest safe scale, no
  recommendation, recommended.toml keeps the scenario's speed there and says it was not assessed. A body part no
  motion of the arm can reach is refused before anything runs (reach.py).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from ...core.errors import ConfigError
from ...run.simulate import simulate
from ...scenario.fields import CASES
from .assessment import (
    Assessment,
    FinalRun,
    Refinement,
    Search,
    Segment,
    Series,
    final_verdict,
    recommend,
    worst_episodes,
    worst_of,
)
from .parts import Part, generated_parts
from .program import check_moves, is_program, script_runs
from .reach import check_reach
from .records import (
    NOT_REACHED,
    RunRecord,
    captured_warnings,
    count_warnings,
    record_of,
    segment_outcome,
    touched,
    touched_count,
    windows,
)
from .rounds import case_segment, decide
from .runner import Runner
from .scales import base_scales, tcp_peaks_mm_s
from .search import SearchResult, Status, check_bracket, highest_safe_over

#: The bracket and tolerance of every segment's search [fraction of the rated joint limits] (docstring).
LO, HI, TOL = 0.05, 1.0, 0.05
#: How many times the recommendation is re-searched where its re-run is not safe (``refine``): two rounds,
#: since a round changes only the segments with contact, whose neighbours are then already at their final speed.
REFINE_ROUNDS = 2


def run_record(runner: Runner, cfg, case: str, scales: tuple[float, ...], part: Part | None = None) -> RunRecord:
    """The record of one run on `runner` (each distinct run made once)."""
    return RunRecord.from_dict(runner.record(cfg, case, scales, part))


def check(cfg, cases, lo, hi, tol, parts=None) -> None:
    """The assessment's input, before anything runs: a [task]; generated `parts` only without body parts;
    known cases; the bracket (search.check_bracket: 0 <= lo < hi, tol > 0). A ConfigError names the field."""
    if getattr(cfg, "task", None) is None:
        raise ConfigError("assess: the scenario has no [task]; assess searches a speed per task segment "
                          "(a [trajectory] scenario has one motion: use `vphri sweep` over its T_f)")
    if cfg.body_parts and parts is not None:
        raise ConfigError("assess: generated body parts are for a scenario without any; this one has "
                          f"{', '.join(n for n, _ in cfg.body_parts)} (disable them: wall.enabled = false)")
    if not cases:
        raise ConfigError(f"assess.cases: give at least one of {', '.join(CASES)}")
    for c in cases:
        if c not in CASES:
            raise ConfigError(f"assess.cases: {c!r} is not one of {', '.join(CASES)}")
    if isinstance(lo, (int, float)) and lo <= 0:  # before the bracket's own "at least 0": a scale must move
        raise ConfigError(f"assess.lo (--lo): a speed scale above 0 (a segment at 0 never moves), got {lo!r}")
    lo, hi, tol = check_bracket(lo, hi, tol, where="assess")
    if hi > 1.0:  # a scale is the fraction of the rated joint speeds and accelerations a segment runs at
        raise ConfigError(f"assess.hi (--hi): at most 1, got {hi!r} " + (
            "(a move's speed scale is the factor on its v and a; 1 runs it as the program is written)"
            if is_program(cfg) else "(a segment's speed scale is the fraction of the joints' rated speeds and "
                                    "accelerations it runs at; 1 runs them at their ratings)"))
    check_moves(cfg)
    if cfg.body_parts:  # a part no motion can reach would be "no contact", untested, in every segment
        check_reach(cfg)


def runs_at(runner: Runner, cfg, cases, parts: tuple[Part, ...], scales: tuple[float, ...]) -> dict[str, dict]:
    """Every generated part in every case once at `scales`, all submitted at once: {case: {part name: record}}.
    At the scenario's own scales, the screening: which segments a part is touched in (``touched``) is read
    from these runs; at the recommendation's, its re-run (``final_runs``)."""
    runner.prefetch(cfg, [(c, scales, p) for c in cases for p in parts])
    return {c: {p.name: run_record(runner, cfg, c, scales, p) for p in parts} for c in cases}


def search_segment(runner: Runner, cfg, case: str, i: int, lo: float, hi: float, tol: float,
                   base: tuple[float, ...] | None = None, records: dict[str, RunRecord] | None = None,
                   parts=None) -> Search:
    """Segment i's search in `case`, the others at `base` (default: the scenario's own scales): of the
    scenario's own body parts (`parts` None: one run each scale), or of the generated `parts` that count in it
    (``touched``, from `records`: their runs at the scales `base`), one run each, by search.highest_safe_over
    in that order."""
    base = base_scales(cfg) if base is None else tuple(base)
    where = f"assess.segment[{i}].case[{case}]"
    counts: dict[str, Any] = {}
    if parts is None:
        subjects: list[Part | None] = [None]
    else:
        win = windows(runner.at_scales(cfg, case, base))
        reached, subjects = touched(records, parts, win, i)
        counts = {"reached": bool(reached), "parts_reached": len(reached), "parts_searched": len(subjects),
                  "parts_touched": touched_count(records, reached, win, i)}
        if not reached:
            return Search(case, i, SearchResult(Status.NONE_SAFE, lo, hi, tol, None, None, (), ()), **counts,
                          note=f"{NOT_REACHED} {i} with any of the {len(parts)} body parts (each stops it earlier)")
        if not subjects:
            return Search(case, i, SearchResult(Status.ALL_SAFE, lo, hi, tol, hi, None, (), ()), **counts,
                          note=f"none of the {len(reached)} body parts that reach the segment is touched in it "
                               "(not exercised)")

    def runner_of(part: Part | None):
        def run(a: float):
            scales = tuple(a if j == i else s for j, s in enumerate(base))
            rec = run_record(runner, cfg, case, scales, part)
            win = windows(runner.at_scales(cfg, case, scales))
            return segment_outcome(rec, win, i, {"case": case, "segment": i, "scale": a, "run": rec.key,
                                                 "valid": rec.valid, "part": None if part is None else part.name})
        return run

    return Search(case, i, highest_safe_over([runner_of(p) for p in subjects], lo, hi, tol, where=where), **counts)


def _searches(runner: Runner, cfg, jobs, lo, hi, tol, base=None, records=None, parts=None) -> list[Search]:
    """search_segment of every (case, segment) of `jobs`, each in its own thread feeding `runner`;
    `records`: {case: the generated parts' runs at `base`}."""
    pool = ThreadPoolExecutor(max_workers=max(1, len(jobs)))
    try:
        futs = [pool.submit(search_segment, runner, cfg, c, i, lo, hi, tol, base,
                            None if records is None else records[c], parts) for c, i in jobs]
        return [f.result() for f in futs]
    except BaseException:  # Ctrl-C or a search's error: the runs not done dropped first, so that each search
        runner.close(cancel=True)  # ends at its next run, not the pool's wait for every search to finish
        raise
    finally:
        pool.shutdown(wait=True)


def refine(runner: Runner, cfg, case: str, segments: list[int], recommended, *, lo: float, hi: float, tol: float,
           records: dict[str, RunRecord] | None = None, parts=None) -> list[Search]:
    """When recommended.toml's re-run is not safe in `case`: search again each segment in which that run
    made contact, now with every other segment at its recommended scale (not the scenario's), so that
    what a faster neighbour leaves behind (the tracking error and, in case B, the virtual joint's
    motion over a dwell) is part of the run. The caller lowers each such segment to what this finds.
    Generated body parts: over `parts` (those not safe at the recommendation), `records` their runs there."""
    return _searches(runner, cfg, [(case, i) for i in segments], lo, hi, tol, tuple(recommended),
                     None if records is None else {case: records}, parts)


def final_runs(runner: Runner, cfg, cases, recommended: tuple[float, ...], parts) -> tuple[dict[str, FinalRun], int]:
    """recommended.toml (the scenario's case) and the other cases at the same speeds, each run once, and the
    verdict of each case on its runs (assessment.final_verdict, worst_episodes); and how many runs were made in
    this process. The scenario's own body parts: each case's run is made here (its series drawn by the report);
    generated ones: every part in every case on `runner`, and the run of each case's worst part (the largest
    ratio to a limit: the one the report draws) once more here for its series."""
    if parts is None:
        results, runs = {}, {}
        for c in cases:
            with captured_warnings() as warned:
                results[c] = simulate(runner.at_scales(cfg, c, recommended))
            runs[c] = {c: record_of(f"{c}:final", results[c], tuple(warned))}
    else:
        runs = runs_at(runner, cfg, cases, parts, recommended)
        results = {}
    by_name = {} if parts is None else {p.name: p for p in parts}
    out, in_process = {}, len(results)
    for c, recs in runs.items():
        worst = worst_episodes(recs, parts)
        w = worst_of(worst)
        series = None
        if w is not None:
            if parts is not None:  # the runner's run once more, for its series: its warnings counted there
                with captured_warnings():
                    results[c] = simulate(runner.at_scales(cfg, c, recommended, by_name[w.body_part]))
                in_process += 1
            r = results[c]
            series = Series(np.asarray(r.t), np.asarray(r[f"{w.run_part}_force_norm"]),
                            np.asarray(r[f"{w.run_part}_peak_pressure"]))
        win = windows(runner.at_scales(cfg, c, recommended))
        out[c] = FinalRun(c, recs, final_verdict(recs, win, parts is not None), worst, w, series)
    return out, in_process


def warnings_of(runner: Runner, finals: dict[str, FinalRun]) -> tuple[tuple[str, int], ...]:
    """records.count_warnings of every distinct run: the runner's and the final runs made in this process."""
    recs = [fut.result() for fut in list(runner.futures.values()) if runner.executor.finished(fut)]
    return count_warnings(recs + [r.as_dict() for f in finals.values() for r in f.runs.values()
                                  if r.key.endswith(":final")])


def _lowered(recommended, base) -> tuple[float, ...]:
    return tuple(s if s is not None else b for s, b in zip(recommended, base, strict=True))


def assess(cfg, *, cases=CASES, lo: float = LO, hi: float = HI, tol: float = TOL, workers: int | None = 1,
           scheduler: str | None = None, progress: Callable[[str], None] | None = None,
           parts: tuple[Part, ...] | None = None, runner: Runner | None = None) -> Assessment:
    """The whole assessment (module docstring): every (case, segment) search, in parallel threads feeding one
    executor (`runner`, else one of its own on `workers` or `scheduler`, closed at the end), the recommendation,
    its re-run in every case, and up to REFINE_ROUNDS refinements. `cfg` a resolved task scenario; without body
    parts, the generated `parts` (default: parts.generated_parts) are judged, one run each."""
    check(cfg, cases, lo, hi, tol, parts)
    t0 = time.perf_counter()
    generated = None if cfg.body_parts else (tuple(parts) if parts is not None else generated_parts(cfg))
    base = base_scales(cfg)
    n = len(base)
    own = runner is None
    runner = Runner(workers, scheduler, progress) if own else runner
    say = runner.progress
    ok = False
    try:
        jobs = [(c, i) for c in cases for i in range(n)]
        screened = None
        if generated is not None:
            if say:
                say(f"no body parts in the scenario: {len(generated)} generated (parts.py), each run once in "
                    f"every case at the scenario's speeds first ({len(generated) * len(cases)} runs)")
            screened = runs_at(runner, cfg, cases, generated, base)
        if say:
            say(f"searching {len(jobs)} segment x case brackets [{lo:g}, {hi:g}] to {tol:g}")
        first = _searches(runner, cfg, jobs, lo, hi, tol, base, screened, generated)
        recommended = recommend(first, n)
        rec = _lowered(recommended, base)
        if say:
            say("re-running the recommendation (recommended.toml) in every case"
                + (f", each of the {len(generated)} body parts" if generated else ""))
        finals, in_process = final_runs(runner, cfg, cases, rec, generated)
        refined, refinements = [], []
        for round_ in range(REFINE_ROUNDS):
            failing = {}
            for c, f in finals.items():
                bad = [k for k, r in f.runs.items() if not r.safe]
                if bad:  # the segments it made contact in, and those an invalid run broke in (records.charged; a
                    win = windows(runner.at_scales(cfg, c, rec))  # failed run's time is unknown: none of its own)
                    failing[c] = (sorted({i for k in bad for i in f.runs[k].contact_segments(win)
                                          + (f.runs[k].broke_in(win) if f.runs[k].t_interp_end_s is not None
                                             else [])}),
                                  None if generated is None else [p for p in generated if p.name in bad])
            # a segment some case has no safe speed in already is not searched again (a refinement only lowers)
            hopeless = {d.segment for _, d in decide(first, refined) if d.status == Status.NONE_SAFE.value}
            failing = {c: ([i for i in segs if i not in hopeless], bad) for c, (segs, bad) in failing.items()}
            if not any(segs for segs, _ in failing.values()):
                break
            for c, (segs, bad) in failing.items():
                for s in refine(runner, cfg, c, segs, rec, lo=lo, hi=hi, tol=tol,
                                records=None if generated is None else finals[c].runs, parts=bad):
                    before = recommended[s.segment]
                    refined.append((round_ + 1, rec, s))
                    recommended = recommend([d for _, d in decide(first, refined)], n)
                    refinements.append(Refinement(round_ + 1, c, s.segment, rec, s, before, recommended[s.segment]))
            rec = _lowered(recommended, base)
            finals, more = final_runs(runner, cfg, cases, rec, generated)
            in_process += more
        tcp_cache: dict[tuple, float] = {}

        def tcp(s: Search) -> float | None:
            """The peak TCP speed at a search's highest safe scale, the others at the scenario's (a segment's desired
            motion depends on its own scale alone: rest to rest)."""
            safe = s.safe_scale
            if safe is None:
                return None
            key = (s.case, s.segment, safe)
            if key not in tcp_cache:
                tcp_cache[key] = tcp_peaks_mm_s(runner.at_scales(cfg, s.case, tuple(
                    safe if j == s.segment else b for j, b in enumerate(base))))[s.segment]
            return tcp_cache[key]

        recommended_config = runner.at_scales(cfg, cfg.case, rec)
        base_tcp, rec_tcp = tcp_peaks_mm_s(runner.at_scales(cfg, cfg.case, base)), tcp_peaks_mm_s(recommended_config)
        segments = tuple(Segment(i, base[i], base_tcp[i], recommended[i],
                                 rec_tcp[i] if recommended[i] is not None else None,
                                 tuple(case_segment(s, refined, base, tcp) for s in first if s.segment == i))
                         for i in range(n))
        scenario_ct = windows(runner.at_scales(cfg, cfg.case, base))[-1][1]
        not_safe = any(s.status == "none-safe" for s in segments)  # recommended.toml NOT SAFE: no cycle time to give
        a = Assessment(
            config=cfg, cases=tuple(cases), lo=lo, hi=hi, tol=tol, base=base, parts=generated,
            screening_runs=0 if generated is None else len(generated) * len(cases), segments=segments,
            refinements=tuple(refinements), finals=finals, recommended_config=recommended_config,
            cycle_time_s=(scenario_ct, None if not_safe else windows(recommended_config)[-1][1]),
            runs=runner.count, runs_in_process=in_process,
            run_counts=None if generated is None else tuple(runner.tally()),
            wall_time_s=time.perf_counter() - t0, warnings=warnings_of(runner, finals))
        if is_program(cfg):  # recommended.script, re-run in every case as it is written (program.py)
            a = script_runs(a, lambda sc: final_runs(runner, sc, a.cases, (1.0,) * n, generated), runner, t0)
        ok = True
    finally:
        if own:
            runner.close(cancel=not ok)
    return a


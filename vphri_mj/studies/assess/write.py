"""The outputs of ``vphri assess``, written from its assessment.Assessment into a staged directory
(core.outputs: the whole directory appears at once, or not at all): assessment.json, segment_speeds.csv,
recommended.toml, run.json, and report.html / report.md (studies/assess/report.py). Nothing here runs or
decides anything: assess.assess did.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import sys
import time
from pathlib import Path

from ...core.outputs import atomic_write_text, csv_cell, staged_directory
from ...core.provenance import now, run_info
from ...robots.assets import model_record
from ...robots.program import task as program_task
from ...scenario.write import scenario_to_toml
from .assess import HI, LO, TOL, Runner, assess, check
from .assessment import (
    GENERATED_HOW,
    NOT_REACHED_NOTE,
    OTHERS_HELD,
    RECOMMENDED_HOW,
    SCALE,
    Assessment,
    CaseSegment,
    FinalRun,
    Round,
    Search,
    positions,
)
from .program import CSV_COLUMNS as PROGRAM_COLUMNS
from .program import SCALE as PROGRAM_SCALE
from .program import SCRIPT, move_cells, moves
from .records import folded
from .report import write_report
from .report_summary import PART_COLUMNS, part_rows
from .resume import RunStore
from .search import evaluations_needed, grid_evaluations

#: Why assessment.json gives no recommended cycle time (format: the segments recommended.toml calls NOT SAFE).
NO_CYCLE_TIME = ("no recommended cycle time: segments {} have no safe speed in the bracket (recommended.toml: NOT "
                 "SAFE), so the recommendation is not one to run")

CSV_COLUMNS = ("segment", "case", "status", "highest_safe_scale", "tcp_speed_mm_s", "scenario_scale",
               "scenario_tcp_speed_mm_s", "recommended_scale", "bounded_by", "runs", "decided_by",
               "first_round_highest_safe_scale")


def bound(search: Search) -> dict | None:
    """The run that bounds a search's answer from above (None: the whole bracket is safe), JSON-ready."""
    b = search.result.bound
    if b is None:
        return None
    d = b.outcome.detail or {}
    ep = d.get("episode")
    return {"scale": b.scale, "verdict": b.outcome.verdict.value, "reason": folded(b.outcome.reason)[0],
            "run": d.get("run"),
            "body_part": d.get("body_part"), "body_region": d.get("body_region"), "mount": d.get("mount"),
            "episode": None if ep is None else ep.index, "episode_start_s": None if ep is None else ep.start_s,
            "limit": None if ep is None else ep.governing_limit, "ratio": b.outcome.ratio}


def _round(r: Round) -> dict:
    s = r.search
    return {"round": r.label, "others_at": [float(x) for x in r.others_at], "status": s.status,
            "exercised": s.exercised, "parts_touched": s.parts_touched,
            "highest_safe_scale": s.safe_scale, "tcp_speed_mm_s": r.tcp_speed_mm_s, "bounded_by": bound(s),
            "runs": len(s.result.evaluations), "invalid_runs": len(s.result.invalid), "monotone": s.result.monotone,
            "summary": s.said, "parts_reached": s.parts_reached, "parts_searched": s.parts_searched,
            "evaluations": [{"scale": e.scale, "verdict": e.outcome.verdict.value,
                             "reason": folded(e.outcome.reason)[0], "ratio": e.outcome.ratio,
                             "run": (e.outcome.detail or {}).get("run"),
                             "run_valid": (e.outcome.detail or {}).get("valid"),
                             "touched": (e.outcome.detail or {}).get("touched"), "round": r.label}
                            for e in s.result.evaluations]}


def case_entry(cs: CaseSegment) -> dict:
    """assessment.json's entry of one segment in one case: the decided value (rounds.decide) with its TCP speed,
    bound, summary and ``decided_by``; ``rounds``, every round's own answer, labelled; ``evaluations``, every
    round's runs (each with its round); ``runs`` and ``invalid_runs`` (no verdict on the segment), the distinct
    runs of all rounds."""
    rounds = [_round(r) for r in cs.rounds]
    decided = next(r for r in rounds if r["round"] == cs.decided_by)
    evaluations = [e for r in rounds for e in r.pop("evaluations")]
    verdicts = cs.verdicts
    keep = ("status", "highest_safe_scale", "tcp_speed_mm_s", "bounded_by", "monotone", "summary", "parts_reached",
            "parts_searched")
    return {**{k: decided[k] for k in keep}, "exercised": any(r.search.exercised for r in cs.rounds),
            "decided_by": cs.decided_by,
            "runs": len(verdicts), "invalid_runs": sum(v == "invalid" for v in verdicts.values()),
            "evaluations": evaluations, "rounds": rounds}


def _final(f: FinalRun) -> dict:
    v = dataclasses.asdict(f.verdict)
    if f.verdict.invalid_runs is None:  # the scenario's own body parts: one run, no counts
        del v["invalid_runs"], v["over_limit"]
    v["segments_not_run"] = list(v["segments_not_run"])
    worst = [{**{k: x for k, x in dataclasses.asdict(w).items() if k != "episode"}, "worst_episode": w.episode}
             for w in f.worst_episodes]
    return {**v, "worst_episodes": worst}


def document(a: Assessment) -> dict:
    """The assessment.json document."""
    cfg, parts = a.config, a.parts
    record = model_record(cfg.robot.model)
    if parts is None:
        body_parts = [{"name": n, "body_region": p.body_region, "mount": "transient" if p.transient else "clamped",
                       "position": n} for n, p in cfg.body_parts]
    else:
        body_parts = [p.as_dict() | {"position": p.position} for p in parts]
    scenario_ct, recommended_ct = a.cycle_time_s
    doc = {
        "scenario": cfg.name, "robot": cfg.robot.model, "model_file": record["model_file"],
        "model_sha256": record["model_sha256"],
        **({} if cfg.task is None or cfg.task.program is None else program_task.record(cfg.task.program)),
        "cases": sorted(set(a.cases)),
        "body_parts": body_parts,
        "generated_parts": None if parts is None else {
            "count": len(parts), "positions": positions(parts),
            "regions": list(dict.fromkeys(p.body_region for p in parts)),
            "mounts": list(dict.fromkeys(p.mount for p in parts)),
            "how": GENERATED_HOW, "screening_runs": a.screening_runs},
        "search": {"scale": SCALE, "lo": a.lo, "hi": a.hi, "tol": a.tol,
                   "per_search_at_most": evaluations_needed(a.lo, a.hi, a.tol),
                   "grid_of_same_resolution": grid_evaluations(a.lo, a.hi, a.tol),
                   "others_held": OTHERS_HELD, "recommended": RECOMMENDED_HOW},
        "runs": a.runs,
        "not_exercised": list(a.not_exercised),
        "warnings": [{"message": m, "runs": n} for m, n in a.warnings],
        "segments": [{"segment": s.index, "status": s.status, "note": s.note, "exercised_in": list(s.exercised_in),
                      "scenario_scale": s.scenario_scale,
                      "scenario_tcp_speed_mm_s": s.scenario_tcp_speed_mm_s, "recommended_scale": s.recommended_scale,
                      "recommended_tcp_speed_mm_s": s.recommended_tcp_speed_mm_s,
                      "cases": {cs.case: case_entry(cs) for cs in s.cases}} for s in a.segments],
        "cycle_time_s": {"scenario": scenario_ct, "recommended": recommended_ct,
                         "change": None if recommended_ct is None else recommended_ct - scenario_ct,
                         **({"why_none": NO_CYCLE_TIME.format(list(a.not_safe))} if recommended_ct is None else {})},
        "recommended_run": {c: _final(f) for c, f in a.finals.items()},
        "wall_time_s": a.wall_time_s,
        "refinements": [{"round": r.round, "case": r.case, "segment": r.segment, "others_at": list(r.others_at),
                         "highest_safe_scale": r.search.safe_scale, "was": r.was, "now": r.now,
                         "summary": r.search.said, "bounded_by": bound(r.search)} for r in a.refinements],
        "runs_in_process": a.runs_in_process,
        "run_counts": None if a.run_counts is None else list(a.run_counts),
        "notes": list(a.notes),
    }
    if a.script is not None:  # a program: each segment is a move (program.py), and recommended.script's re-run
        traj = moves(cfg)
        doc["search"]["scale"] = PROGRAM_SCALE
        for entry, seg in zip(doc["segments"], a.segments, strict=True):
            w = traj.windows[seg.index]
            entry["move"] = {"line": w.line, "kind": w.kind, "name": w.name, "unit": w.unit, "program_v": w.v,
                             "program_a": w.a, "recommended_v": move_cells(traj, seg.index, seg.recommended_scale)[-1]}
            for cs in entry["cases"].values():
                cs["highest_safe_v"] = None if cs["highest_safe_scale"] is None else w.v * cs["highest_safe_scale"]
        doc["recommended_script_run"] = {c: _final(f) for c, f in a.script_runs.items()}
    return doc


def csv_text(a: Assessment) -> str:
    """segment_speeds.csv: one row per segment and case, the decided values (CSV_COLUMNS; README.md)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    traj = moves(a.config)  # a program's segments are its moves: their columns after the others (program.py)
    w.writerow(CSV_COLUMNS + (() if traj is None else PROGRAM_COLUMNS))
    for seg in a.segments:
        for cs in seg.cases:
            d = cs.decided
            b = d.search.result.bound
            more = [] if traj is None else [csv_cell(x) if isinstance(x, float) else "" if x is None else x
                                            for x in move_cells(traj, seg.index, d.search.safe_scale)]
            w.writerow([seg.index, cs.case, d.search.status, csv_cell(d.search.safe_scale),
                        csv_cell(d.tcp_speed_mm_s), csv_cell(seg.scenario_scale),
                        csv_cell(seg.scenario_tcp_speed_mm_s), csv_cell(seg.recommended_scale),
                        "" if b is None else folded(b.outcome.reason)[0], len(cs.verdicts), cs.decided_by,
                        csv_cell(cs.rounds[0].search.safe_scale)] + more)
    return buf.getvalue()


def parts_csv(a: Assessment) -> str:
    """parts.csv: one row per generated body part and case at the recommended speeds (report_summary.part_rows):
    the per-part detail the report's tables sum up per region and mount."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(PART_COLUMNS)
    for row in part_rows(a):
        w.writerow([csv_cell(v) for v in row.values()])
    return buf.getvalue()


def recommended_toml(a: Assessment) -> str:
    """recommended.toml: the scenario at the recommended scales, said where a segment has none (a program's: the
    scenario running recommended.script, beside it)."""
    if a.script is not None:
        head = ["# Written by `vphri assess`: the scenario running recommended.script (beside this file), the program",
                "# with each move's v and a at the lowest over the cases of their highest safe factors (rounded down);",
                "# a move that was not assessed, or has no safe speed, keeps its v and a (the script says which)."]
        return "\n".join(head) + "\n" + scenario_to_toml(a.script_config)
    none, untested = list(a.not_safe), list(a.not_exercised)
    head = ["# Written by `vphri assess`: the scenario with the recommended speed of every segment, the lowest",
            "# over the cases of their highest safe fractions of the joint limits (task.speed_scale = 1, so each",
            "# segment_speed_scales factor is that fraction)."]
    if none:
        head.append(f"# NOT SAFE: segments {none} have no safe speed in the bracket; they keep the scenario's speed.")
    for i in untested:
        seg = a.segments[i]
        head.append(f"# Segment {i}: NOT ASSESSED, the scenario's own scale {seg.scenario_scale:g} kept: "
                    + ("reached in no case (the task stops before it)." if seg.note == NOT_REACHED_NOTE else
                       "not tested by any body part (no run of any case touched one in it)."))
    out = dataclasses.replace(a.recommended_config, name=f"{a.config.name}-recommended")
    return "\n".join(head) + "\n" + scenario_to_toml(out)


def write(a: Assessment, tmp: Path, started: str, t0: float) -> dict:
    """Every output of `a` into the (staged) directory `tmp`; returns the assessment.json document."""
    doc = document(a)
    atomic_write_text(tmp / "assessment.json", json.dumps(doc, indent=2, default=str) + "\n")
    atomic_write_text(tmp / "segment_speeds.csv", csv_text(a))
    atomic_write_text(tmp / "recommended.toml", recommended_toml(a))
    if a.parts is not None:
        atomic_write_text(tmp / "parts.csv", parts_csv(a))
    if a.script is not None:
        atomic_write_text(tmp / SCRIPT, a.script)
    info = run_info(started, time.perf_counter() - t0, scenario=a.config.name, runs=a.runs)
    atomic_write_text(tmp / "run.json", json.dumps(info, indent=2) + "\n")
    write_report(tmp, a, info["command"], info)
    return doc


def write_assessment(cfg, out: str | Path, *, cases, workers: int | None = 1, scheduler: str | None = None,
                     lo: float = LO, hi: float = HI, tol: float = TOL, overwrite: bool = False,
                     progress=None, parts=None) -> tuple[Path, dict, Assessment]:
    """Assess (assess.assess) and write everything into `out` at once. Returns (out, the assessment.json
    document, the Assessment). `parts`: the generated body parts of a scenario without any (default:
    parts.generated_parts)."""
    check(cfg, cases, lo, hi, tol, parts)  # before a worker starts or the directory is staged
    started, t0 = now(), time.perf_counter()
    store = RunStore(out)
    if store.found and progress:
        progress(f"resuming: {len(store.found)} finished runs kept in {store.path} (each used where its scenario is "
                 "unchanged)")
    runner = Runner(workers, scheduler, progress, store)
    ok = False
    try:
        with staged_directory(out, overwrite=overwrite, kind="assess") as tmp:
            a = assess(cfg, cases=cases, lo=lo, hi=hi, tol=tol, runner=runner, parts=parts)
            doc = write(a, tmp, started, t0)
        ok = True
    finally:
        runner.close(cancel=not ok)
        if ok:
            store.remove()
        elif store.path.is_dir():
            print(f"vphri assess: {len(list(store.path.glob('*.json')))} finished runs kept in {store.path}: the same "
                  "command resumes from them", file=sys.stderr)
    return Path(out), doc, a

"""The outputs of ``vphri assess`` (issue 23), written into a staged directory (core.outputs: the whole
directory appears at once, or not at all): assessment.json, segment_speeds.csv, recommended.toml, the
re-run of recommended.toml in every case (its verdicts: safe by construction, or why not), run.json, and
report.html / report.md (studies/assess/report.py).
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

from ...core.outputs import atomic_write_text, staged_directory
from ...core.provenance import now, run_info
from ...robots.assets import model_record
from ...run.simulate import simulate
from ...scenario.write import scenario_to_toml
from .assess import (
    HI,
    LO,
    REFINE_ROUNDS,
    TOL,
    Runner,
    assess,
    at_scales,
    base_scales,
    check,
    contact_segments,
    recommend,
    refine,
    tcp_peaks_mm_s,
)
from .report import write_report
from .rounds import bound, case_entry, csv_text, decide
from .run import governing_limit, record_segments, windows
from .search import evaluations_needed, grid_evaluations


def final_runs(cfg, cases, recommended, runner: Runner | None = None, parts=None) -> tuple[dict, dict | None]:
    """recommended.toml (the scenario's case) and the other cases at the same speeds, each run once:
    (their results keyed by case, None). With generated body parts: every part in every case on `runner`
    ({case: {part name: record}}), and the results are the runs of each case's worst part (its largest ratio
    to a limit: the one the report draws), simulated once more here for their time series."""
    if parts is None:
        return {c: simulate(at_scales(cfg, c, recommended)) for c in cases}, None
    runner.prefetch(cfg, [(c, tuple(recommended), p) for c in cases for p in parts])
    records = {c: {p.name: runner.record(cfg, c, tuple(recommended), p) for p in parts} for c in cases}
    by_name = {p.name: p for p in parts}
    results = {}
    for c, recs in records.items():
        rated = [(max(ep["ratio"] or 0.0 for ep in r["parts"][0]["episodes"]), name) for name, r in recs.items()
                 if r["valid"] and r["parts"] and r["parts"][0]["episodes"]]
        if rated:
            results[c] = simulate(at_scales(cfg, c, recommended, by_name[max(rated)[1]]))
    return results, records


def _first_reason(rec: dict) -> str:
    return rec["reasons"][0] if rec["reasons"] else ""


def verdict_of_records(records: dict[str, dict], win) -> dict:
    """verdict_of for generated body parts, one run each: safe if every run is valid and within its limits."""
    bad = [n for n, r in records.items() if not r["valid"]]
    over = [n for n, r in records.items() if r["valid"] and not all(p["within_limits"] is not False
                                                                     for p in r["parts"])]
    safe = not bad and not over
    n = len(records)
    if safe:
        why = f"safe by construction: each of the {n} body parts a valid run within its limits"
    else:
        why = "not safe: " + "; ".join(
            ([f"{len(bad)} of {n} runs invalid (first: {bad[0]}, {_first_reason(records[bad[0]])})"] if bad else [])
            + ([f"{len(over)} of {n} body parts over a limit (first: {over[0]})"] if over else []))
    stopped = [n for n, r in records.items() if r["t_interp_end_s"] is not None and r["t_interp_end_s"] < win[-1][0]]
    if stopped:
        why += (f"; in {len(stopped)} of the {n} runs the task stopped before its last segment (a reaction's stop "
                "that did not release)")
    return {"safe": safe, "valid": not bad, "within_limits": not over, "verdict": why, "segments_not_run": [],
            "invalid_runs": len(bad), "over_limit": len(over)}


def worst_episodes_of_records(records: dict[str, dict], parts) -> list[dict]:
    """worst_episodes for generated body parts: per part its worst episode in its run (None without contact),
    its position, and whether the run is valid (an invalid run's episodes are no verdict)."""
    out = []
    for p in parts:
        r = records[p.name]
        eps = r["parts"][0]["episodes"] if r["parts"] else []
        ep = max(eps, key=lambda e: e["ratio"] or 0.0) if eps and r["valid"] else None
        out.append({"body_part": p.name, "run_part": r["parts"][0]["name"] if r["parts"] else None,
                    "body_region": p.body_region, "mount": p.mount, "position": p.position, "along": p.along,
                    "valid": r["valid"], "reason": _first_reason(r),
                    "within_limits": (r["parts"][0]["within_limits"] if r["parts"] else None) if r["valid"] else None,
                    "worst_episode": ep})
    return out


def verdict_of(result) -> dict:
    """Safe by construction (valid, every body part within its limits), or why not; and where the task
    stopped if a reaction stopped it for good (the segments after that are not run in this case)."""
    s = result.summary()
    safe = bool(s.get("valid")) and s.get("within_limits") is True
    why = ("safe by construction: a valid run, every body part within its limits" if safe else
           "not safe: " + ("invalid run (" + "; ".join(s.get("invalid_reasons") or ()) + ")" if not s.get("valid")
                           else str(s.get("verdict"))))
    win = windows(result.config)
    end = float(result["t_interp"][-1])
    unrun = [i for i, (a, _, _) in enumerate(win) if end < a]
    if unrun:
        if safe:  # safe as far as it went: not the whole task
            why = why.replace("safe by construction:", "safe by construction for the segments it ran:", 1)
        why += (f"; in this re-run of recommended.toml the task stopped at {end:.3f} s of its time (a reaction's stop "
                f"that did not release), so segments {', '.join(map(str, unrun))} are not run in this case")
    return {"safe": safe, "valid": s.get("valid"), "within_limits": s.get("within_limits"), "verdict": why,
            "segments_not_run": unrun}


def worst_episodes(result) -> list[dict]:
    """Per body part of a run: its worst episode (the largest ratio to its limit), or None without contact."""
    out = []
    s = result.summary()
    for p in s.get("body_parts") or ():
        eps = p.get("episodes") or []
        ep = max(eps, key=lambda e: e["ratio"] or 0.0) if eps else None
        out.append({"body_part": p["name"], "run_part": p["name"], "body_region": p.get("body_region"),
                    "mount": p.get("mount"), "position": p["name"],
                    "along": None, "valid": bool(s.get("valid")), "reason": "; ".join(s.get("invalid_reasons") or ()),
                    "within_limits": p.get("within_limits"),
                    "worst_episode": None if ep is None else {**ep, "governing_limit": governing_limit(ep)}})
    return out


def build(cfg, searches: dict, finals: dict, *, lo, hi, tol, wall_time_s: float, records: dict | None = None,
          refined=()) -> dict:
    """The assessment.json document (`records`: the final runs of generated body parts, final_runs; `refined`:
    (round, the other segments' scales, Search) of every refinement, rounds.case_entry)."""
    base = base_scales(cfg)
    rec = searches["recommended"]
    rec_scales = tuple(base[i] if r is None else r for i, r in enumerate(rec))
    resolved_rec = at_scales(cfg, cfg.case, rec_scales)
    base_tcp, rec_tcp = tcp_peaks_mm_s(at_scales(cfg, cfg.case, base)), tcp_peaks_mm_s(resolved_rec)
    segments, tcp = [], {}
    for i in range(len(base)):
        per_case = {s.case: case_entry(cfg, base, s, refined, tcp) for s in searches["searches"] if s.segment == i}
        segments.append({"segment": i, "scenario_scale": base[i], "scenario_tcp_speed_mm_s": base_tcp[i],
                         "recommended_scale": rec[i], "recommended_tcp_speed_mm_s": rec_tcp[i] if rec[i] else None,
                         "cases": per_case})
    record = model_record(cfg.robot.model)
    parts = searches.get("parts")
    if parts is None:
        body_parts = [{"name": n, "body_region": p.body_region, "mount": "transient" if p.transient else "clamped",
                       "position": n} for n, p in cfg.body_parts]
        final = {c: {**verdict_of(r), "worst_episodes": worst_episodes(r)} for c, r in finals.items()}
    else:
        body_parts = [p.as_dict() | {"position": p.position} for p in parts]
        win = windows(resolved_rec)
        final = {c: {**verdict_of_records(recs, win), "worst_episodes": worst_episodes_of_records(recs, parts)}
                 for c, recs in records.items()}
    return {
        "scenario": cfg.name, "robot": cfg.robot.model, "model_file": record["model_file"],
        "model_sha256": record["model_sha256"], "cases": sorted({s.case for s in searches["searches"]}),
        "body_parts": body_parts,
        "generated_parts": None if parts is None else {
            "count": len(parts), "positions": sorted({p.position for p in parts}, key=lambda t: float(t.split()[0])),
            "regions": list(dict.fromkeys(p.body_region for p in parts)),
            "mounts": list(dict.fromkeys(p.mount for p in parts)),
            "how": "the scenario has no body parts: every region and mount at the risk map's positions along the task "
                   "(studies/assess/parts.py), one run each; a segment's search takes the parts touched in it at the "
                   "scenario's speeds (or with no verdict there), the worst first, sharing one bracket "
                   "(search.highest_safe_over)",
            "screening_runs": len(parts) * len(searches["screening"] or ())},
        "search": {"scale": "fraction of the robot's rated joint speed and acceleration limits, per segment",
                   "lo": lo, "hi": hi, "tol": tol, "per_search_at_most": evaluations_needed(lo, hi, tol),
                   "grid_of_same_resolution": grid_evaluations(lo, hi, tol),
                   "others_held": "every other segment at the scenario's own scale; a body part judged only on "
                                  "the episodes that begin during the searched segment (segments are rest to rest)",
                   "recommended": "the lowest over the cases of their highest safe scales (a case whose task never "
                                  "reaches the segment has no say in it)"},
        "runs": searches["runs"],
        "segments": segments,
        "cycle_time_s": _cycle_times(windows(at_scales(cfg, cfg.case, base))[-1][1], windows(resolved_rec)[-1][1]),
        "recommended_run": final,
        "wall_time_s": wall_time_s,
    }


def _cycle_times(scenario: float, recommended: float) -> dict:
    """The cycle times [s], and their change: recommended - scenario (negative: the recommendation is faster)."""
    return {"scenario": scenario, "recommended": recommended, "change": recommended - scenario}


def recommended_toml(cfg, doc: dict) -> str:
    rec = tuple(s["recommended_scale"] if s["recommended_scale"] is not None else s["scenario_scale"]
                for s in doc["segments"])
    none = [s["segment"] for s in doc["segments"] if s["recommended_scale"] is None and
            any(c["status"] == "none-safe" for c in s["cases"].values())]
    unrun = [s["segment"] for s in doc["segments"] if s["recommended_scale"] is None and s["segment"] not in none]
    head = ["# Written by `vphri assess`: the scenario with the recommended speed of every segment, the lowest",
            "# over the cases of their highest safe fractions of the joint limits (task.speed_scale = 1, so each",
            "# segment_speed_scales factor is that fraction)."]
    if none:
        head.append(f"# NOT SAFE: segments {none} have no safe speed in the bracket; they keep the scenario's speed.")
    if unrun:
        head.append(f"# Segments {unrun} are reached in no case (the task stops before them): the scenario's speed, "
                    "unassessed.")
    out = dataclasses.replace(at_scales(cfg, cfg.case, rec), name=f"{cfg.name}-recommended")
    return "\n".join(head) + "\n" + scenario_to_toml(out)


def write_assessment(cfg, out: str | Path, *, cases, workers: int | None = 1, scheduler: str | None = None,
                     lo: float = LO, hi: float = HI, tol: float = TOL, overwrite: bool = False,
                     progress=None, parts=None) -> tuple[Path, dict, dict]:
    """Search, re-run the recommendation, write everything into `out` at once. Returns (out, the
    assessment.json document, the final runs' results by case). `parts`: the generated body parts of a
    scenario without any (default: parts.generated_parts)."""
    check(cfg, cases, lo, hi, tol, parts)  # before a worker starts or the directory is staged
    started, t0 = now(), time.perf_counter()
    runner = Runner(workers, scheduler, progress)
    ok = False
    try:
        with staged_directory(out, overwrite=overwrite, kind="assess") as tmp:
            doc, finals = _assess_and_write(cfg, tmp, cases, runner, lo, hi, tol, parts, started, t0)
        ok = True
    finally:
        runner.close(cancel=not ok)
    return Path(out), doc, finals


def _lowered(searches: dict) -> tuple[float, ...]:
    return tuple(s if s is not None else b for s, b in zip(searches["recommended"], searches["base"], strict=True))


def _assess_and_write(cfg, tmp: Path, cases, runner, lo, hi, tol, parts, started, t0) -> tuple[dict, dict]:
    searches = assess(cfg, cases=cases, lo=lo, hi=hi, tol=tol, runner=runner, parts=parts)
    searches["base"] = base_scales(cfg)
    generated = searches["parts"]
    rec = _lowered(searches)
    if runner.progress:
        runner.progress("re-running the recommendation (recommended.toml) in every case"
                        + (f", each of the {len(generated)} body parts" if generated else ""))
    finals, records = final_runs(cfg, cases, rec, runner, generated)
    in_process = len(finals)
    refinements, refined, n = [], [], len(rec)
    for round_ in range(REFINE_ROUNDS):
        if generated is None:
            failing = {c: (contact_segments(r), None) for c, r in finals.items() if not verdict_of(r)["safe"]}
        else:
            failing = {}
            for c, recs in records.items():
                bad = [p for p in generated if not _part_safe(recs[p.name])]
                if bad:
                    failing[c] = (sorted({i for p in bad for i in record_segments(recs[p.name],
                                                                                  windows(at_scales(cfg, c, rec)))}),
                                  bad)
        if not any(segs for segs, _ in failing.values()):
            break
        for c, (segs, bad) in failing.items():
            for s in refine(cfg, c, segs, list(rec), lo=lo, hi=hi, tol=tol, runner=runner,
                            records=None if records is None else records[c], parts=bad):
                before = searches["recommended"][s.segment]
                refined.append((round_ + 1, rec, s))
                searches["recommended"] = recommend([d for _, d in decide(searches["searches"], refined)], n)
                refinements.append({"round": round_ + 1, "case": c, "segment": s.segment, "others_at": list(rec),
                                    "highest_safe_scale": s.result.safe_scale, "was": before,
                                    "now": searches["recommended"][s.segment],
                                    "summary": s.note or s.result.summary(), "bounded_by": bound(s)})
        rec = _lowered(searches)
        finals, records = final_runs(cfg, cases, rec, runner, generated)
        in_process += len(finals)
    # The runs of the executor (searches, and with generated parts their screening and final runs); the
    # final runs made here, in this process (the recommendation in every case, or each case's worst part).
    searches["runs"] = runner.count
    doc = build(cfg, searches, finals, lo=lo, hi=hi, tol=tol, wall_time_s=time.perf_counter() - t0, records=records,
                refined=refined)
    doc["refinements"] = refinements
    doc["runs_in_process"] = in_process
    doc["run_counts"] = None if generated is None else runner.tally()
    atomic_write_text(tmp / "assessment.json", json.dumps(doc, indent=2, default=str) + "\n")
    atomic_write_text(tmp / "segment_speeds.csv", csv_text(doc))
    atomic_write_text(tmp / "recommended.toml", recommended_toml(cfg, doc))
    info = run_info(started, time.perf_counter() - t0, scenario=cfg.name, runs=doc["runs"])
    atomic_write_text(tmp / "run.json", json.dumps(info, indent=2) + "\n")
    write_report(tmp, doc, finals, cfg, info["command"], info)
    return doc, finals


def _part_safe(rec: dict) -> bool:
    return rec["valid"] and all(p["within_limits"] is not False for p in rec["parts"])

"""The report of ``vphri assess``: report.html (self-contained, prints on A4) and report.md, built with the
document model of vphri_mj.report.document from the assessment (assessment.Assessment: its searches, rounds,
and the re-run of recommended.toml in every case with the worst episode's series).

The body, whose tables do not grow with the number of body parts (report_summary.py): the scope; the decision,
on the first page (report_decision.py: per segment the speed to set, which case and body part bound it, the
segments not exercised, the re-run per case with any trapped body part, the warnings); what was assessed
(report_assessed.py: the body parts, the task, the flange path with the parts on it); the verdicts at the
recommended speeds (the scenario's own parts: per part, mount and case both limits, transient and quasi-static,
of force and pressure beside the worst simulated value of each, the margin, the governing criterion and the
finding; generated parts: one row per region and mount with its limits and each case's worst finding); per
segment each case's highest safe scale in a word and the cycle time; the risk map (studies/assess/figures.py);
the assumptions (every input that shapes the verdict). The appendices: the worst episodes' force and pressure
over time with both limits; per segment and case the bound that limits each value and the round that decided it
(studies/assess/rounds.py), and the refinements; with generated parts, each criterion per region, mount and
case (each part's in parts.csv, write.py); the texts folded out of the tables (report_decision.Notes); the
command that reproduces the report; provenance.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

from ...human.episodes import TRANSIENT_S
from ...human.pressure import FORBIDDEN
from ...report.document import Image, KeyValues, Paragraph, Preformatted, Report, Section, Table, fixed, percent
from ...report.html import write_html
from ...report.markdown import write_markdown
from ...robots.assets import model_record
from .assessment import OTHERS_HELD, RECOMMENDED_HOW, Assessment, Refinement, WorstEpisode, positions
from .figures import episode_title, risk_map, worst_figure
from .program import SCALE as PROGRAM_SCALE
from .program import move_tables, program_task
from .report_assessed import CANNOT_SEE, STANDARD, assessed_section, assumptions_section, limits_of
from .report_decision import NOT_EXERCISED, Notes, decision_rows, decision_section
from .report_summary import speed_header, speed_rows, summary_header, summary_rows
from .search import evaluations_needed, grid_evaluations

__all__ = ("CANNOT_SEE", "STANDARD", "build_report", "case_rows", "region_rows", "write_report")


def _runs(a: Assessment, case: str, part: str | None) -> tuple[int, int]:
    """(valid, invalid) runs of a case (of one generated part, or all runs of the case), each distinct run
    counted once: the tally of every run the executor made (run_counts), else the searches' own."""
    tally = [t for t in a.run_counts or () if t["case"] == case and (part is None or t["body_part"] == part)]
    if tally:
        return sum(t["valid"] for t in tally), sum(t["invalid"] for t in tally)
    seen: dict[str, bool] = {}
    for seg in a.segments:
        for cs in seg.cases:
            if cs.case == case:
                for r in cs.rounds:
                    for e in r.search.result.evaluations:
                        seen[e.outcome.detail["run"]] = bool(e.outcome.detail["valid"])
    return sum(seen.values()), sum(not v for v in seen.values())


#: The four criteria of a region's table: (header, the episode's peak key, which phase it is measured in, unit).
PHASES = (("F trans. [N]", "transient_peak_N", None), ("F q.-s. [N]", "peak_force_N", "quasi-static"),
          ("p trans. [N/cm²]", "transient_peak_pressure_N_per_cm2", None),
          ("p q.-s. [N/cm²]", "peak_pressure_N_per_cm2", "quasi-static"))


def _episodes(final, w: WorstEpisode) -> list[dict]:
    """Every episode (its summary) of a body part's valid run at the recommendation."""
    if not w.valid:
        return []
    run = final.runs[w.body_part] if w.body_part in final.runs else next(iter(final.runs.values()))
    return [e.summary for p in run.parts if p.name == w.run_part for e in p.episodes]


def _cell(worst: float | None, limit: float) -> str:
    """"worst / limit", kept on one line (no-break spaces)."""
    return f"{'–' if worst is None else f'{worst:.0f}'}\u00a0/\u00a0{limit:g}"


def _held(final) -> set[str]:
    """The body parts (their names in the assessment) still clamped at the end of the case's re-run (valid runs:
    an invalid run is no verdict)."""
    out = set()
    for key, run in final.runs.items():
        for p in run.parts if run.valid else ():
            if getattr(p, "released", None) is False:
                out.add(p.name if len(final.runs) == 1 else key)
    return out


def region_rows(a: Assessment, notes: Notes | None = None) -> dict[str, tuple[tuple, ...]]:
    """Per body region its rows, one per mount and case, at the recommended speeds: both limits of force and
    pressure (transient and quasi-static) beside the worst value of each over the region's body parts (with
    generated parts: over the positions along the task), the margin to the governing limit and where it is
    found, and how many contact episodes the worst part's run had where more than one (a part struck again and
    again: every strike is judged, the worst shown); a part still clamped at the run's end is named (trapped),
    never "within"; an invalid run is no verdict and is counted, never drawn on."""
    notes = notes or Notes()
    out: dict[str, list[tuple]] = {}
    generated = a.parts is not None
    for case, final in a.finals.items():
        held = _held(final)
        groups: dict[tuple, list[WorstEpisode]] = {}
        for w in final.worst_episodes:
            groups.setdefault((w.body_region, w.mount) if generated else (w.body_part,), []).append(w)
        for ws in groups.values():
            region, mount = ws[0].body_region, ws[0].mount
            runs = ([sum(x) for x in zip(*(_runs(a, case, w.body_part) for w in ws), strict=True)] if generated
                    else _runs(a, case, None))
            valid = [w for w in ws if w.valid]
            eps = [e for w in valid for e in _episodes(final, w)]
            cells = []
            for (_, key, phase), limit in zip(PHASES, limits_of(region, mount), strict=True):
                vals = [e[key] for e in eps if e.get(key) is not None and (phase is None or e.get("kind") == phase)]
                cells.append(_cell(max(vals) if vals else None, limit))
            hit = [w for w in valid if w.episode]
            trapped = sorted(w.body_part if generated else w.run_part for w in ws
                             if (w.body_part if generated else w.run_part) in held)
            if hit:
                w = max(hit, key=lambda x: x.episode["ratio"])
                margin, crit = 1.0 - w.episode["ratio"], w.episode["governing_limit"]
                if crit == FORBIDDEN:  # a free skull or face touched: over whatever the force (iso.forbidden)
                    crit = "no contact permitted"
                finding = f"{'within' if w.episode['ratio'] <= 1.0 else 'OVER'}: {crit} ({w.position})"
                struck = len(_episodes(final, w))  # a part struck again and again: each strike judged, all counted
                if struck > 1:
                    finding += f"; {struck} contact episodes"
            elif valid:
                margin, finding = None, "not touched (untested)"
            else:
                margin, finding = None, "no valid run"
            if trapped and generated:
                finding = f"TRAPPED in {len(trapped)} of {len(ws)} runs (in contact at the end); {finding}"
            elif trapped:
                finding = f"TRAPPED: {', '.join(trapped)} still clamped at the end; {finding}"
            valid_runs, invalid_runs = runs
            out.setdefault(region, []).append((mount, case, *cells, margin, finding,
                                               f"{valid_runs}\u00a0/\u00a0{invalid_runs}"))
    return {k: tuple(v) for k, v in out.items()}


REGION_HEADER = ("mount", "case", *(h for h, *_ in PHASES), "margin [-]", "finding (where)", "runs ok / invalid")


CAPTION = ("each criterion's worst simulated value / its limit at the recommended speeds (F: force, p: pressure; "
           "trans.: transient, q.-s.: quasi-static), the margin to the governing limit (1 - worst / limit), the "
           "finding (within or OVER, the governing criterion, where; how many contact episodes the part had where more "
           "than one, each judged by its own limits), and the valid and invalid runs")


def region_table(a: Assessment, notes: Notes) -> Table:
    """Each criterion's worst value per region (the scenario's parts: per body part), mount and case: in the body
    for the scenario's own parts, in the appendix for generated ones (the body's table sums them up)."""
    rows = tuple((g, *r) for g, rs in region_rows(a, notes).items() for r in rs)
    header = ("region", *REGION_HEADER)
    if a.parts is None:
        return Table(header, rows, caption=f"Per body part and case: {CAPTION}", formats={"margin [-]": percent(0)})
    keep = [k for k, h in enumerate(header) if h != "finding (where)"]  # the finding: the body's table
    return Table(tuple(header[k] for k in keep), tuple(tuple(r[k] for k in keep) for r in rows),
                 caption=f"Per region, mount and case, over all {len(positions(a.parts))} positions along the task: "
                         "each criterion's worst simulated value / its limit at the recommended speeds (F: force, p: "
                         "pressure; trans.: transient, q.-s.: quasi-static), the margin to the governing limit (1 - "
                         "worst / limit), and the valid and invalid runs",
                 formats={"margin [-]": percent(0)})


def _reason(search, notes: Notes) -> str | None:
    b = search.result.bound
    return None if b is None else notes.fold(b.outcome.reason)


def case_rows(a: Assessment, notes: Notes | None = None) -> tuple[tuple, ...]:
    """Per segment and case the decided highest safe scale, its TCP speed, the bound that limits it and the
    round that decided it; the first round's scale where a refinement replaced it."""
    notes = notes or Notes()
    rows = []
    for seg in a.segments:
        for cs in seg.cases:
            d, first = cs.decided, cs.rounds[0]
            b = _reason(d.search, notes)
            status = d.search.status
            why = (notes.fold(d.search.said) if status in ("not-reached", NOT_EXERCISED) else b if b else
                   "whole bracket safe")
            scale = None if status in ("not-reached", NOT_EXERCISED) else d.search.result.safe_scale
            rows.append((seg.index, cs.case, status, scale, d.tcp_speed_mm_s if scale is not None else None, why,
                         cs.decided_by, first.search.result.safe_scale if cs.decided_by != first.label else None))
    return tuple(rows)


def refinement_rows(a: Assessment, notes: Notes) -> tuple[tuple, ...]:
    """Each refinement: round, case, segment, what its search found (folded) and what became of the value."""
    def change(r: Refinement) -> str:
        if r.was is None and r.now is None:
            return "still no safe speed"
        return f"{'lowered' if r.now != r.was else 'kept'}: {r.was if r.was is None else f'{r.was:.4f}'} -> " \
               f"{r.now if r.now is None else f'{r.now:.4f}'}"
    return tuple((r.round, r.case, r.segment, notes.fold(r.search.said), change(r)) for r in a.refinements
                 if not (r.was is None and r.now is None))


def still_none(a: Assessment) -> Paragraph | None:
    """The refinements that found no safe speed where the search found none either, in one sentence per case."""
    by_case: dict[str, dict[int, list[int]]] = {}
    for r in a.refinements:
        if r.was is None and r.now is None:
            by_case.setdefault(r.case, {}).setdefault(r.segment, []).append(r.round)
    if not by_case:
        return None
    said = "; ".join(f"case {c}: " + ", ".join(f"segment {k} (round{'s' if len(v) > 1 else ''} "
                                               f"{', '.join(map(str, v))})" for k, v in segs.items())
                     for c, segs in by_case.items())
    return Paragraph(f"Refinements that found no safe speed where the search found none either: {said}.")


def _index(final, w: WorstEpisode) -> int | None:
    """The worst episode's number in its run (the record's, matched by its start)."""
    for e in (e for run in final.runs.values() for p in run.parts if p.name == w.run_part for e in p.episodes):
        if e.summary.get("start_s") == w.episode.get("start_s"):
            return e.index
    return None


def _scope(a: Assessment) -> KeyValues:
    cfg = a.config
    model = model_record(cfg.robot.model)
    if a.parts is not None:
        regions = len({p.body_region for p in a.parts})
        mounts = len({p.mount for p in a.parts})
        parts = (f"none in the scenario: {len(a.parts)} generated ({regions} regions x {mounts} mounts x "
                 f"{len(positions(a.parts))} positions along the task), one run each")
    else:
        parts = ", ".join(f"{n} ({p.body_region}, {p.mount})" for n, p in cfg.body_parts)
    return KeyValues((
        ("scenario", cfg.name), ("robot", f"{cfg.robot.model}: {model['model_file']}"),
        ("model sha256", model["model_sha256"]),
        ("task", program_task(a) or f"{len(a.segments)} segments through {len(cfg.task.waypoints)} waypoints"
                 + (", back home" if cfg.task.return_home else "")),
        ("body parts", parts), ("cases", ", ".join(sorted(set(a.cases)))),
        ("standard", "ISO/TS 15066:2016 Annex A (Assumptions)")))


def verdicts_section(a: Assessment, notes: Notes) -> Section:
    """The verdicts at the recommended speeds: per body part and case (the scenario's own parts), or, generated,
    one row per region and mount with each case's worst finding (report_summary.summary_rows), the per-criterion
    table in the appendix and each part's row in parts.csv."""
    said = ("At the recommended speeds (recommended.toml, run once more in every case), per region both limits "
            "of ISO/TS 15066 Annex A, force and pressure: the transient limit over a contact's first "
            f"{TRANSIENT_S:g} s, the quasi-static one after it. A body part still clamped at the end of its run is "
            "trapped: a finding whatever its peaks.")
    if a.parts is None:
        return Section("Verdicts per body part and case", (Paragraph(said), region_table(a, notes)))
    n = len(positions(a.parts))
    return Section("Verdicts per body region and mount", (
        Paragraph(f"{said} One row per region and mount, over its {n} positions along the task: per case the worst "
                  "finding (OVER or within, the ratio to the governing limit, which criterion, where), how many "
                  "of its runs left the part trapped and how many were invalid (no verdict). Each criterion's "
                  "worst value per mount and case is in the appendix (Verdicts in detail); every body part's, in "
                  "parts.csv beside this report."),
        Table(summary_header(a), summary_rows(a),
              caption=f"Per region and mount, the worst of its {n} positions at the recommended speeds, per case: "
                      "OVER or within, the ratio to the governing limit, which criterion, where along the path"),
    ))


def speeds_section(a: Assessment, notes: Notes) -> tuple[Section, Section]:
    """The speeds: in the body, per segment each case's highest safe scale in a word, the cycle time (and a
    program's moves); in the appendix, per segment and case the bound that limits it, the round that decided it
    and the refinements."""
    scenario_ct, recommended_ct = a.cycle_time_s
    refined = refinement_rows(a, notes)
    unsafe = recommended_ct is None or any(r[2] == "NOT SAFE" for r in decision_rows(a, Notes()))
    none = (f"none: segments {list(a.not_safe)} have no safe speed (recommended.toml: NOT SAFE)" if a.not_safe else
            "none: a segment has no safe speed (recommended.toml: NOT SAFE)")
    body = Section("Speeds per segment and case", (
        Paragraph(("Each segment is a move of the program, its speed a " + PROGRAM_SCALE if a.script is not None else
                   "Each segment's speed is a fraction of the robot's rated joint speed and acceleration limits")
                  + f", searched by bisection in [{a.lo:g}, {a.hi:g}] to a tolerance of {a.tol:g} (at "
                  f"most {evaluations_needed(a.lo, a.hi, a.tol)} runs a search, where a grid of the same resolution "
                  f"takes {grid_evaluations(a.lo, a.hi, a.tol)}); {OTHERS_HELD}. The recommendation is "
                  f"{RECOMMENDED_HOW} (Table 1). {a.runs} runs in all. The bound of each value, the round that "
                  "decided it and the refinements: the appendix (Speeds in detail)."),
        Table(speed_header(a), speed_rows(a),
              caption="Each segment's highest safe scale in each case and its peak TCP speed (the round that decided "
                      "it where a refinement did), or why there is none"),
        *move_tables(a),
        KeyValues((("cycle time at the scenario's speeds [s]", scenario_ct),
                   ("cycle time at the recommended speeds [s]", recommended_ct if not unsafe else none),
                   ("cycle time change, recommended - scenario [s] (negative: faster)",
                    recommended_ct - scenario_ct if not unsafe else none)), caption="Cycle time"),
    ))
    detail = Section("Appendix: speeds in detail", (
        Table(("segment", "case", "status", "highest safe scale [-]", "TCP [mm/s]", "bounded by", "decided by",
               "first round's scale [-]"), case_rows(a, notes),
              caption="Per segment and case the highest safe scale, its peak TCP speed and the bound that limits it, "
                      "from the round that decided it; the first round's scale (the search, the others at the "
                      "scenario's scales) only where a refinement replaced it",
              formats={"highest safe scale [-]": fixed(4), "TCP [mm/s]": fixed(0),
                       "first round's scale [-]": fixed(4)}),
        *((Table(("round", "case", "segment", "searched again (the others at their recommended scales)",
                  "the value"), refined,
                 caption="The refinements: a segment searched again where the recommendation's re-run was not safe"),)
          if refined else ()),
        *((p,) if (p := still_none(a)) else ()),
    ))
    return body, detail


def build_report(a: Assessment, command: list[str], run_json: dict) -> Report:
    """The report (module docstring): the body a reader signs, whose tables do not grow with the number of body
    parts (report_summary), then the appendices with the detail."""
    gen = a.parts is not None
    notes = Notes()
    decision = decision_section(a, notes)
    verdicts = verdicts_section(a, notes)
    figures = []
    for case, final in a.finals.items():
        w = final.worst
        if w is not None and final.series is not None:
            k = _index(final, w)
            named = episode_title(case, w.episode, f"{w.body_part} ({w.body_region}, {w.mount})", k)
            figures.append(Image.of(
                worst_figure(case, final.series, w.episode, w.body_part, w.body_region, w.mount, k),
                f"The worst episode at the recommended speeds, {named}: contact force and peak pressure with the "
                "transient and the quasi-static limits",
                alt=f"force and pressure of case {case}'s worst episode", name=f"worst-episode-{case}"))
    if not figures:
        figures.append(Paragraph("No contact at the recommended speeds in any case: no force to draw."))
    regions = list(dict.fromkeys(p.body_region for p in a.parts)) if gen else []
    risk = Section("Risk map", (
        Paragraph("Every body part's margin to its governing limit (1 - worst value / limit; force and pressure, "
                  "transient and quasi-static) in its run at the recommended speeds, one panel per case"
                  + (f": the {len(a.parts)} generated body parts ({len(regions)} regions x "
                     f"{len({p.mount for p in a.parts})} mounts x {len(positions(a.parts))} positions along the task), "
                     "one run each." if gen else ": the scenario's own body parts.")),
        Image.of(risk_map(a), "Risk map at the recommended speeds: margin by body region and mount (rows) and "
                                "position (columns), per case", alt="risk map of margins", name="risk-map"),
    ))
    speeds, speeds_detail = speeds_section(a, notes)
    forces = Section("Appendix: the worst episodes", tuple(figures))
    detail = ((Section("Appendix: verdicts in detail", (region_table(a, notes),)),) if gen else ())
    reproduce = Section("Reproduce", (Preformatted(shlex.join(command), caption="The command that wrote this "
                                                                                "report"),))
    prov = Section("Provenance", (KeyValues(tuple((k, v if not isinstance(v, (list, dict)) else json.dumps(v))
                                                  for k, v in run_json.items()), caption="run.json"),))
    body = (decision, assessed_section(a), verdicts, speeds, risk, assumptions_section(a))
    return Report(title=f"Collision assessment: {a.config.name}",
                  subtitle="vphri assess: the safe speed of every task segment, simulated (ISO/TS 15066 Annex A)",
                  scope=_scope(a), sections=(*body, forces, speeds_detail, *detail, notes.section(), reproduce, prov))


def write_report(directory: Path, a: Assessment, command: list[str], run_json: dict) -> list[Path]:
    report = build_report(a, command, run_json)
    return [write_html(report, directory / "report.html"), write_markdown(report, directory / "report.md")]

"""The report of ``vphri assess``: report.html (self-contained, prints on A4) and report.md, built with the
document model of vphri_mj.report.document from the assessment (assessment.Assessment: its searches, rounds,
and the re-run of recommended.toml in every case with the worst episode's series).

Sections: the scope (robot, model file and its SHA-256, task, body parts and mounts, cases, the standard's
table); per body region, mount and case the limit, the worst simulated value at the recommended speeds, the
margin, the governing criterion and the valid and invalid runs; the recommended speed per segment, the highest
safe speed per segment and case with the bound that limits it and the round that decided it (studies/assess/
rounds.py), and the change of the cycle time; the risk map (every body part's margin at the recommended
speeds) and the worst episode's force and pressure over time with their limits (studies/assess/figures.py);
the assumptions; the command that reproduces the report; provenance.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

from ...human import iso
from ...human.pressure import FORBIDDEN
from ...report.document import Image, KeyValues, Paragraph, Preformatted, Report, Section, Table, fixed, percent
from ...report.html import write_html
from ...report.markdown import write_markdown
from ...robots.assets import model_record
from .assessment import (
    GENERATED_HOW,
    NOT_EXERCISED,
    OTHERS_HELD,
    RECOMMENDED_HOW,
    Assessment,
    Refinement,
    WorstEpisode,
    positions,
)
from .figures import risk_map, worst_figure
from .program import SCALE as PROGRAM_SCALE
from .program import move_tables, program_task
from .records import folded
from .search import evaluations_needed, grid_evaluations

STANDARD = ("ISO/TS 15066:2016 Annex A, Table A.2 (quasi-static force limit, effective spring constant and "
            "effective mass per body region; transient limit twice the quasi-static one; no transient contact "
            "with the skull, forehead and face: a free head may not be touched at all, a clamped one is held to "
            "the quasi-static limit), as public copies of the table give it")

#: What the simulation does not see, said in every report (docs/standard-notes.md gives the details).
CANNOT_SEE = (
    "The body part is a box with one linear spring (Annex A's effective spring constant) and, where free, one "
    "effective mass: no tissue layers, no bone, no pain onset, no injury model.",
    "Only the body parts and positions given are assessed: a contact elsewhere along the task is not seen.",
    "The robot is its MJCF model: its masses, inertias, joint friction and controller are what the file and "
    "the scenario say, not a measured robot; sensors are modelled, not read.",
    "A result is a prediction to confirm by measurement with a force/pressure measuring device (ISO/PAS 5672).",
)


#: The worst value and the limit of each governing criterion: (episode keys of the value and the limit, unit).
CRITERIA = {FORBIDDEN: ("transient_peak_N", "transient_limit_N", "N"),  # a free head: its limit 0 N
            "force transient": ("transient_peak_N", "transient_limit_N", "N"),
            "force quasi-static": ("peak_force_N", "limit_N", "N"),
            "pressure transient": ("transient_peak_pressure_N_per_cm2", "transient_pressure_limit_N_per_cm2", "N/cm²"),
            "pressure quasi-static": ("peak_pressure_N_per_cm2", "pressure_limit_N_per_cm2", "N/cm²")}


def _criterion(ep: dict) -> tuple[float | None, float | None, str]:
    """(limit, worst value, unit) of an episode's governing criterion."""
    key = ep["governing_limit"] if ep["governing_limit"] in CRITERIA else f"force {ep.get('kind')}"
    value, limit, unit = CRITERIA.get(key, CRITERIA["force transient"])
    return ep.get(limit), ep.get(value), unit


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


def region_rows(a: Assessment) -> tuple[tuple, ...]:
    """One row per body region, mount and case, at the recommended speeds: the worst over the region's body
    parts (with generated parts: over the positions along the task) by ratio to its governing limit; an
    invalid run is no verdict and is counted, never drawn on."""
    rows = []
    generated = a.parts is not None
    for case, final in a.finals.items():
        groups: dict[tuple, list[WorstEpisode]] = {}
        for w in final.worst_episodes:
            groups.setdefault((w.body_region, w.mount) if generated else (w.body_part,), []).append(w)
        for ws in groups.values():
            valid = [w for w in ws if w.valid]
            hit = [w for w in valid if w.episode]
            region, mount = ws[0].body_region, ws[0].mount
            if generated:
                runs = [sum(x) for x in zip(*(_runs(a, case, w.body_part) for w in ws), strict=True)]
            else:
                runs = _runs(a, case, None)
            if hit:
                w = max(hit, key=lambda x: x.episode["ratio"])
                ep = w.episode
                limit, worst, unit = _criterion(ep)
                margin, crit = 1.0 - ep["ratio"], ep["governing_limit"]
                if crit == FORBIDDEN:  # a free skull or face touched: over whatever the force (iso.forbidden)
                    crit = "no contact permitted (no transient contact with a free head)"
                where = w.position
            elif valid:  # never touched at the recommended speeds: no margin to claim (not tested there)
                limit, worst, unit = iso.transient_limit_N(region, mount), None, "N"
                margin, crit, where = None, "not touched at the recommended speeds (no margin: untested)", ""
            else:
                limit, worst, unit, margin, crit, where = None, None, "", None, "no valid run", ""
            rows.append((region, mount, case, limit, worst, unit, margin, crit, where, *runs))
    return tuple(rows)


def _reason(search) -> str | None:
    b = search.result.bound
    return None if b is None else folded(b.outcome.reason)[0]


def speed_rows(a: Assessment) -> tuple[tuple, ...]:
    """Table 2: per segment the recommendation, the case that bounds it and the bound that limits it there,
    with the round that decided it (rounds.py: the refinement's own bound where a refinement lowered it)."""
    rows = []
    for seg in a.segments:
        reached = {cs.case: cs for cs in seg.cases if cs.decided.search.status not in ("not-reached", NOT_EXERCISED)}
        skipped = [f"case {cs.case} {cs.decided.search.status}" for cs in seg.cases if cs.case not in reached]
        note = f" ({', '.join(skipped)})" if skipped else ""
        if not reached:
            rows.append((seg.index, seg.scenario_scale, seg.scenario_tcp_speed_mm_s, None, None, None, seg.note,
                         None))
            continue
        case, c = min(reached.items(), key=lambda kv: kv[1].decided.search.safe_scale or 0.0)
        b = _reason(c.decided.search)
        rows.append((seg.index, seg.scenario_scale, seg.scenario_tcp_speed_mm_s, seg.recommended_scale,
                     seg.recommended_tcp_speed_mm_s, case, ("whole bracket safe" if b is None else b) + note,
                     c.decided_by))
    return tuple(rows)


def case_rows(a: Assessment) -> tuple[tuple, ...]:
    """Table 3: per segment and case the decided highest safe scale, its TCP speed, the bound that limits it
    and the round that decided it; the first round's scale where a refinement replaced it."""
    rows = []
    for seg in a.segments:
        for cs in seg.cases:
            d, first = cs.decided, cs.rounds[0]
            b = _reason(d.search)
            why = (folded(d.search.said)[0] if d.search.status == NOT_EXERCISED else b if b else
                   folded(d.search.said)[0] if d.search.status == "not-reached" else "whole bracket safe")
            rows.append((seg.index, cs.case, d.search.status, d.search.safe_scale, d.tcp_speed_mm_s, why,
                         cs.decided_by,
                         first.search.safe_scale if cs.decided_by != first.label else None))
    return tuple(rows)


def _refined(r: Refinement) -> Paragraph:
    change = ("no recommendation for the segment before or after it" if r.was is None and r.now is None else
              f"the recommendation {'lowered' if r.now != r.was else 'kept'} from {r.was} to {r.now}")
    return Paragraph(f"Refinement {r.round} (case {r.case}): segment {r.segment} searched again with the "
                     f"other segments at their recommended scales, since the recommendation's re-run was not safe: "
                     f"{folded(r.search.said)[0]}; {change} (Tables 2 and 3 give the value and the bound of the round "
                     "that decides it).")


def build_report(a: Assessment, command: list[str], run_json: dict) -> Report:
    cfg = a.config
    task = cfg.task
    gen = a.parts is not None
    model = model_record(cfg.robot.model)
    if gen:
        regions = list(dict.fromkeys(p.body_region for p in a.parts))
        mounts = list(dict.fromkeys(p.mount for p in a.parts))
        where = positions(a.parts)
        parts = (f"none in the scenario: {len(a.parts)} generated, one run each: every ISO/TS 15066 Annex A region "
                 f"({', '.join(regions)}), {' and '.join(mounts)}, at the risk map's positions along "
                 f"the task ({', '.join(where)} of the flange path), each the scenario's [wall] box "
                 f"(half extents {', '.join(f'{x:g}' for x in cfg.wall.size)} m)")
        described = tuple((f"{g}: spring [N/mm], effective mass if transient [kg], contact model",
                           f"{iso.region(g).stiffness_N_per_mm:g}, {iso.region(g).mass_kg:g}, {cfg.wall.contact_model}")
                          for g in regions)
    else:
        parts = ", ".join(f"{n} ({p.body_region}, {'transient' if p.transient else 'clamped'})"
                          for n, p in cfg.body_parts)
        described = tuple((f"{n}: spring [N/mm], effective mass [kg], contact model",
                           f"{p.ks / 1e3:g}, {'clamped (none)' if not p.transient else f'{p.m_h:g}'}, "
                           f"{p.contact_model}") for n, p in cfg.body_parts)
    scope = KeyValues((
        ("scenario", cfg.name), ("robot", cfg.robot.model), ("model file", Path(model["model_file"]).name),
        ("model sha256", model["model_sha256"]),
        ("task", program_task(a) or f"{len(a.segments)} segments through {len(task.waypoints)} waypoints, dwell "
                 f"{task.dwell:g} s, order {task.order}" + (", back home" if task.return_home else "")),
        ("body parts", parts), ("cases", ", ".join(sorted(set(a.cases)))), ("standard", STANDARD),
        ("timestep [ms]", cfg.timestep * 1e3)))
    verdicts = Section("Verdicts per body region, mount and case", (
        Paragraph("At the recommended speeds (recommended.toml, run once more in every case): "
                  + "; ".join(f"case {c}: {f.verdict.verdict}" for c, f in a.finals.items()) + "."),
        Table(("region", "mount", "case", "limit", "worst", "unit", "margin [-]", "governing criterion", "where",
               "valid runs", "invalid runs"), region_rows(a),
              caption="The limit of the governing criterion, the worst simulated value at the recommended speeds "
                      "(where: the body part or position it is found at), the margin to the limit, and the valid "
                      "and invalid runs " + ("of the region and mount in the case (all positions)" if
                                             gen else "of the case's searches"),
              formats={"limit": fixed(0), "worst": fixed(1), "margin [-]": percent(1)}),
    ))
    figures = []
    for case, final in a.finals.items():
        w = final.worst
        if w is not None and final.series is not None:
            figures.append(Image.of(worst_figure(case, final.series, w.episode, w.body_part),
                                    f"Case {case}: contact force and peak pressure on {w.body_part} "
                                    f"({w.body_region}, {w.mount}) over its worst episode, with the transient "
                                    "and quasi-static limits", alt=f"force and pressure of case {case}'s worst episode",
                                    name=f"worst-episode-{case}"))
    if not figures:
        figures.append(Paragraph("No contact at the recommended speeds in any case: no force to draw."))
    risk = Section("Risk map", (
        Paragraph("Every body part's margin to its governing limit (1 - worst value / limit; force and pressure, "
                  "transient and quasi-static) in its run at the recommended speeds, one panel per case"
                  + (f": the {len(a.parts)} generated body parts ({len(regions)} regions x "
                     f"{len(mounts)} mounts x {len(where)} positions along the task), one run each."
                     if gen else ": the scenario's own body parts.")),
        Image.of(risk_map(a), "Risk map at the recommended speeds: margin by body region and mount (rows) and "
                                "position (columns), per case", alt="risk map of margins", name="risk-map"),
    ))
    scenario_ct, recommended_ct = a.cycle_time_s
    speeds = Section("Recommended speed per segment", (
        Paragraph(("Each segment is a move of the program, its speed a " + PROGRAM_SCALE if a.script is not None else
                   "Each segment's speed is a fraction of the robot's rated joint speed and acceleration limits")
                  + f", searched by bisection in [{a.lo:g}, {a.hi:g}] to a tolerance of {a.tol:g} (at "
                  f"most {evaluations_needed(a.lo, a.hi, a.tol)} runs a search, where a grid of the same resolution "
                  f"takes {grid_evaluations(a.lo, a.hi, a.tol)}); {OTHERS_HELD}. The recommendation is "
                  f"{RECOMMENDED_HOW}. {a.runs} runs in all."),
        Table(("segment", "scenario scale [-]", "scenario TCP [mm/s]", "recommended scale [-]",
               "recommended TCP [mm/s]", "bounding case", "bounded by", "decided by"), speed_rows(a),
              caption="Peak TCP speed of the desired motion in each segment, at the scenario's and the recommended "
                      "scales; the bounding case's bound, of the round that decided its scale (search: the others "
                      "at the scenario's scales; refinement k: at their recommended scales)",
              formats={"scenario scale [-]": fixed(4), "recommended scale [-]": fixed(4),
                       "scenario TCP [mm/s]": fixed(0), "recommended TCP [mm/s]": fixed(0)}),
        *(_refined(r) for r in a.refinements),
        Table(("segment", "case", "status", "highest safe scale [-]", "TCP [mm/s]", "bounded by", "decided by",
               "first round's scale [-]"), case_rows(a),
              caption="Per segment and case the highest safe scale, its peak TCP speed and the bound that limits it, "
                      "from the round that decided it; the first round's scale (the search, the others at the "
                      "scenario's scales) only where a refinement replaced it",
              formats={"highest safe scale [-]": fixed(4), "TCP [mm/s]": fixed(0),
                       "first round's scale [-]": fixed(4)}),
        *move_tables(a),
        KeyValues((("cycle time at the scenario's speeds [s]", scenario_ct),
                   ("cycle time at the recommended speeds [s]", recommended_ct if recommended_ct is not None else
                    f"none: segments {list(a.not_safe)} have no safe speed (recommended.toml: NOT SAFE)"),
                   ("cycle time change, recommended - scenario [s] (negative: faster)",
                    recommended_ct - scenario_ct if recommended_ct is not None else "none")), caption="Cycle time"),
    ), page_break=True)
    forces = Section("The worst episodes", tuple(figures))
    assumptions = Section("Assumptions", (
        KeyValues(described, caption="Body parts"),
        *((Paragraph("Generated body parts: " + GENERATED_HOW + ". A part that reached a segment without contact "
                     "in it at the scenario's speeds is taken as untouched in it at every speed (the desired path "
                     "is the same at every speed; only the tracking error changes)."),) if gen else ()),
        Paragraph(f"Timestep {cfg.timestep * 1e3:g} ms for physics and control; validity rules of docs/design-notes.md "
                  "('Valid runs only'): an invalid run gives no verdict and bounds the search from above."),
        *(Paragraph(t) for t in CANNOT_SEE),
    ))
    notes = Section("Warnings and notes", (
        Table(("warning", "runs"), tuple(a.warnings), caption="Every warning a run of the assessment gave, once, with "
                                                              "the number of runs that gave it")
        if a.warnings else Paragraph("No run gave a warning."),
        *((Paragraph("Not exercised (not assessed, the scenario's speed kept): segments "
                     f"{', '.join(map(str, a.not_exercised))}: no run of any case touched a body part in them."),)
          if a.not_exercised else ()),
        *(Preformatted(t, caption=f"Note {k + 1}: a reason folded in the tables") for k, t in enumerate(a.notes)),
    ))
    reproduce = Section("Reproduce", (Preformatted(shlex.join(command), caption="The command that wrote this "
                                                                                "report"),))
    prov = Section("Provenance", (KeyValues(tuple((k, v if not isinstance(v, (list, dict)) else json.dumps(v))
                                                  for k, v in run_json.items()), caption="run.json"),))
    return Report(title=f"Collision assessment: {cfg.name}",
                  subtitle="vphri assess: the safe speed of every task segment, simulated (ISO/TS 15066 Annex A)",
                  scope=scope, sections=(verdicts, speeds, risk, forces, assumptions, notes, reproduce, prov))


def write_report(directory: Path, a: Assessment, command: list[str], run_json: dict) -> list[Path]:
    report = build_report(a, command, run_json)
    return [write_html(report, directory / "report.html"), write_markdown(report, directory / "report.md")]

"""The first page of the ``vphri assess`` report: the decision a safety engineer signs, in plain words.

Per segment the speed to set (its peak TCP speed [mm/s] and its scale, the fraction of the rated joint limits),
the case and body part that bound it and why; the segments not exercised (no run of any case touched a body
part in them: nothing was tested there, so no speed is recommended and recommended.toml keeps the scenario's);
the re-run of recommended.toml per case, where a body part still clamped at the run's end is named as trapped
(a finding, never "within the limits"); and every warning a run gave, once, with its count.

The assessment's per-segment status "not-exercised", ``Assessment.not_exercised`` and ``Assessment.warnings``
are read with getattr, so the report is the same with or without them. Long texts (a divergence's diagnosis runs
to a thousand characters) are folded out of the tables by ``Notes``: the cell keeps the text's head and the
note's number, the appendix holds each text once.
"""

from __future__ import annotations

import re

from ...report.document import Paragraph, Preformatted, Section, Table, fixed
from .assessment import Assessment, FinalRun
from .program import is_program, move_spans

#: A text longer than this [characters] is folded out of a table cell into the appendix (a cell of the report's
#: widest table is about 25 characters wide at A4: 140 is six lines, the longest a row may take).
FOLD_AT = 140
#: A warning is folded only past this [characters]: its table is two columns wide, a warning of the engine (the
#: timestep's check: about 170 characters) reads whole in three lines.
WARNING_AT = 400
#: The status a segment no run touched a body part in has (the assessment's, when it gives one).
NOT_EXERCISED = "not-exercised"


class Notes:
    """The texts folded out of the report's tables, numbered in the order they are first folded."""

    def __init__(self) -> None:
        self.texts: dict[str, int] = {}

    def fold(self, text: str | None, at: int = FOLD_AT) -> str | None:
        """`text` if short enough for a cell (`at` characters), else its head and "(note k)", the full text kept as
        note k."""
        if text is None or len(text) <= at:
            return text
        k = self.texts.setdefault(text, len(self.texts) + 1)
        return f"{head(text)} ... (note {k})"

    def section(self) -> Section:
        blocks = tuple(Preformatted(t, caption=f"Note {k}") for t, k in self.texts.items())
        return Section("Appendix: the folded texts", blocks or (Paragraph("No text was folded."),))


def head(text: str, limit: int = FOLD_AT - 20) -> str:
    """The beginning of a long text: up to its first sentence's or clause's end (". ", "; ", " (") past 30
    characters, at most `limit` characters (cut at a word)."""
    cut = min((m.start() for m in re.finditer(r"\. |; | \(", text) if m.start() >= 30), default=len(text))
    out = text[:min(cut, limit)]
    if len(out) < min(cut, len(text)):
        out = out.rsplit(" ", 1)[0]
    return out.rstrip(" ,:;")


def not_exercised(a: Assessment) -> tuple[int, ...]:
    """The segments no run of any case touched a body part in (the assessment's, where it says)."""
    said = getattr(a, "not_exercised", None)
    if said is not None:
        return tuple(said)
    return tuple(s.index for s in a.segments if getattr(s, "status", None) == NOT_EXERCISED)


def warnings(a: Assessment) -> tuple[tuple[str, int], ...]:
    """Every warning a run of the assessment gave, once, with the number of runs that gave it."""
    return tuple((str(m), int(n)) for m, n in getattr(a, "warnings", ()) or ())


def moves(cfg) -> list[str]:
    """Each segment's move in words: "home → w0", "w0 → w1", ..., "w5 → home" (waypoints numbered from 0); a
    program's "line 8, movel to place"."""
    spans = move_spans(cfg)
    if spans is not None:  # a program: each move named by its line
        return [name for name, _, _ in spans]
    task = cfg.task
    stops = ["home"] + [f"w{k}" for k in range(len(task.waypoints))] + (["home"] if task.return_home else [])
    return [f"{a}\u00a0→\u00a0{b}" for a, b in zip(stops, stops[1:], strict=False)]


def _part_of(a: Assessment, detail: dict) -> str | None:
    """The body part a bound's run names: the generated part (the run key's last field), or the scenario's own
    part with its region and mount."""
    if not detail or detail.get("body_part") is None:
        return None
    if a.parts is not None and detail.get("run"):
        return str(detail["run"]).rsplit(":", 1)[-1]
    return f"{detail['body_part']} ({detail.get('body_region')}, {detail.get('mount')})"


def bounding(a: Assessment, seg):
    """(case, its CaseSegment) bounding a segment's recommendation: the lowest decided scale over the cases that
    reach it (and exercise it); None if none does."""
    out = [cs for cs in seg.cases if cs.decided.search.status not in ("not-reached", NOT_EXERCISED)]
    if not out:
        return None
    return min(out, key=lambda cs: cs.decided.search.result.safe_scale or 0.0)


def top_of_bracket(seg, top: str = "the rated joint limits") -> str:
    """A segment safe to the top of the bracket, with the cases that say so: "in every case" only where every case
    exercised it; otherwise the cases that did, and what the others were (not exercised, not reached)."""
    said = {cs.case: cs.decided.search.status for cs in seg.cases}
    others = {c: st for c, st in said.items() if st in ("not-reached", NOT_EXERCISED)}
    if not others:
        return f"safe to the top of the bracket, {top}, in every case"
    tested = [c for c in said if c not in others]
    return (f"safe to the top of the bracket, {top}, in {', '.join(tested)} (the cases that touched "
            "a body part in it); " + "; ".join(f"{st.replace('-', ' ')} in {c}" for c, st in others.items()))


def decision_rows(a: Assessment, notes: Notes) -> tuple[tuple, ...]:
    """Per segment: number, move, what to set (status), peak TCP [mm/s], scale [-], bounding case, body part and
    why (the bound's reason, folded)."""
    rows = []
    idle = set(not_exercised(a))
    top = "the program's own v and a" if is_program(a.config) else "the rated joint limits"
    for seg, move in zip(a.segments, moves(a.config), strict=False):
        cs = bounding(a, seg)
        if seg.index in idle:
            rows.append((seg.index, move, "not exercised", None, None, None, None,
                         f"untested: the scenario's {seg.scenario_tcp_speed_mm_s:.0f} mm/s only with a body part "
                         "assessed there"))
            continue
        if cs is None:
            rows.append((seg.index, move, "not reached", None, None, None, None,
                         "the task stops before it in every case: unassessed"))
            continue
        b = cs.decided.search.result.bound
        detail = {} if b is None else (b.outcome.detail or {})
        status = "NOT SAFE" if seg.recommended_scale is None else "set"
        why = top_of_bracket(seg, top) if b is None else notes.fold(b.outcome.reason)
        rows.append((seg.index, move, status, seg.recommended_tcp_speed_mm_s, seg.recommended_scale,
                     None if b is None else cs.case, _part_of(a, detail) or ("none: an invalid run" if b else None),
                     why))
    return tuple(rows)


DECISION_HEADER = ("segment", "move", "decision", "speed to set [mm/s]", "scale [-]", "case", "body part",
                   "bounded by")


def trapped(final: FinalRun) -> list[str]:
    """The body parts of a case's re-run still in contact at its end (valid runs), each in words: clamped (a
    clamped part) or in contact (a free one), since when, and at what force where it is known (the force at the
    end where the worst episode's series is that part's, else the quasi-static peak of its last episode)."""
    out = []
    for run in final.runs.values():
        for p in run.parts if run.valid else ():  # an invalid run is no verdict
            if getattr(p, "released", None) is not False:
                continue
            last = p.episodes[-1].summary if p.episodes else {}
            who = p.name if len(final.runs) == 1 else run.key.rsplit(":", 1)[-1]
            w, s = final.worst, final.series
            if s is not None and w is not None and w.body_part == who and len(s.force_N):
                at = f" at {float(s.force_N[-1]):.1f} N"
            elif last.get("kind") == "quasi-static" and last.get("peak_force_N"):
                at = f", quasi-static peak {last['peak_force_N']:.1f} N"
            else:
                at = ""
            held = "still clamped" if p.mount == "clamped" else "still in contact"
            since = f", from {last['start_s']:.2f} s to the end ({last['end_s']:.2f} s)" if last else ""
            out.append(f"{who} ({p.body_region}, {p.mount}): {held} at the end{at}{since}")
    return out


def rerun_rows(a: Assessment, notes: Notes) -> tuple[tuple, ...]:
    """Per case the re-run of recommended.toml: its verdict in words, a trapped part first (never "within the
    limits" while a part is held), and the segments it did not run."""
    rows = []
    for case, f in a.finals.items():
        held = trapped(f)
        verdict = f.verdict.verdict
        if held:
            shown = (f"{len(held)} of {len(f.runs)} body parts still clamped or in contact at the end (first: "
                     f"{held[0]})" if len(f.runs) > 1 else "; ".join(held))  # generated parts: one run each
            rest = "" if f.verdict.safe else f"; {notes.fold(verdict)}"
            text = f"TRAPPED: {shown}{rest}"
            finding = f"trapped ({len(held)})"
        else:
            text = notes.fold(verdict)
            finding = ("safe where exercised" if not_exercised(a) else "safe") if f.verdict.safe else "NOT SAFE"
        rows.append((case, finding, text, ", ".join(map(str, f.verdict.segments_not_run)) or None))
    return tuple(rows)


def decision_section(a: Assessment, notes: Notes) -> Section:
    """The report's first section (module docstring)."""
    rows = decision_rows(a, notes)
    reruns = rerun_rows(a, notes)
    idle = not_exercised(a)
    unsafe = [r[0] for r in rows if r[2] == "NOT SAFE"]
    held = [r[0] for r in reruns if r[1].startswith("trapped")]
    said = []
    if unsafe:
        said.append(f"NOT SAFE: segments {', '.join(map(str, unsafe))} have no safe speed in the searched bracket; "
                    "recommended.toml keeps the scenario's speed there and must not be used as it is.")
    if idle:
        said.append(f"Not exercised: segments {', '.join(map(str, idle))}: no run of any case touched a body part in "
                    "them: not tested, no recommended speed.")
    if held:
        said.append(f"Trapped: in case {', '.join(held)} a body part is still clamped at the end of the re-run "
                    "(Table 2): a finding, not within the limits.")
    if not (unsafe or idle or held):
        said.append("Every segment has a recommended speed and the re-run of recommended.toml is safe in every "
                    "case." if a.safe else "The re-run of recommended.toml is not safe in every case (Table 2).")
    blocks = [
        Paragraph("Set each segment's speed to Table 1's (recommended.toml holds them). " + " ".join(said)),
        Table(DECISION_HEADER, rows, caption="The decision per segment. set: the highest speed at which every valid "
                                             "run of every body part and case stayed within its ISO/TS 15066 limits, "
                                             "the lowest over the cases, as the peak TCP speed of the desired motion "
                                             "and its scale (the fraction of the rated joint limits), with the case "
                                             "and body part that bound it; NOT SAFE: no safe speed in the bracket; "
                                             "not exercised: no run touched a body part in it; not reached: the task "
                                             "stops before it",
              formats={"speed to set [mm/s]": fixed(0), "scale [-]": fixed(3)}),
        Table(("case", "finding", "the re-run of recommended.toml", "segments not run"), reruns,
              caption="recommended.toml run once more in every case"),
    ]
    found = warnings(a)
    if found:
        blocks.append(Table(("warning", "runs"), tuple((notes.fold(m, WARNING_AT), n) for m, n in found),
                            caption="Every warning a run of the assessment gave, once, with the number of runs "
                                    "that gave it"))
    return Section("Decision", tuple(blocks))

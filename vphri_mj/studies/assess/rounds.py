"""Which round of ``vphri assess`` decides each segment's highest safe scale in each case, and the per-segment
entries of assessment.json and segment_speeds.csv built from it (issue 23).

A segment's highest safe scale in a case is first searched with the other segments at the scenario's own
scales (round "search", assess.search_segment). Where the recommendation's re-run is not safe, the segments it
made contact in are searched again with the others at their recommended scales (round "refinement k",
assess.refine). A refinement that finds a lower scale (or no safe one) than the value so far replaces it: the
value, its TCP speed, the bound that limits it and the search's summary are then that refinement's, and
``decided_by`` names it. A refinement that finds the same or a higher scale changes nothing (the earlier
round's bound still limits the value), and one whose runs never reach the segment has no say (as in the
first round, assess.not_reached). The recommendation is the lowest decided value over the cases
(assess.recommend of the deciding searches). The first round's own value is kept in the outputs only
labelled as such (``rounds``, ``first_round_highest_safe_scale``).
"""

from __future__ import annotations

import csv
import io
import math

from .assess import Search, at_scales, not_reached, tcp_peaks_mm_s
from .search import Status

#: The label of the first round; a refinement's is REFINEMENT.format(k) (k = 1, 2, ...).
SEARCH, REFINEMENT = "search", "refinement {}"

CSV_COLUMNS = ("segment", "case", "status", "highest_safe_scale", "tcp_speed_mm_s", "scenario_scale",
               "scenario_tcp_speed_mm_s", "recommended_scale", "bounded_by", "runs", "decided_by",
               "first_round_highest_safe_scale")


def _key(s: Search) -> float:
    """The order in which a round's answer lowers a value: no safe scale lowest, not reached no say."""
    if not_reached(s):
        return math.inf
    return -math.inf if s.result.status is Status.NONE_SAFE else float(s.result.safe_scale)


def decide(first: list[Search], refined) -> list[tuple[str, Search]]:
    """Per search of the first round (in its order): (the label of the round that decides its value, that
    round's search). `refined`: (round k, the other segments' scales, Search) of every refinement, in order."""
    out = []
    for s in first:
        label, best = SEARCH, s
        for k, _, r in refined:
            if r.case == s.case and r.segment == s.segment and _key(r) < _key(best):
                label, best = REFINEMENT.format(k), r
        out.append((label, best))
    return out


def bound(search: Search) -> dict | None:
    """The run that bounds a search's answer from above (None: the whole bracket is safe), JSON-ready."""
    b = search.result.bound
    if b is None:
        return None
    d = b.outcome.detail or {}
    ep = d.get("episode")
    return {"scale": b.scale, "verdict": b.outcome.verdict.value, "reason": b.outcome.reason, "run": d.get("run"),
            "body_part": d.get("body_part"), "body_region": d.get("body_region"), "mount": d.get("mount"),
            "episode": None if ep is None else ep["index"], "episode_start_s": None if ep is None else ep["start_s"],
            "limit": None if ep is None else ep["governing_limit"], "ratio": b.outcome.ratio}


def _round(cfg, base, label: str, others, s: Search, tcp: dict) -> dict:
    safe = s.result.safe_scale
    key = (s.case, s.segment, safe)  # a segment's desired motion depends on its own scale alone (rest to rest)
    if safe is not None and key not in tcp:
        tcp[key] = tcp_peaks_mm_s(at_scales(cfg, s.case, tuple(
            safe if j == s.segment else b for j, b in enumerate(base))))[s.segment]
    return {"round": label, "others_at": [float(x) for x in others],
            "status": "not-reached" if not_reached(s) else s.result.status.value, "highest_safe_scale": safe,
            "tcp_speed_mm_s": None if safe is None else tcp[key], "bounded_by": bound(s),
            "runs": len(s.result.evaluations), "invalid_runs": len(s.result.invalid), "monotone": s.result.monotone,
            "summary": s.note or s.result.summary(), "parts_reached": s.parts_reached,
            "parts_searched": s.parts_searched,
            "evaluations": [{"scale": e.scale, "verdict": e.outcome.verdict.value, "reason": e.outcome.reason,
                             "ratio": e.outcome.ratio, "run": (e.outcome.detail or {}).get("run"),
                             "run_valid": (e.outcome.detail or {}).get("valid"), "round": label}
                            for e in s.result.evaluations]}


def case_entry(cfg, base, first: Search, refined, tcp: dict) -> dict:
    """assessment.json's entry of one segment in one case: the decided value (``decide``) with its TCP speed,
    bound, summary and ``decided_by``; ``rounds``, every round's own answer, labelled; ``evaluations``, every
    round's runs (each with its round); ``runs`` and ``invalid_runs`` (no verdict on the segment), the distinct
    runs of all rounds.
    `tcp`: a cache of peak TCP speeds by (case, segment, scale), shared among the entries."""
    label, _ = decide([first], refined)[0]
    rounds = [_round(cfg, base, SEARCH, base, first, tcp)]
    rounds += [_round(cfg, base, REFINEMENT.format(k), others, r, tcp) for k, others, r in refined
               if r.case == first.case and r.segment == first.segment]
    decided = next(r for r in rounds if r["round"] == label)
    evaluations = [e for r in rounds for e in r.pop("evaluations")]
    verdicts = {e["run"]: e["verdict"] for e in evaluations}
    keep = ("status", "highest_safe_scale", "tcp_speed_mm_s", "bounded_by", "monotone", "summary", "parts_reached",
            "parts_searched")
    return {**{k: decided[k] for k in keep}, "decided_by": label,
            "runs": len(verdicts), "invalid_runs": sum(v == "invalid" for v in verdicts.values()),
            "evaluations": evaluations, "rounds": rounds}


def _cell(v) -> str:
    return "" if v is None else repr(float(v))


def csv_text(doc: dict) -> str:
    """segment_speeds.csv: one row per segment and case, the decided values (CSV_COLUMNS; README.md)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for seg in doc["segments"]:
        for case, c in seg["cases"].items():
            b = c["bounded_by"]
            w.writerow([seg["segment"], case, c["status"], _cell(c["highest_safe_scale"]), _cell(c["tcp_speed_mm_s"]),
                        _cell(seg["scenario_scale"]), _cell(seg["scenario_tcp_speed_mm_s"]),
                        _cell(seg["recommended_scale"]), "" if b is None else b["reason"], c["runs"],
                        c["decided_by"], _cell(c["rounds"][0]["highest_safe_scale"])])
    return buf.getvalue()

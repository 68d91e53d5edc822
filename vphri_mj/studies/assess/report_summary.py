"""The short tables of the ``vphri assess`` report's body, whose length does not grow with the number of body
parts, and the per-part CSV the detail went to.

- ``summary_rows``: with generated body parts, one row per body region and mount (Annex A has 12 regions and two
  mounts: at most 24 rows, however many positions along the task), with both limits of force and pressure and,
  per case, the worst finding over the region's parts at the recommended speeds: OVER or within, the ratio to
  the governing limit, which criterion and where; how many of its runs left a part trapped (still clamped or in
  contact at the end: a finding, never "within") and how many were invalid (no verdict); "not touched (untested)"
  where no run touched one. Each criterion's worst value per mount and case is the appendix's table
  (report.region_rows); each part's, ``parts.csv`` (``part_rows``).
- ``speed_rows``: one row per segment, one column per case: the highest safe scale and its TCP speed, the round
  that decided it where a refinement did, or why there is none (not exercised, not reached, no safe scale: OVER or
  invalid at the bottom of the bracket). The bound of each, in full, is the appendix's table (report.case_rows).
"""

from __future__ import annotations

from ...core.numbers import beside
from ...human.iso import REGIONS
from ...human.pressure import FORBIDDEN
from .assessment import Assessment, WorstEpisode
from .report_assessed import limits_of
from .report_decision import NOT_EXERCISED
from .search import Verdict

#: The governing criteria, as a table cell says them.
SHORT = {FORBIDDEN: "no contact permitted", "force transient": "F trans.", "force quasi-static": "F q.-s.",
         "pressure transient": "p trans.", "pressure quasi-static": "p q.-s."}


def held(final) -> set[str]:
    """The generated body parts still clamped or in contact at the end of a case's re-run (valid runs only: an
    invalid run is no verdict), by the assessment's name."""
    return {key for key, run in final.runs.items() if run.valid
            for p in run.parts if getattr(p, "released", None) is False}


def finding(ws: list[WorstEpisode], trapped: set[str]) -> str:
    """The worst finding over the parts `ws` of one region and mount in one case (module docstring)."""
    valid = [w for w in ws if w.valid]
    hit = [w for w in valid if w.episode]
    if hit:
        w = max(hit, key=lambda x: x.episode["ratio"])
        ratio = w.episode["ratio"]
        crit = SHORT.get(w.episode.get("governing_limit"), w.episode.get("governing_limit") or "?")
        said = (f"{'OVER' if ratio > 1.0 else 'within'} {beside(ratio, 1.0, most=6)}\u00a0x {crit} "
                f"at {w.position.split()[0]}")
    elif valid:
        said = "not touched (untested)"
    else:
        said = "no valid run"
    k = sum(w.valid and w.body_part in trapped for w in ws)  # an invalid run is no verdict, trapped or not
    bad = len(ws) - len(valid)
    return "; ".join(([f"TRAPPED {k}/{len(ws)}"] if k else []) + [said] + ([f"{bad}/{len(ws)} invalid"] if bad else []))


def summary_rows(a: Assessment) -> tuple[tuple, ...]:
    """Per region and mount of the generated parts (in the parts' order: Annex A's): "region, mount", the transient and
    quasi-static force limits [N] and pressure limits [N/cm²], and per case its worst finding (``finding``)."""
    groups: dict[tuple[str, str], dict[str, list[WorstEpisode]]] = {}
    trapped = {case: held(f) for case, f in a.finals.items()}
    for case, final in a.finals.items():
        for w in final.worst_episodes:
            groups.setdefault((w.body_region, w.mount), {}).setdefault(case, []).append(w)
    order = {r: k for k, r in enumerate(dict.fromkeys([p.body_region for p in a.parts or ()] + list(REGIONS)))}
    rows = []
    for (region, mount), by_case in sorted(groups.items(), key=lambda kv: (order.get(kv[0][0], 99), kv[0][1])):
        ft, fq, pt, pq = limits_of(region, mount)
        rows.append((f"{region}, {mount}", f"F {ft:g}\u00a0/\u00a0{fq:g}; p {pt:g}\u00a0/\u00a0{pq:g}",
                     *(finding(by_case.get(c, []), trapped[c]) for c in a.finals)))
    return tuple(rows)


def summary_header(a: Assessment) -> tuple[str, ...]:
    return ("region, mount", "limits trans. / q.-s.: F [N]; p [N/cm²]", *(f"case {c}" for c in a.finals))


def _cell(cs) -> str:
    """One case's answer in one segment, in a few words."""
    d = cs.decided.search
    status = d.status
    if status == NOT_EXERCISED:
        return "not exercised"
    if status == "not-reached":
        return "not reached"
    b = d.result.bound
    if d.result.safe_scale is None:
        what = "OVER" if b is not None and b.outcome.verdict is Verdict.UNSAFE else "invalid"
        return f"no safe scale ({what} at {b.scale:g})" if b is not None else "no safe scale"
    tcp = cs.rounds[[r.label for r in cs.rounds].index(cs.decided_by)].tcp_speed_mm_s
    said = f"{d.result.safe_scale:.3f}" + (f" ({tcp:.0f} mm/s)" if tcp is not None else "")
    if b is None:
        said += ", whole bracket"
    return said + (f", {cs.decided_by}" if cs.decided_by != cs.rounds[0].label else "")


def speed_rows(a: Assessment) -> tuple[tuple, ...]:
    """Per segment: its number and, per case, its answer (``_cell``)."""
    return tuple((seg.index, *(_cell(cs) for cs in seg.cases)) for seg in a.segments)


def speed_header(a: Assessment) -> tuple[str, ...]:
    cases = [cs.case for cs in a.segments[0].cases] if a.segments else list(a.cases)
    return ("segment", *(f"case {c}: scale [-] (TCP)" for c in cases))


#: parts.csv's columns: one row per generated body part and case, at the recommended speeds.
PART_COLUMNS = ("body_part", "body_region", "mount", "position", "case", "valid", "invalid_reasons",
                "within_limits", "trapped", "governing_limit", "ratio", "episode_start_s",
                "transient_peak_N", "transient_limit_N", "peak_force_N", "quasi_static_limit_N",
                "transient_peak_pressure_N_per_cm2", "transient_pressure_limit_N_per_cm2",
                "peak_pressure_N_per_cm2", "quasi_static_pressure_limit_N_per_cm2")


def part_rows(a: Assessment) -> list[dict]:
    """parts.csv (PART_COLUMNS): each generated body part's run in each case at the recommended speeds, its worst
    episode's peaks beside the region's limits (empty without contact or for an invalid run)."""
    out = []
    for case, final in a.finals.items():
        trapped = held(final)
        for w in final.worst_episodes:
            ft, fq, pt, pq = limits_of(w.body_region, w.mount)
            ep = w.episode or {}
            out.append({"body_part": w.body_part, "body_region": w.body_region, "mount": w.mount,
                        "position": w.position, "case": case, "valid": w.valid, "invalid_reasons": w.reason,
                        "within_limits": w.within_limits, "trapped": w.body_part in trapped,
                        "governing_limit": ep.get("governing_limit"), "ratio": ep.get("ratio"),
                        "episode_start_s": ep.get("start_s"), "transient_peak_N": ep.get("transient_peak_N"),
                        "transient_limit_N": ft, "peak_force_N": ep.get("peak_force_N"), "quasi_static_limit_N": fq,
                        "transient_peak_pressure_N_per_cm2": ep.get("transient_peak_pressure_N_per_cm2"),
                        "transient_pressure_limit_N_per_cm2": pt,
                        "peak_pressure_N_per_cm2": ep.get("peak_pressure_N_per_cm2"),
                        "quasi_static_pressure_limit_N_per_cm2": pq})
    return out

"""What ``vphri assess`` found, as frozen typed values: every segment's search in every case and the rounds
that decided it (``Search``, ``Round``, ``CaseSegment``, ``Segment``), the refinements (``Refinement``), and the
re-run of the recommendation in every case with its verdict and worst episodes (``FinalRun``), all in one
``Assessment`` that assess.assess returns and the writers (write.py, report.py) only write.

The verdicts on runs are here, on their records (run.RunRecord) in one place: ``final_verdict`` (the
recommendation's re-run in one case: safe by construction, or why not) and ``worst_episodes`` (per body part the
worst episode of its run), the same for the scenario's own body parts (one run, every part in it) and for the
generated ones (parts.py: one run each).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .parts import Part
from .records import NOT_REACHED, RunRecord, Window, folded
from .search import SearchResult, Status, Verdict

#: The re-run's verdict where it touched no body part at all: nothing over a limit, and nothing tested.
UNTOUCHED = "no body part touched in the re-run: nothing over a limit, and nothing tested (no verdict of safe)"

#: Segment.note of a segment no case reaches.
NOT_REACHED_NOTE = "not reached in any case (the task stops before it); the scenario's speed kept"

#: The status of a segment (and of a segment in one case) that no run touched a body part in: not tested, so no
#: highest safe scale and never "safe" (a segment is exercised if any case's runs touched a part in it).
NOT_EXERCISED = "not-exercised"

#: What the outputs say of the search (assessment.json's "search", the report).
SCALE = "fraction of the robot's rated joint speed and acceleration limits, per segment"
OTHERS_HELD = ("every other segment at the scenario's own scale; a body part judged only on the episodes that "
               "begin during the searched segment (segments are rest to rest)")
RECOMMENDED_HOW = ("the lowest over the cases of their highest safe scales (a case whose task never reaches the "
                   "segment, or whose runs touch no body part in it, has no say in it; a segment no case touched a "
                   "body part in is not exercised: not assessed, the scenario's speed kept)")
GENERATED_HOW = ("the scenario has no body parts: every region and mount at the risk map's positions along the task "
                 "(studies/assess/parts.py), one run each; a segment's search takes the parts touched in it at the "
                 "scenario's speeds (or with no verdict there), the worst first, sharing one bracket "
                 "(search.highest_safe_over)")


def positions(parts) -> list[str]:
    """The generated parts' positions' labels, along the task."""
    return sorted({p.position for p in parts}, key=lambda t: float(t.split()[0]))


@dataclasses.dataclass(frozen=True)
class Search:
    """One segment's search in one case."""

    case: str
    segment: int
    result: SearchResult
    #: Generated body parts (parts.py): False if no part's run reached the segment, None otherwise (from the runs).
    reached: bool | None = None
    #: Generated body parts: how many reached the segment, and how many of them were searched (touched in it).
    parts_reached: int | None = None
    parts_searched: int | None = None
    #: Said instead of the result's summary where no run was made (generated parts: none reached or touched).
    note: str = ""
    #: Generated body parts: how many of their runs at the other segments' scales touched a body part in it.
    parts_touched: int | None = None

    @property
    def not_reached(self) -> bool:
        """True if no run of the search got to its segment: the task stopped in an earlier one (a reaction's
        protective stop on a contact there that never released, e.g. case A's freeze on a clamped hand), at
        the lowest speed and the highest alike. The segment is then not run in that case at all: it has no
        verdict there, and its recommendation comes from the cases that run it (said in the outputs)."""
        if self.reached is not None:
            return not self.reached
        return bool(self.result.evaluations) and all(
            e.outcome.verdict is Verdict.INVALID and e.outcome.reason.startswith(NOT_REACHED)
            for e in self.result.evaluations)

    @property
    def exercised(self) -> bool:
        """Whether any run of the search touched a body part in its segment (an episode began in it, valid run or
        not; records.segment_outcome's ``touched``; an outcome without it: an unsafe verdict, which only a contact
        gives), or, with generated parts, any part's run at the other segments' scales did. A search that never
        touched anything tested nothing: its "safe" is no verdict (NOT_EXERCISED)."""
        if self.parts_touched:
            return True
        for e in self.result.evaluations:
            d = e.outcome.detail
            if isinstance(d, dict) and "touched" in d:
                if d["touched"]:
                    return True
            elif e.outcome.verdict is Verdict.UNSAFE:
                return True
        return False

    @property
    def said(self) -> str:
        """The search in one sentence (its note where it made no run; what it did not test where it touched
        nothing)."""
        if self.status == NOT_EXERCISED:
            runs, bad = len(self.result.evaluations), len(self.result.invalid)
            if not runs:
                return (self.note or "no run") + ": no highest safe scale (not tested)"
            return (self.note + "; " if self.note else "") + (
                f"not exercised: no body part touched in the segment in the search's {runs} runs"
                + (f" ({bad} invalid: {folded(self.result.invalid[0].outcome.reason)[0]})" if bad else "")
                + ": no highest safe scale (not tested)")
        return self.note or self.result.summary()

    @property
    def status(self) -> str:
        """"not-reached", NOT_EXERCISED, or the search's own status (search.Status)."""
        if self.not_reached:
            return "not-reached"
        return NOT_EXERCISED if not self.exercised else self.result.status.value

    @property
    def safe_scale(self) -> float | None:
        """The highest safe scale, None where the segment is not reached or not exercised (nothing was tested)."""
        return self.result.safe_scale if self.status not in ("not-reached", NOT_EXERCISED) else None


@dataclasses.dataclass(frozen=True)
class Round:
    """One round's search of a segment in a case: its label ("search", "refinement k"), the other segments'
    scales it ran with, and the peak TCP speed of the desired motion at its highest safe scale [mm/s]."""

    label: str
    others_at: tuple[float, ...]
    search: Search
    tcp_speed_mm_s: float | None


@dataclasses.dataclass(frozen=True)
class CaseSegment:
    """A segment in a case: every round's answer (the first is the search's) and the round that decides it."""

    case: str
    segment: int
    rounds: tuple[Round, ...]
    decided_by: str

    @property
    def decided(self) -> Round:
        return next(r for r in self.rounds if r.label == self.decided_by)

    @property
    def verdicts(self) -> dict[str, str]:
        """The verdict of every distinct run of all rounds, by the run's key (the last evaluation of a run)."""
        return {(e.outcome.detail or {}).get("run"): e.outcome.verdict.value
                for r in self.rounds for e in r.search.result.evaluations}


@dataclasses.dataclass(frozen=True)
class Segment:
    """One segment of the task: the scenario's scale and the recommendation, each with its peak TCP speed
    [mm/s] (None without a recommendation), and the segment in each case."""

    index: int
    scenario_scale: float
    scenario_tcp_speed_mm_s: float
    recommended_scale: float | None
    recommended_tcp_speed_mm_s: float | None
    cases: tuple[CaseSegment, ...]

    @property
    def exercised_in(self) -> tuple[str, ...]:
        """The cases in which a run touched a body part in the segment (their deciding round's search)."""
        return tuple(cs.case for cs in self.cases if any(r.search.exercised for r in cs.rounds))

    @property
    def status(self) -> str:
        """NOT_EXERCISED where no run of any case touched a body part in it (or no case reached it); "none-safe"
        where an exercised case has no safe scale; "recommended" where it has a recommended scale."""
        if not self.exercised_in:
            return NOT_EXERCISED
        return "recommended" if self.recommended_scale is not None else "none-safe"

    @property
    def note(self) -> str:
        """Why a segment has no recommendation, in words (empty where it has one)."""
        if self.status == NOT_EXERCISED:
            reached = [cs.case for cs in self.cases if cs.decided.search.status != "not-reached"]
            return (NOT_REACHED_NOTE if not reached else
                    "not exercised: no run of any case touched a body part in it; the scenario's speed kept")
        return ("no safe speed in the bracket (NOT SAFE); the scenario's speed kept" if self.status == "none-safe"
                else "")


@dataclasses.dataclass(frozen=True)
class Refinement:
    """One segment searched again (assess.refine): its round, case, the others' scales, its search, and the
    recommendation before (``was``) and after (``now``)."""

    round: int
    case: str
    segment: int
    others_at: tuple[float, ...]
    search: Search
    was: float | None
    now: float | None


@dataclasses.dataclass(frozen=True)
class FinalVerdict:
    """The recommendation's re-run in one case: safe by construction, or why not (``verdict``, a sentence).
    With generated body parts (one run each) also how many runs are invalid and how many parts over a limit."""

    safe: bool
    valid: bool | None
    within_limits: bool | None
    verdict: str
    segments_not_run: tuple[int, ...]
    invalid_runs: int | None = None
    over_limit: int | None = None


@dataclasses.dataclass(frozen=True)
class WorstEpisode:
    """A body part's worst episode (the largest ratio to its limit) in its run at the recommendation: None
    without contact, and for an invalid run (its episodes are no verdict). ``run_part`` is the part's name in
    its run (a generated part is the run's [wall]); ``position`` its place (the name of a scenario's own part)."""

    body_part: str
    run_part: str | None
    body_region: str | None
    mount: str | None
    position: str
    along: float | None
    valid: bool
    reason: str
    within_limits: bool | None
    episode: dict | None


@dataclasses.dataclass(frozen=True)
class Series:
    """The worst episode's run's time series of the report's figure: time [s], the part's contact force [N]
    and peak pressure [N/cm^2]."""

    t: Any
    force_N: Any
    pressure_N_per_cm2: Any


@dataclasses.dataclass(frozen=True)
class FinalRun:
    """The recommendation re-run in one case: the runs (by body part name with generated parts, else the one
    run by the case), their verdict, every part's worst episode, and the worst of them with its series
    (None without contact)."""

    case: str
    runs: dict[str, RunRecord]
    verdict: FinalVerdict
    worst_episodes: tuple[WorstEpisode, ...]
    worst: WorstEpisode | None
    series: Series | None = None


@dataclasses.dataclass(frozen=True)
class Assessment:
    """The whole assessment (module docstring). ``config`` the resolved scenario, ``recommended_config`` it at
    the recommended scales (the scenario's where a segment has none); ``parts`` the generated body parts (None:
    the scenario's own); ``runs`` the distinct runs of the executor, ``runs_in_process`` the final runs made in
    this process; ``run_counts`` per case and generated part its valid and invalid runs (None: own parts)."""

    config: Any
    cases: tuple[str, ...]
    lo: float
    hi: float
    tol: float
    base: tuple[float, ...]
    parts: tuple[Part, ...] | None
    screening_runs: int
    segments: tuple[Segment, ...]
    refinements: tuple[Refinement, ...]
    finals: dict[str, FinalRun]
    recommended_config: Any
    cycle_time_s: tuple[float, float | None]  # [s]: the recommended None where a segment has no safe speed
    runs: int
    runs_in_process: int
    run_counts: tuple[dict, ...] | None
    wall_time_s: float
    #: Every warning any run of the assessment logged, once, with the number of distinct runs that gave it.
    warnings: tuple[tuple[str, int], ...] = ()
    #: A program's (program.py): recommended.script's text, and its re-run in every case as written (None: waypoints).
    script: str | None = None
    script_runs: dict[str, FinalRun] | None = None
    #: recommended.toml of a program: the scenario running recommended.script (task.program beside it).
    script_config: Any = None

    @property
    def not_exercised(self) -> tuple[int, ...]:
        """The segments no run of any case touched a body part in (Segment.status NOT_EXERCISED): not assessed."""
        return tuple(s.index for s in self.segments if s.status == NOT_EXERCISED)

    @property
    def not_safe(self) -> tuple[int, ...]:
        """The segments with no safe speed in the bracket (recommended.toml calls them NOT SAFE)."""
        return tuple(s.index for s in self.segments if s.status == "none-safe")

    @property
    def notes(self) -> tuple[str, ...]:
        """The full text of every reason the outputs fold (records.folded), once each, in order: the appendix."""
        texts = [t for seg in self.segments for cs in seg.cases for r in cs.rounds
                 for t in (r.search.said, *(e.outcome.reason for e in r.search.result.evaluations))]
        texts += [r.search.said for r in self.refinements]
        texts += [w.reason for f in self.finals.values() for w in f.worst_episodes]
        return tuple(dict.fromkeys(full for full in (folded(t)[1] for t in texts) if full))

    @property
    def safe(self) -> bool:
        """The recommendation's re-run safe in every case (a program's: recommended.script's too)."""
        return all(f.verdict.safe for f in (*self.finals.values(), *(self.script_runs or {}).values()))


def final_verdict(runs: dict[str, RunRecord], win: list[Window], generated: bool) -> FinalVerdict:
    """The verdict of the recommendation's re-run in one case from its `runs` (module docstring): safe if every
    run is valid and within its limits. The scenario's own body parts: the one run, and where a reaction's stop
    that never released kept the task from its later segments, which; generated ones: how many of the runs are
    invalid, over a limit, and stopped before the last segment."""
    bad = [n for n, r in runs.items() if not r.valid]
    over = [n for n, r in runs.items() if r.valid and not r.safe]
    safe = not bad and not over
    n = len(runs)
    if not generated:
        (r,) = runs.values()
        unrun = tuple(i for i, (a, _, _) in enumerate(win) if r.t_interp_end_s < a)
        why = (f"safe by construction{' for the segments it ran' if unrun else ''}: a valid run, every body part "
               "within its limits" if safe else
               "not safe: " + (f"invalid run ({'; '.join(r.reasons)})" if not r.valid else str(r.verdict)))
        if safe and not any(p.episodes for p in r.parts):
            why = UNTOUCHED
        if unrun:
            why += (f"; in this re-run the task stopped at {r.t_interp_end_s:.3f} s of its time (a "
                    f"reaction's stop that did not release), so segments {', '.join(map(str, unrun))} are not run in "
                    "this case")
        return FinalVerdict(safe, r.valid, r.within_limits, why, unrun)
    if safe and not any(p.episodes for r in runs.values() for p in r.parts):
        why = UNTOUCHED
    elif safe:
        why = f"safe by construction: each of the {n} body parts a valid run within its limits"
    else:
        why = "not safe: " + "; ".join(
            ([f"{len(bad)} of {n} runs invalid (first: {bad[0]}, {_first_reason(runs[bad[0]])})"] if bad else [])
            + ([f"{len(over)} of {n} body parts over a limit (first: {over[0]})"] if over else []))
    stopped = [k for k, r in runs.items() if r.t_interp_end_s is not None and r.t_interp_end_s < win[-1][0]]
    if stopped:
        why += (f"; in {len(stopped)} of the {n} runs the task stopped before its last segment (a reaction's stop "
                "that did not release)")
    return FinalVerdict(safe, not bad, not over, why, (), len(bad), len(over))


def _first_reason(r: RunRecord) -> str:
    return r.reasons[0] if r.reasons else ""


def worst_episodes(runs: dict[str, RunRecord], parts: tuple[Part, ...] | None) -> tuple[WorstEpisode, ...]:
    """Per body part its worst episode in its run at the recommendation (WorstEpisode): of the one run's parts
    (`parts` None, the scenario's own), or of each generated part's own run."""
    if parts is None:
        (r,) = runs.values()
        subjects = [(p.name, p.body_region, p.mount, p.name, None, r, p) for p in r.parts]
    else:
        subjects = [(p.name, p.body_region, p.mount, p.position, p.along, runs[p.name],
                     runs[p.name].parts[0] if runs[p.name].parts else None) for p in parts]
    out = []
    for name, region, mount, position, along, r, rp in subjects:
        eps = rp.episodes if rp is not None and r.valid else ()
        ep = max(eps, key=lambda e: e.ratio or 0.0) if eps else None
        out.append(WorstEpisode(name, None if rp is None else rp.name, region, mount, position, along, r.valid,
                                "; ".join(r.reasons), None if rp is None or not r.valid else rp.within_limits,
                                None if ep is None else ep.summary))
    return tuple(out)


def worst_of(worst: tuple[WorstEpisode, ...]) -> WorstEpisode | None:
    """The worst of the parts' worst episodes of valid runs (the first of equals), None without contact."""
    hit = [w for w in worst if w.episode is not None and w.valid]
    return max(hit, key=lambda w: w.episode["ratio"]) if hit else None


def recommend(searches, n: int) -> list[float | None]:
    """Per segment: the lowest highest-safe scale over the cases that reach it and touched a body part in it
    (Search.exercised); None if one of them has no safe scale in the bracket, or none reaches or exercises it."""
    recommended = []
    for i in range(n):
        found = [s.result for s in searches if s.segment == i and s.status not in ("not-reached", NOT_EXERCISED)]
        recommended.append(None if not found or any(r.status is Status.NONE_SAFE for r in found)
                           else min(r.safe_scale for r in found))
    return recommended

"""One run of ``vphri assess`` and what it says about each segment of the task.

Every run the assessment makes, on a worker or in this process, the scenario's own body parts or a generated
one, becomes one frozen ``RunRecord`` (``record_of``): its validity and reasons, per body part its contact
episodes with the verdict keys of vphri_mj.human.episodes (``within``, ``ratio``: force and pressure alike) and
the interpolation time of the task at each episode's start and at the end of the run. ``evaluate((key, cfg))``
simulates a scenario on a worker (local process or Dask) and returns the record as JSON-ready data (``as_dict``;
``RunRecord.from_dict`` reads it back); it never raises: a failed run is an invalid record.

``segment_outcome(record, windows, i)`` turns a record into the search's Outcome for segment ``i``: only the
episodes that begin while the task is in that segment (its motion and the dwell after it, on the task's own
interpolation time, so a freeze does not move an episode into another segment) count. An invalid run is charged
where it broke, as a contact episode is: each validity reason's first break (analysis/validity.py
``invalid_reason_times_s``) is placed on the task's interpolation time, and the run gives no verdict (INVALID,
with the reasons charged there) on the segments its reasons broke in; a segment in which none of them broke is
judged on its own episodes, the break elsewhere said in the reason (segments are rest to rest: assess.py). A
reason whose time is unknown (a run that failed, the robot's rated speeds unknown: ``GLOBAL_RULES``) is charged to
every segment. A run that never reached segment ``i`` (the task frozen before it) gives no verdict on it: INVALID,
with the reason. A run whose task stopped within segment ``i`` (a reaction froze it on a contact there) is judged
on the episodes it made, and the reason says where it stopped. Every outcome's detail says whether the run
touched a body part in the segment (``touched``: an episode began in it, valid run or not): a segment no run
touched was not tested (assessment.Search.exercised).

``folded(reason)`` is a reason short enough for a table cell (a diverged run's message is ~1000 characters):
its rule and the exception's type, the full text kept for an appendix.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import threading
from typing import Any

import numpy as np

from ...core.errors import SimulationError
from ...robots.motion import segments
from ...run.simulate import simulate
from . import program
from .parts import Part
from .search import Outcome, Verdict

#: An episode's interpolation time is compared with a segment's window to this [s]: 1e-9 s, far below
#: one timestep (1 ms on every preset), so only the float rounding of the window's sums is absorbed.
TIME_EPS = 1e-9
#: How the reason of a run that never got to a segment begins (assess.not_reached reads it).
NOT_REACHED = "the task never reached segment"

#: Validity reasons that hold for the whole run, whatever their recorded time: a run that diverged (its record has
#: no time) and a robot without rated joint speeds (no motion of it can be vouched for: analysis/validity.py).
GLOBAL_RULES = ("diverged:", "not run:", "joint speed: the robot's rated joint speeds are unknown")
#: A reason longer than this [characters] is folded for a table cell (``folded``): two lines of a report's table.
FOLD_AT = 160

#: A segment's window on the task's interpolation time: (start, end of motion, end of the window) [s].
Window = tuple[float, float, float]


def governing_limit(ep: dict) -> str:
    """The criterion of an episode closest to its limit: the episode's own ``governing_limit`` where the
    summary gives one (force or pressure, transient or quasi-static), else the larger of its two force ratios."""
    if ep.get("governing_limit"):
        return str(ep["governing_limit"])
    transient = ep["transient_peak_N"] / ep["transient_limit_N"]
    return "force transient" if transient >= ep["peak_force_N"] / ep["limit_N"] else f"force {ep['kind']}"


@dataclasses.dataclass(frozen=True)
class EpisodeRecord:
    """One contact episode of a run: what the search reads of it, and the episode as the run's summary gives
    it (``summary``, its governing criterion set: what assessment.json and the report give of a worst episode)."""

    index: int
    start_s: float
    #: The task's interpolation time at the episode's start [s] (the segment it begins in).
    start_interp_s: float
    within: bool | None
    ratio: float | None
    governing_limit: str | None
    contact_permitted: bool
    reason: str | None
    summary: dict = dataclasses.field(compare=False, repr=False)

    @classmethod
    def of(cls, index: int, ep: dict, start_interp_s: float) -> EpisodeRecord:
        gl = governing_limit(ep) if ep.get("transient_limit_N") is not None else None
        return cls(index, ep["start_s"], float(start_interp_s), ep.get("within"), ep.get("ratio"), gl,
                   ep.get("contact_permitted", True), ep.get("reason"),
                   {**ep, "governing_limit": gl} if gl is not None else dict(ep))


@dataclasses.dataclass(frozen=True)
class PartRecord:
    """One body part of a run: its name, region, mount, verdict (None: no verdict) and contact episodes."""

    name: str
    body_region: str | None
    mount: str | None
    within_limits: bool | None
    episodes: tuple[EpisodeRecord, ...]
    #: False where the part is still in contact at the run's end (the summary's ``released``: a trapped part).
    released: bool | None = None


@dataclasses.dataclass(frozen=True)
class RunRecord:
    """What the assessment needs of one run (module docstring). ``t_interp_end_s`` is None for a run that
    failed (its time unknown); ``within_limits`` and ``verdict`` are the run's own (Result.summary)."""

    key: str
    valid: bool
    reasons: tuple[str, ...]
    parts: tuple[PartRecord, ...]
    t_interp_end_s: float | None
    within_limits: bool | None = None
    verdict: str | None = None
    #: Per reason, the task's interpolation time at which its rule first broke [s] (None: unknown).
    reason_times_interp_s: tuple[float | None, ...] = ()
    #: The warnings the run logged (vphri_mj's logger, WARNING and above), each once per run, in order.
    warnings: tuple[str, ...] = ()

    @property
    def safe(self) -> bool:
        """A valid run within all limits of every body part."""
        return self.valid and self.within_limits is True

    def reached(self, win: list[Window], i: int) -> bool:
        """Whether the task got to segment i (a failed run's time is unknown: it counts in every segment)."""
        return self.t_interp_end_s is None or self.t_interp_end_s >= win[i][0] + TIME_EPS

    def in_segment(self, win: list[Window], i: int) -> list[tuple[PartRecord, EpisodeRecord]]:
        """(part, episode) pairs that begin in segment i's window."""
        lo, _, hi = win[i]
        return [(p, ep) for p in self.parts for ep in p.episodes if lo - TIME_EPS <= ep.start_interp_s < hi - TIME_EPS]

    def contact_segments(self, win: list[Window]) -> list[int]:
        """The segments in which the run's contact episodes begin."""
        return [i for i in range(len(win)) if self.in_segment(win, i)]

    def charged(self, win: list[Window], i: int) -> tuple[str, ...]:
        """The validity reasons charged to segment i (module docstring): those that first broke in its window,
        and every reason whose time is unknown or that holds for the whole run (GLOBAL_RULES)."""
        times = self.reason_times_interp_s if len(self.reason_times_interp_s) == len(self.reasons) else ()
        if not times:
            return self.reasons
        return tuple(r for r, t in zip(self.reasons, times, strict=True)
                     if t is None or r.startswith(GLOBAL_RULES) or segment_of(win, t) == i)

    def broke_in(self, win: list[Window]) -> list[int]:
        """The segments an invalid run is charged to (every one where a reason's time is unknown)."""
        return [i for i in range(len(win)) if self.charged(win, i)] if not self.valid else []

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready data (what a worker sends back; ``from_dict`` reads it)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> RunRecord:
        parts = tuple(PartRecord(p["name"], p["body_region"], p["mount"], p["within_limits"],
                                 tuple(EpisodeRecord(**ep) for ep in p["episodes"]), p.get("released"))
                      for p in d["parts"])
        return cls(d["key"], d["valid"], tuple(d["reasons"]), parts, d["t_interp_end_s"], d.get("within_limits"),
                   d.get("verdict"), tuple(d.get("reason_times_interp_s") or ()), tuple(d.get("warnings") or ()))


def segment_of(win: list[Window], t_interp: float) -> int:
    """The segment whose window holds the task's interpolation time `t_interp` [s] (before the first: 0)."""
    return max([0] + [i for i, (lo, _, _) in enumerate(win) if t_interp >= lo - TIME_EPS])


def folded(reason: str) -> tuple[str, str | None]:
    """(a reason short enough for a table cell, the full text if it was folded, else None): a reason over FOLD_AT
    characters keeps, for a failed run, the text up to the exception's type ("invalid run: diverged:
    SimulationError"), else its first clause (up to "; ") cut at a word within FOLD_AT; its brackets closed, and
    it says that the full text is in the appendix."""
    if len(reason) <= FOLD_AT:
        return reason, None
    parts = reason.split(": ")
    failed = [k for k, part in enumerate(parts[:-1]) if part.endswith(("diverged", "not run"))]
    if failed:
        k = failed[0]
        short = ": ".join(parts[:k + 1] + [parts[k + 1].split(" ")[0]])
    else:
        short = reason.split("; ")[0]
    if len(short) > FOLD_AT:
        short = short[:FOLD_AT].rsplit(" ", 1)[0] + " ..."
    short += ")" * max(0, short.count("(") - short.count(")"))
    return short + " (the full text: the appendix)", reason


def count_warnings(records) -> tuple[tuple[str, int], ...]:
    """Every warning of the runs `records` (RunRecord.as_dict data, each distinct run once), once, with the number of
    runs that gave it, most frequent first, then in the order first seen."""
    counts: dict[str, int] = {}
    for rec in records:
        for w in rec.get("warnings") or ():
            counts[w] = counts.get(w, 0) + 1
    order = list(counts)
    return tuple(sorted(counts.items(), key=lambda kv: (-kv[1], order.index(kv[0]))))


class _Router(logging.Handler):
    """On vphri_mj's logger while any thread captures: a record of a capturing thread (a run) is collected, each
    message once; any other is passed on to the handlers the logger had (and to the root's, where it propagated)."""

    def emit(self, record: logging.LogRecord) -> None:
        messages = getattr(_CAPTURE.local, "messages", None)
        if messages is not None:
            if record.levelno >= logging.WARNING and record.getMessage() not in messages:
                messages.append(record.getMessage())
            return
        propagate, handlers = _CAPTURE.saved
        for h in handlers:
            if record.levelno >= h.level:
                h.handle(record)
        if propagate:
            logging.getLogger().handle(record)


class _Capture:
    """The state of captured_warnings: the threads capturing now (depth), what the logger had before."""

    def __init__(self) -> None:
        self.lock, self.local, self.depth, self.saved = threading.Lock(), threading.local(), 0, (True, [])
        self.router = _Router()


_CAPTURE = _Capture()


@contextlib.contextmanager
def captured_warnings():
    """Collect what vphri_mj's logger warns of (WARNING and above) in this thread while the block runs, each message
    once, in a list it yields; they are not printed meanwhile (the assessment gives each once, with its count).
    Thread-safe: the search threads and a Dask worker's threads each collect their own run's."""
    logger = logging.getLogger("vphri_mj")
    with _CAPTURE.lock:
        if _CAPTURE.depth == 0:
            _CAPTURE.saved = (logger.propagate, list(logger.handlers))
            for h in _CAPTURE.saved[1]:
                logger.removeHandler(h)
            logger.addHandler(_CAPTURE.router)
            logger.propagate = False
        _CAPTURE.depth += 1
    _CAPTURE.local.messages = messages = []
    try:
        yield messages
    finally:
        _CAPTURE.local.messages = None
        with _CAPTURE.lock:
            _CAPTURE.depth -= 1
            if _CAPTURE.depth == 0:
                logger.removeHandler(_CAPTURE.router)
                for h in _CAPTURE.saved[1]:
                    logger.addHandler(h)
                logger.propagate = _CAPTURE.saved[0]


def record_of(key: str, r, warned: tuple[str, ...] = ()) -> RunRecord:
    """The record of a simulated run (an analysis.result.Result); `warned` the warnings it logged."""
    s = r.summary()
    t, t_interp = np.asarray(r.t), np.asarray(r["t_interp"])

    def interp_at(when: float | None) -> float | None:
        if when is None:
            return None
        return float(t_interp[min(int(np.searchsorted(t, when - TIME_EPS)), len(t) - 1)])
    parts = []
    for p in s.get("body_parts") or ():
        eps = []
        for j, ep in enumerate(p.get("episodes") or ()):
            k = min(int(np.searchsorted(t, ep["start_s"] - TIME_EPS)), len(t) - 1)
            eps.append(EpisodeRecord.of(j, ep, t_interp[k]))
        parts.append(PartRecord(p["name"], p.get("body_region"), p.get("mount"), p.get("within_limits"), tuple(eps),
                                p.get("released")))
    reasons = tuple(s.get("invalid_reasons") or ())
    times = tuple(s.get("invalid_reason_times_s") or ())
    times = times if len(times) == len(reasons) else (None,) * len(reasons)
    return RunRecord(key, bool(s.get("valid")), reasons, tuple(parts), float(t_interp[-1]), s.get("within_limits"),
                     s.get("verdict"), tuple(interp_at(w) for w in times), tuple(warned))


def evaluate(item: tuple[str, Any]) -> dict[str, Any]:
    """Simulate one scenario: its RunRecord as data (``RunRecord.from_dict``). Never raises (but KeyboardInterrupt)."""
    key, cfg = item
    with captured_warnings() as warned:
        try:
            r = simulate(cfg)
        except Exception as exc:  # a failed run is a result: never a verdict
            what = "diverged" if isinstance(exc, SimulationError) else "not run"
            return RunRecord(key, False, (f"{what}: {type(exc).__name__}: {exc}",), (), None,
                             reason_times_interp_s=(None,), warnings=tuple(warned)).as_dict()
        return record_of(key, r, tuple(warned)).as_dict()


def windows(cfg) -> list[Window]:
    """Per segment of a resolved task scenario: (start, end of motion, end of its window) on the
    interpolation time [s]; the window holds the dwell after the motion (the last runs to infinity). A program's
    segments are its moves (program.py: a blended move's motion overlaps the next window)."""
    if program.is_program(cfg):
        return program.windows(program.program_outline(cfg))
    seg = segments(cfg)
    out = []
    for i, (start, dur) in enumerate(zip(seg.starts, seg.durations, strict=True)):
        nxt = float(seg.starts[i + 1]) if i + 1 < len(seg.starts) else float("inf")
        out.append((float(start), float(start + dur), nxt))
    return out


def judged(ep: EpisodeRecord) -> bool | None:
    """An episode's verdict: its own, or, where an invalid run's summary withheld it (analysis.summarize.withhold),
    what human/episodes.py gives from its ratios: within if contact is permitted and its worst ratio is at most 1."""
    if ep.within is not None or ep.ratio is None:
        return ep.within
    return ep.contact_permitted is not False and ep.ratio <= 1.0


def segment_outcome(record: RunRecord, win: list[Window], i: int, detail: dict) -> Outcome:
    """The search's Outcome of segment i from one run's record (module docstring); `detail` is carried, with
    ``touched`` (whether an episode of the run began in the segment) added."""
    detail = {**detail, "touched": bool(record.in_segment(win, i))}
    elsewhere = ""
    if not record.valid:
        here = record.charged(win, i)
        if here:
            return Outcome(Verdict.INVALID, "invalid run: " + "; ".join(here), detail=detail)
        where = sorted(set(record.broke_in(win)))
        elsewhere = (f"; the run is invalid from a break in segment{'s' if len(where) > 1 else ''} "
                     f"{', '.join(map(str, where))} (charged there)")
    end = record.t_interp_end_s
    if end is None or end < win[i][0] + TIME_EPS:
        run = f"in the search's run {detail['run']}" if detail.get("run") else "in this run"
        return Outcome(Verdict.INVALID, f"{NOT_REACHED} {i} ({run}, the task's time stopped at {end:.3f} s; "
                                        f"the segment starts at {win[i][0]:.3f} s)", detail=detail)
    # Stopped within segment i (a reaction froze the task on a contact of this segment): judged on the
    # episodes it made, the stop said in the reason.
    stopped = (f"; the task stopped in the segment at {end:.3f} s of {win[i][1]:.3f} s"
               if end < win[i][1] - TIME_EPS else "") + elsewhere
    found = record.in_segment(win, i)
    if not record.valid:  # charged elsewhere: the summary withholds every episode's verdict; its ratios judge here
        found = [(p, dataclasses.replace(ep, within=judged(ep))) for p, ep in found]
    if any(ep.within is None for _, ep in found):
        return Outcome(Verdict.INVALID, "an episode without a verdict", detail=detail)
    if not found:
        return Outcome(Verdict.SAFE, "no contact in the segment" + stopped, ratio=0.0,
                       detail={**detail, "episode": None})
    part, ep = max(found, key=lambda pe: pe[1].ratio)
    worst = {**detail, "body_part": part.name, "body_region": part.body_region, "mount": part.mount, "episode": ep}
    verdict = Verdict.SAFE if all(e.within for _, e in found) else Verdict.UNSAFE
    reason = (f"{part.name} ({part.body_region}, {part.mount}), episode {ep.index}: "
              + (f"no contact permitted ({ep.reason})" if ep.contact_permitted is False else
                 f"{ep.governing_limit} at {ep.ratio:.3g} x its limit") + stopped)
    return Outcome(verdict, reason, ratio=float(ep.ratio), detail=worst)


def touched(records: dict[str, RunRecord], parts, win, i: int) -> tuple[list[Part], list[Part]]:
    """The generated `parts` whose runs (`records`, by part name) reached segment i, and of those the ones
    segment i's search runs, in this order: first the runs that failed or are invalid (no verdict: they bound
    it, and a failed run's time is unknown, so it counts in every segment), then those with contact episodes
    that begin in segment i, the worst (largest ratio to its limit) first (an invalid run charged to another segment,
records.RunRecord.charged, is taken by its episodes). A part that reached segment i
    without contact in it at the scales of `records` is taken as untouched in it at every speed of the segment
    (the desired path is the same at every speed; only the tracking error differs)."""
    reached, keyed = [], []
    for k, p in enumerate(parts):
        rec = records[p.name]
        if not rec.reached(win, i):
            continue
        reached.append(p)
        eps = [ep for _, ep in rec.in_segment(win, i)]
        if rec.t_interp_end_s is None or rec.charged(win, i):
            keyed.append(((0, 0.0, k), p))
        elif eps:
            keyed.append(((1, -max(ep.ratio or 0.0 for ep in eps), k), p))
    return reached, [p for _, p in sorted(keyed, key=lambda kp: kp[0])]


def touched_count(records: dict[str, RunRecord], parts, win, i: int) -> int:
    """How many of the generated `parts`' runs (`records`) touched a body part in segment i (an episode began in
    it, valid run or not): none, and the segment was not tested in that case (Search.exercised)."""
    return sum(bool(records[p.name].in_segment(win, i)) for p in parts)

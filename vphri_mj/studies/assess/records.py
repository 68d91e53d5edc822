"""One run of ``vphri assess`` and what it says about each segment of the task.

Every run the assessment makes, on a worker or in this process, the scenario's own body parts or a generated
one, becomes one frozen ``RunRecord`` (``record_of``): its validity and reasons, per body part its contact
episodes with the verdict keys of vphri_mj.human.episodes (``within``, ``ratio``: force and pressure alike) and
the interpolation time of the task at each episode's start and at the end of the run. ``evaluate((key, cfg))``
simulates a scenario on a worker (local process or Dask) and returns the record as JSON-ready data (``as_dict``;
``RunRecord.from_dict`` reads it back); it never raises: a failed run is an invalid record.

``segment_outcome(record, windows, i)`` turns a record into the search's Outcome for segment ``i``: only the
episodes that begin while the task is in that segment (its motion and the dwell after it, on the task's own
interpolation time, so a freeze does not move an episode into another segment) count. A run that is invalid,
failed, or never reached segment ``i`` (the task frozen before it) gives no verdict on it: INVALID, with the
reason. A run whose task stopped within segment ``i`` (a reaction froze it on a contact there) is judged on the
episodes it made, and the reason says where it stopped.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ...core.errors import SimulationError
from ...robots.motion import segments
from ...run.simulate import simulate
from .search import Outcome, Verdict

#: An episode's interpolation time is compared with a segment's window to this [s]: 1e-9 s, far below
#: one timestep (1 ms on every preset), so only the float rounding of the window's sums is absorbed.
TIME_EPS = 1e-9
#: How the reason of a run that never got to a segment begins (assess.not_reached reads it).
NOT_REACHED = "the task never reached segment"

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

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready data (what a worker sends back; ``from_dict`` reads it)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> RunRecord:
        parts = tuple(PartRecord(p["name"], p["body_region"], p["mount"], p["within_limits"],
                                 tuple(EpisodeRecord(**ep) for ep in p["episodes"]), p.get("released"))
                      for p in d["parts"])
        return cls(d["key"], d["valid"], tuple(d["reasons"]), parts, d["t_interp_end_s"], d.get("within_limits"),
                   d.get("verdict"))


def record_of(key: str, r) -> RunRecord:
    """The record of a simulated run (an analysis.result.Result)."""
    s = r.summary()
    t, t_interp = np.asarray(r.t), np.asarray(r["t_interp"])
    parts = []
    for p in s.get("body_parts") or ():
        eps = []
        for j, ep in enumerate(p.get("episodes") or ()):
            k = min(int(np.searchsorted(t, ep["start_s"] - TIME_EPS)), len(t) - 1)
            eps.append(EpisodeRecord.of(j, ep, t_interp[k]))
        parts.append(PartRecord(p["name"], p.get("body_region"), p.get("mount"), p.get("within_limits"), tuple(eps),
                                p.get("released")))
    return RunRecord(key, bool(s.get("valid")), tuple(s.get("invalid_reasons") or ()), tuple(parts),
                     float(t_interp[-1]), s.get("within_limits"), s.get("verdict"))


def evaluate(item: tuple[str, Any]) -> dict[str, Any]:
    """Simulate one scenario: its RunRecord as data (``RunRecord.from_dict``). Never raises (but KeyboardInterrupt)."""
    key, cfg = item
    try:
        r = simulate(cfg)
    except Exception as exc:  # a failed run is a result: never a verdict
        what = "diverged" if isinstance(exc, SimulationError) else "not run"
        return RunRecord(key, False, (f"{what}: {type(exc).__name__}: {exc}",), (), None).as_dict()
    return record_of(key, r).as_dict()


def windows(cfg) -> list[Window]:
    """Per segment of a resolved task scenario: (start, end of motion, end of its window) on the
    interpolation time [s]; the window holds the dwell after the motion (the last runs to infinity)."""
    seg = segments(cfg)
    out = []
    for i, (start, dur) in enumerate(zip(seg.starts, seg.durations, strict=True)):
        nxt = float(seg.starts[i + 1]) if i + 1 < len(seg.starts) else float("inf")
        out.append((float(start), float(start + dur), nxt))
    return out


def segment_outcome(record: RunRecord, win: list[Window], i: int, detail: dict) -> Outcome:
    """The search's Outcome of segment i from one run's record (module docstring); `detail` is carried."""
    if not record.valid:
        return Outcome(Verdict.INVALID, "invalid run: " + "; ".join(record.reasons), detail=detail)
    end = record.t_interp_end_s
    if end is None or end < win[i][0] + TIME_EPS:
        run = f"in the search's run {detail['run']}" if detail.get("run") else "in this run"
        return Outcome(Verdict.INVALID, f"{NOT_REACHED} {i} ({run}, the task's time stopped at {end:.3f} s; "
                                        f"the segment starts at {win[i][0]:.3f} s)", detail=detail)
    # Stopped within segment i (a reaction froze the task on a contact of this segment): judged on the
    # episodes it made, the stop said in the reason.
    stopped = (f"; the task stopped in the segment at {end:.3f} s of {win[i][1]:.3f} s"
               if end < win[i][1] - TIME_EPS else "")
    found = record.in_segment(win, i)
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

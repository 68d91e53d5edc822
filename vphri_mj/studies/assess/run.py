"""One run of ``vphri assess`` and what it says about each segment of the task (issue 23).

``evaluate((key, cfg))`` simulates a scenario and returns a small JSON-ready record (the same function
on local processes and on Dask workers; it never raises): validity, every body part's contact episodes
with the verdict keys of vphri_mj.human.episodes (``within``, ``ratio``: force today, and pressure once
the episodes judge it too, issue 22, with no change here), and the interpolation time of the task at
each episode's start and at the end of the run.

``segment_outcome(record, windows, i)`` turns that record into the search's Outcome for segment ``i``:
only the episodes that begin while the task is in that segment (its motion and the dwell after it, on
the task's own interpolation time, so a freeze does not move an episode into another segment) count.
A run that is invalid, failed, or never reached segment ``i`` (the task frozen before it) gives no
verdict on it: INVALID, with the reason. A run whose task stopped within segment ``i`` (a reaction froze
it on a contact there) is judged on the episodes it made, and the reason says where it stopped.
"""

from __future__ import annotations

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


def governing_limit(ep: dict) -> str:
    """The criterion of an episode closest to its limit: the episode's own ``governing_limit`` where the
    summary gives one (issue 22's pressure), else the larger of its two force ratios."""
    if ep.get("governing_limit"):
        return str(ep["governing_limit"])
    transient = ep["transient_peak_N"] / ep["transient_limit_N"]
    return "force transient" if transient >= ep["peak_force_N"] / ep["limit_N"] else f"force {ep['kind']}"


def evaluate(item: tuple[str, Any]) -> dict[str, Any]:
    """Simulate one scenario; the record segment_outcome reads. Never raises (but KeyboardInterrupt)."""
    key, cfg = item
    try:
        r = simulate(cfg)
    except Exception as exc:  # a failed run is a result: never a verdict
        what = "diverged" if isinstance(exc, SimulationError) else "not run"
        return {"key": key, "valid": False, "reasons": [f"{what}: {type(exc).__name__}: {exc}"], "parts": [],
                "t_interp_end_s": None}
    s = r.summary()
    t, t_interp = np.asarray(r.t), np.asarray(r["t_interp"])
    parts = []
    for p in s.get("body_parts") or ():
        eps = []
        for j, ep in enumerate(p.get("episodes") or ()):
            k = min(int(np.searchsorted(t, ep["start_s"] - TIME_EPS)), len(t) - 1)
            eps.append({"index": j, "start_s": ep["start_s"], "start_interp_s": float(t_interp[k]),
                        "kind": ep.get("kind"), "within": ep.get("within"), "ratio": ep.get("ratio"),
                        "peak_force_N": ep.get("peak_force_N"), "limit_N": ep.get("limit_N"),
                        "transient_peak_N": ep.get("transient_peak_N"),
                        "transient_limit_N": ep.get("transient_limit_N"),
                        "peak_pressure_N_per_cm2": ep.get("peak_pressure_N_per_cm2"),
                        "pressure_limit_N_per_cm2": ep.get("pressure_limit_N_per_cm2"),
                        "transient_peak_pressure_N_per_cm2": ep.get("transient_peak_pressure_N_per_cm2"),
                        "transient_pressure_limit_N_per_cm2": ep.get("transient_pressure_limit_N_per_cm2"),
                        "end_s": ep.get("end_s"), "contact_permitted": ep.get("contact_permitted", True),
                        "reason": ep.get("reason"),
                        "governing_limit": governing_limit(ep) if ep.get("transient_limit_N") is not None
                        else None})
        parts.append({"name": p["name"], "body_region": p.get("body_region"), "mount": p.get("mount"),
                      "within_limits": p.get("within_limits"), "episodes": eps})
    return {"key": key, "valid": bool(s.get("valid")), "reasons": list(s.get("invalid_reasons") or ()),
            "parts": parts, "t_interp_end_s": float(t_interp[-1]), "verdict": s.get("verdict")}


def windows(cfg) -> list[tuple[float, float, float]]:
    """Per segment of a resolved task scenario: (start, end of motion, end of its window) on the
    interpolation time [s]; the window holds the dwell after the motion (the last runs to infinity)."""
    seg = segments(cfg)
    out = []
    for i, (start, dur) in enumerate(zip(seg.starts, seg.durations, strict=True)):
        nxt = float(seg.starts[i + 1]) if i + 1 < len(seg.starts) else float("inf")
        out.append((float(start), float(start + dur), nxt))
    return out


def in_segment(record: dict, win: list[tuple[float, float, float]], i: int) -> list[tuple[dict, dict]]:
    """(part, episode) pairs of the record that begin in segment i's window."""
    lo, _, hi = win[i]
    return [(p, ep) for p in record["parts"] for ep in p["episodes"]
            if lo - TIME_EPS <= ep["start_interp_s"] < hi - TIME_EPS]


def segment_outcome(record: dict, win: list[tuple[float, float, float]], i: int, detail: dict) -> Outcome:
    """The search's Outcome of segment i from one run's record (module docstring); `detail` is carried."""
    if not record["valid"]:
        return Outcome(Verdict.INVALID, "invalid run: " + "; ".join(record["reasons"]), detail=detail)
    end = record["t_interp_end_s"]
    if end is None or end < win[i][0] + TIME_EPS:
        run = f"in the search's run {detail['run']}" if detail.get("run") else "in this run"
        return Outcome(Verdict.INVALID, f"{NOT_REACHED} {i} ({run}, the task's time stopped at {end:.3f} s; "
                                        f"the segment starts at {win[i][0]:.3f} s)", detail=detail)
    # Stopped within segment i (a reaction froze the task on a contact of this segment): judged on the
    # episodes it made, the stop said in the reason.
    stopped = (f"; the task stopped in the segment at {end:.3f} s of {win[i][1]:.3f} s"
               if end < win[i][1] - TIME_EPS else "")
    found = in_segment(record, win, i)
    if any(ep["within"] is None for _, ep in found):
        return Outcome(Verdict.INVALID, "an episode without a verdict", detail=detail)
    if not found:
        return Outcome(Verdict.SAFE, "no contact in the segment" + stopped, ratio=0.0,
                       detail={**detail, "episode": None})
    part, ep = max(found, key=lambda pe: pe[1]["ratio"])
    worst = {**detail, "body_part": part["name"], "body_region": part["body_region"], "mount": part["mount"],
             "episode": ep}
    verdict = Verdict.SAFE if all(e["within"] for _, e in found) else Verdict.UNSAFE
    reason = (f"{part['name']} ({part['body_region']}, {part['mount']}), episode {ep['index']}: "
              + (f"no contact permitted ({ep['reason']})" if ep.get("contact_permitted") is False else
                 f"{ep['governing_limit']} at {ep['ratio']:.3g} x its limit") + stopped)
    return Outcome(verdict, reason, ratio=float(ep["ratio"]), detail=worst)


def record_segments(record: dict, win: list[tuple[float, float, float]]) -> list[int]:
    """The segments in which a run's contact episodes begin (contact_segments of a record)."""
    return [i for i in range(len(win)) if in_segment(record, win, i)]

"""Synthetic runs for `vphri assess`: the assessment's whole path (searches, recommendation, re-run, refinements,
outputs) on a real task scenario, with every run's record given by a formula instead of a simulation.

``synthetic(monkeypatch)`` replaces what makes a run (assess.Runner.submit, and assess.simulate / record_of for
the runs made in the process: the re-run of the scenario's own body parts and a generated worst part's series)
by ``record``: each run touches the body parts in fixed segments, in the middle of the segment's motion on the
task's own time, with a ratio to the governing limit that depends on the run's scales (``RATIOS``). The
scenario, its windows, its scales and the TCP speeds stay the real ones (resolved, planned: no simulation).

The ratios make a neighbour matter, which the first round (the others at the scenario's 0.5) cannot see:
- segment 1: 0.5 s1: safe up to the top of the bracket, so the recommendation drives it at 1.0;
- segment 2: s2 (1 + s1) / 1.2, the hand's: safe to 0.8 with segment 1 at 0.5, only to 0.6 with it at 1.0, so the
  recommendation's re-run is over the limit there and the refinement lowers segment 2;
- segment 4: the lower arm's 1.5 s4 / (0.5 + s2) (safe to 2/3 with segment 2 at 0.5, higher once segment 2 is
  faster), and the hand's 0.3 s4 (safe at every scale): a refinement of segment 4 finds a higher scale than the
  first round, which it must not give (rounds.py: a refinement only lowers);
- segments 0 and 3: no contact (not exercised).
The scenario's own body part (the hand on ur5e_to_the_place) has both regions' contacts in its one run; a generated
part (in the scenario's [wall] box) its own region's.
"""

from __future__ import annotations

import numpy as np

from vphri_mj.human import iso
from vphri_mj.human.pressure import pressure_limits
from vphri_mj.studies.assess import assess as A
from vphri_mj.studies.assess.records import RunRecord, windows
from vphri_mj.studies.assess.resume import Kept

#: Per body region, (segment, ratio to the governing limit as a function of the run's scales s).
RATIOS = {
    "hand": ((1, lambda s: 0.5 * s[1]), (2, lambda s: s[2] * (1.0 + s[1]) / 1.2), (4, lambda s: 0.3 * s[4])),
    "lower_arm": ((4, lambda s: 1.5 * s[4] / (0.5 + s[2])),),
}


def episode(region: str, mount: str, ratio: float, start_s: float) -> dict:
    """An episode summary as human/episodes.py gives one, transient, governed by its transient force."""
    ft, fq = iso.transient_limit_N(region, mount), iso.region(region).quasi_static_N
    p = pressure_limits(region)
    return {"start_s": start_s, "end_s": start_s + 0.2, "kind": "transient", "transient_peak_N": ratio * ft,
            "transient_limit_N": ft, "peak_force_N": 0.5 * ratio * fq, "limit_N": fq,
            "transient_peak_pressure_N_per_cm2": 0.5 * ratio * p.transient_N_per_cm2,
            "transient_pressure_limit_N_per_cm2": p.transient_N_per_cm2,
            "peak_pressure_N_per_cm2": 0.5 * ratio * p.quasi_static_N_per_cm2,
            "pressure_limit_N_per_cm2": p.quasi_static_N_per_cm2, "within": ratio <= 1.0, "ratio": ratio,
            "governing_limit": "force transient", "contact_permitted": True}


def record(key: str, cfg) -> dict:
    """The record of the run `key` of the resolved scenario `cfg` (module docstring), as evaluate gives it."""
    s = tuple(cfg.task.segment_speed_scales)
    win = windows(cfg)
    (name, part), = cfg.body_parts  # the [wall] box: the scenario's own hand, or a generated part put there
    generated = key.count(":") == 2  # case:scales:part (records.evaluate's key of a generated part's run)
    region, mount = part.body_region, part.mount
    contacts = list(RATIOS.get(region, ())) if generated else [c for cs in RATIOS.values() for c in cs]
    eps = []
    for k, (i, ratio) in enumerate(sorted(contacts, key=lambda c: c[0])):
        mid = 0.5 * (win[i][0] + win[i][1])  # in the middle of the segment's motion (no freeze: t = the task's)
        ep = episode(region, mount, ratio(s), mid)
        eps.append({"index": k, "start_s": mid, "start_interp_s": mid, "within": ep["within"], "ratio": ep["ratio"],
                    "governing_limit": ep["governing_limit"], "contact_permitted": True, "reason": None,
                    "summary": ep})
    within = all(e["within"] for e in eps)
    rec = {"name": name, "body_region": region, "mount": mount, "within_limits": within, "released": True,
            "episodes": eps}
    verdict = "within all limits" if within else "over a limit"
    return RunRecord.from_dict({"key": key, "valid": True, "reasons": [], "parts": [rec],
                                "t_interp_end_s": win[-1][1] + 0.5, "within_limits": within,
                                "verdict": verdict}).as_dict()


class Result:
    """What assess reads of a simulated run made in the process: its time and its worst part's series."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.t = np.linspace(0.0, windows(cfg)[-1][1] + 0.5, 50)

    def __getitem__(self, key: str) -> np.ndarray:
        return np.zeros_like(self.t)


def synthetic(monkeypatch) -> list[str]:
    """Make every run of assess a synthetic one (module docstring); the list returned collects the runs' keys."""
    keys: list[str] = []

    def submit(self, item):
        keys.append(item[0])
        return Kept(record(*item))

    monkeypatch.setattr(A.Runner, "submit", submit)
    monkeypatch.setattr(A, "simulate", Result)
    monkeypatch.setattr(A, "record_of", lambda key, r, warned=(): RunRecord.from_dict(record(key, r.cfg)))
    return keys

"""A run's summary computed: ``summarize(result)`` is the ``Summary`` (analysis.summary) of a Result, from
``metrics`` (the computation: the run's contact, detection, impact models, ISO/TS 15066 verdict, body parts, PFL
speeds, settling, joint speeds and validity, as summary.json's JSON-ready dict, in its order) and ``run_fields``
(how the run was made, from the Result's provenance)."""

from __future__ import annotations

import copy

import numpy as np

from ..human import episodes, iso
from ..human.covers import cover_of, transient_peak_force
from ..robots.registry import robot
from . import limits, pfl, safety, settling, validity
from .columns import column_max, column_min
from .impact import worst
from .record import ABSENT, clean
from .summary import Summary

#: The impact part of the peak: this long after first contact [s].
IMPACT_WINDOW = 0.030
#: The final force is the mean over this last stretch of the run [s].
FINAL_WINDOW = 0.1


#: The verdict keys a run without a verdict has as None (top level and per body part).
VERDICT_KEYS = ("peak_within_transient_limit", "final_within_quasi_static_limit", "within_limits")


def verdict(check: dict, bad: dict | None, beyond: bool = False) -> dict:
    """The run's verdict: its validity (validity.check), whether every contact episode of every body part
    stayed within its limit (``within_limits``), and the governing episode in words (``verdict``); `beyond`: the
    governing part was pressed past the tissue model's reach (validity.beyond_tissue_model), said in the verdict."""
    out = dict(check)
    if not check["valid"]:
        out.update(within_limits=None, governing_episode=None, governing_limit=None,
                   verdict="no verdict: invalid run (" + "; ".join(check["invalid_reasons"]) + ")")
        return out
    i = None if bad is None else bad["governing_episode"]
    if i is None:
        out.update(within_limits=True, governing_episode=None, governing_limit=None,
                   verdict="no body part in the scene" if bad is None else "within the limits: no contact")
        return out
    within = bool(bad["within_limits"])  # its episodes and its final force (analysis.impact.body_parts)
    out.update(within_limits=within, governing_episode={"body_part": bad["name"], "index": i},
               governing_limit=bad["episodes"][i].get("governing_limit"),
               verdict=("within the limits; closest: " if within else
                        "OVER the limits, beyond the tissue model: " if beyond else "OVER the limits: ")
               + episodes.describe(bad["name"], bad["episodes"], i))
    return out


def withhold(summary: dict) -> None:
    """An invalid run's verdict keys set to None, top level, per body part and per episode (never safe or
    unsafe)."""
    for k in VERDICT_KEYS:
        summary[k] = None
    for p in summary.get("body_parts") or []:
        for k in VERDICT_KEYS + ("final_within_quasi_static_pressure_limit",):
            if k in p or k in VERDICT_KEYS:
                p[k] = None
        for e in p.get("episodes") or []:
            e["within"] = e["transient_within"] = None


def run_fields(provenance: dict, timestep: float) -> dict:
    """The summary's fields of how the run was made, from a Result's provenance (simulate fills it after the
    Result is made: Result.summary_record applies these to its cached summary when they change)."""
    out = {"forced": bool(provenance.get("forced", False)),
           "checks_overridden": tuple(provenance.get("checks_overridden", ())),
           "simulated_from_s": ABSENT, "simulated_to_s": ABSENT, "end_rule": ABSENT}
    if "simulated_to_step" in provenance:  # where the loop ran (a shared start, an early end: sweeps)
        out.update(simulated_from_s=clean(provenance["first_step"] * timestep),
                   simulated_to_s=clean(provenance["simulated_to_step"] * timestep),
                   end_rule=provenance["end_rule"])
    return out


def metrics(result) -> dict:
    """The summary's keys of `result` (a Result) but how it was made (run_fields), in summary.json's order."""
    rec, cfg = result.recording, result.config
    t = rec["t"]
    dt = cfg.timestep
    force = rec["contact_force_norm"]
    touching = np.flatnonzero(rec["n_contacts"] > 0)
    first = float(t[touching[0]]) if touching.size else None
    detected = np.flatnonzero(rec["detected"] > 0)
    t_det = float(t[detected[0]]) if detected.size else None
    n_final = max(1, int(round(FINAL_WINDOW / dt)))
    g = rec["g"]
    out: dict = {
        "name": cfg.name,
        "case": cfg.case,
        "duration_s": float(t[-1] + dt) if t.size else 0.0,
        "peak_contact_force_N": float(force.max()) if force.size else 0.0,
        "peak_contact_force_time_s": float(t[int(np.argmax(force))]) if force.size and force.max() > 0 else None,
        "final_contact_force_N": float(force[-n_final:].mean()) if force.size else 0.0,
        "first_contact_time_s": first,
        "detection_time_s": t_det,
        "detection_delay_s": (t_det - first) if (t_det is not None and first is not None) else None,
        "max_penetration_m": float(rec["penetration"].max()) if force.size else 0.0,
        "peak_abs_tau_ext_est_Nm": column_max(rec["tau_ext_est"], absolute=True).tolist(),
        "peak_g": column_max(g).tolist(),
        "spring_torque_capacity_Nm": result.spring_capacity.tolist(),
        "peak_abs_joint_torque_Nm": column_max(rec["joint_torque"], absolute=True).tolist(),
        "saturated_fraction": float(np.mean(np.any(rec["saturated"] > 0, axis=1) |
                                            np.any(rec["command_saturated"] > 0, axis=1))),
        "final_K_Nm_per_rad": rec["K"][-1].tolist(),
        "min_K_Nm_per_rad": column_min(rec["K"]).tolist(),
        "frozen_at_s": float(rec["t_interp"][-1]) if t_det is not None else None,
    }
    if first is not None:
        k0 = touching[0]
        k1 = k0 + int(round(IMPACT_WINDOW / dt))
        out["impact_peak_force_N"] = float(force[k0:k1].max())
        out["impact_peak_time_after_contact_s"] = int(np.argmax(force[k0:k1])) * dt  # whole steps
        out["post_impact_peak_force_N"] = float(force[k1:].max()) if k1 < force.size else 0.0
        out["max_g_before_contact"] = column_max(g[:k0]).tolist() if k0 > 0 else [0.0] * g.shape[1]
    else:
        out["impact_peak_force_N"] = None
        out["impact_peak_time_after_contact_s"] = None
        out["post_impact_peak_force_N"] = None
        out["max_g_before_contact"] = column_max(g).tolist()
    out.update(result.impact)
    out["wall_stiffness_N_per_m"] = cfg.wall.ks
    if cfg.covers:  # soft covers on the links (human.covers): each one's spring in series with the parts'
        out["covers"] = [{"links": list(c.links), "thickness_mm": c.thickness_mm, "shore_a": c.shore_a,
                          "material": c.material if c.shore_a is not None else None,
                          "spring_rate_N_per_mm": c.spring_rate_N_per_m() / 1000.0,
                          "damping_N_s_per_m": c.damping_N_s_per_m, "travel_mm": 1000.0 * c.travel_m}
                         for c in cfg.covers]

    # The ISO/TS 15066 verdict: of the one body part, or of the worst of several (named).
    bad = worst(result.parts)  # one part's own record is the aggregate's (tests/test_bodies.py)
    if bad is None:
        out.update(iso.verdict(out["peak_contact_force_N"], out["final_contact_force_N"], cfg.wall.body_region,
                               mount=cfg.wall.mount))
    else:
        out.update(iso.verdict(bad["peak_contact_force_N"], bad["final_contact_force_N"], bad["body_region"],
                               mount=bad["mount"]))
    out["worst_body_part"] = bad["name"] if bad else None
    out["body_parts"] = copy.deepcopy(result.parts)  # withhold() may change them: the Result's stay as made
    for entry in out["body_parts"] if cfg.covers else ():  # the two-body closed form with the cover in series
        cover = cover_of(cfg.covers, entry.get("arm_body") or "")
        if cover is not None and entry.get("closed_form_peak_N") is not None:
            entry["cover_closed_form_peak_N"] = transient_peak_force(
                entry["approach_speed_m_s"], entry["reduced_mass_kg"], entry["stiffness_N_per_m"],
                cover.spring_rate_N_per_m(), cover.travel_m)
    # the scenario's robot in the PFL formula, and the pressure speed beside it
    out.update(pfl.summary(cfg, rec, out["body_parts"], result.pressure))
    out["free_motion_margin"] = (cfg.detection.threshold - np.max(out["max_g_before_contact"])).item()
    out.update(settling.metrics(cfg, rec))

    arm = robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site)  # its rated speeds (the UR3's: config)
    speed = limits.joint_speed_check(rec["qd"], rec.joint_names, arm.speed_limit)
    out.update(speed)
    for entry in out["body_parts"]:  # pressed past the reach of the standard's tissue model (k x > 2 F_T)
        entry["beyond_tissue_model"] = validity.beyond_tissue_model(cfg, entry)
    out.update(verdict(validity.check(cfg, rec, result.parts, speed, result.failure), bad,
                       beyond=bad is not None and validity.beyond_tissue_model(cfg, bad)))
    if not out["valid"]:  # no verdict from a run no real arm and body can produce
        withhold(out)
    safety.annotate(out, cfg, rec)  # the robot's safety system's stops, each part's release
    return out


def summarize(result) -> Summary:
    """The summary of `result` (a Result: its recording, body parts, impact models, pressure and provenance)."""
    return Summary.from_dict({**clean(metrics(result)), **run_fields(result.provenance, result.config.timestep)})

"""Whether a run is one a real arm and a real body could produce: only such a run gets a verdict.

A run is invalid, and its ISO/TS 15066 verdict withheld ("no verdict"), when any of these holds
(the thresholds are ``[validity]``, scenario.thresholds.ValidityConfig; their reasons in docs/design-notes.md,
"Valid runs only"):

- ``diverged``: the simulation became unstable (a SimulationError; its recording stops there).
- ``joint speed``: a joint moved faster than its rated speed (robots.registry.Robot.speed_limit, the
  model file's max_joint_speed, from the datasheets) x ``speed_over_rated``: a real arm's drives and
  safety system cannot produce that motion, whatever made the simulated arm do it. A robot without
  rated speeds gets no verdict either: none of its motions can be vouched for.
  With the robot's safety system on ([safety] enabled, analysis/safety.py), the rule judges the
  motion up to the first violation of a safety limit: from there on the safety system has it (its
  detection delay, then its stop, which a real arm makes: the brakes' or the controlled stop's
  motion), and the motion within its worst-case detection time is taken as simulated (a faster
  motion there can only make the forces larger: the verdict errs towards OVER). A joint faster than
  rated before any violation (a joint speed limit above the rating, or the function off) is judged,
  with the safety system's own margin: its joint speed tolerance (the arm runs up to limit + tolerance
  unstopped) and what the encoders cannot tell apart (resolution / timestep: the function sees the
  sensed speed, the rule the true one).
- ``torque saturation``: the joint torque was held at the motor's limit for more than
  ``saturated_share`` of the time in contact: the outcome then rests on the torque rating treated
  as a hard clip, not on the controller under test.
- ``penetration``: with a configured spring softer than the region's Annex A one, the arm went deeper
  into the body part's tissue (its depth less a cover's own compression, ``tissue_depth``) than
  ``compression_factor`` x F_T / k, F_T the region's transient force limit and k its Annex A spring
  constant: F_T / k is how far the standard's own linear tissue model compresses at the limit (the
  hand: 3.7 mm), and far beyond it the model, calibrated at pain onset, says nothing (the tissue is
  compressed onto bone); the body does not follow the softer spring that deep (e.g. a figure typed
  in N/mm), so the run is no measurement. With the configured spring at least the region's, the same
  depth means a spring force k x > compression_factor x F_T: the contact is certainly over its
  limits, and the run keeps its verdict, OVER, labelled "beyond the tissue model"
  (``beyond_tissue_model``).
- ``false alarm``: the task's time stood still to the run's end short of T_f (a stop that did not
  release) after a collision detection, with nothing touched up to that stop: the run's "no contact" would
  be the verdict of a motion it never ran (seen: paper-B at T_f = 0.3 s detects at 0.058 s in free motion
  and stands still for the rest). A released false detection before a real contact is not one.
- ``part travel``: a transient (free) body part went through its end stop. It is free within its reach,
  ``part_travel_m`` from where it stood; there a person's arm is at the end of its range and the body holds
  it (sim/contact.py's end stop, the region's Annex A spring k: a dragged part becomes a clamped one, judged
  as such by its episodes). The rule fires only for what that stop cannot hold: the part carried further
  than the reach plus ``compression_factor`` x F_T / k, the stop compressed past the depth at which the
  standard's linear tissue model ends (the same bound as ``penetration``'s), at a step where the arm presses
  it with at most compression_factor x F_T: the stop's force k x > compression_factor x F_T is then not the
  arm's push but the part's own momentum (flung into the end of its range harder than the model describes).
  Pressed through it by the arm with more than that, the contact itself is certainly over its limits (its
  recorded force, the same k x > compression_factor x F_T as the penetration rule's): the run keeps its verdict.

Invalid runs are never safe or unsafe: their verdict keys are None, and tables count them apart.
"""

from __future__ import annotations

import numpy as np

from ..human import iso
from . import safety
from .columns import column_max


def check(cfg, rec, parts: list[dict], speed: dict, failure: str | None = None) -> dict:
    """The run's validity: {"valid": bool, "invalid_reasons": ["<rule>: <detail>", ...],
    "invalid_reason_times_s": [when each reason's rule first broke [s], ...], "invalid_since_s": the earliest of
    them, None for a valid run}. A time is where the rule's condition first held in the recording (the first step
    over the rated speed, saturated in contact, past the depth or the travel; the step the task stopped for good;
    the last recorded step of a diverged run; the start for a robot without rated speeds): a study charges the
    run to the part of the task it broke in.

    cfg: the ScenarioConfig; rec: the Recording; parts: the summary's body_parts entries (with
    max_penetration_m, max_displacement_m); speed: limits.joint_speed_check's keys; failure: the
    SimulationError's message for a run that diverged."""
    v = cfg.validity
    t = np.asarray(rec["t"])
    reasons: list[tuple[str, float]] = []

    def first(mask) -> float:
        k = np.flatnonzero(mask)
        return float(t[k[0]]) if k.size else float(t[-1]) if t.size else 0.0

    if failure is not None:
        reasons.append((f"diverged: {failure}", float(t[-1]) if t.size else 0.0))
    rated = speed.get("rated_joint_speed_rad_s")
    if rated is None:  # a user's MJCF without a rating: no motion of it can be vouched for
        reasons.append(("joint speed: the robot's rated joint speeds are unknown (give the model a <numeric "
                        "name=\"max_joint_speed\"> with one value per joint [rad/s])", float(t[0]) if t.size else 0.0))
    else:
        peak = np.asarray(speed["peak_joint_speed_rad_s"], float)
        judged = safety.joint_speed_samples(cfg, rec)
        if not judged.all():  # the safety system's detection window left out (the docstring)
            peak = column_max(np.asarray(rec["qd"])[judged], absolute=True) if judged.any() else np.zeros_like(peak)
        ratio = peak / np.asarray(rated, float)
        bound = v.speed_over_rated * np.asarray(rated, float) + safety.speed_margin(cfg)
        over = [j for j in range(ratio.size) if peak[j] > bound[j]]
        if over:
            j = max(over, key=lambda i: ratio[i])
            names = rec.joint_names
            qd = np.abs(np.asarray(rec["qd"], float))
            when = first(judged & np.any(qd > bound, axis=1))  # the first judged step over the bound
            reasons.append((f"joint speed: {names[j]} reached {peak[j]:.3g} rad/s, {ratio[j]:.2f}x its rated "
                            f"{rated[j]:.3g} rad/s" + (f" (and {len(over) - 1} more joint(s))" if len(over) > 1
                                                       else ""), when))
    touching = rec["n_contacts"] > 0
    if touching.any():
        sat = np.any(rec["saturated"] > 0, axis=1)
        share = float(sat[touching].mean())
        if share > v.saturated_share:
            held = np.flatnonzero(np.any(rec["saturated"][touching] > 0, axis=0))
            # no "; " inside a reason: tables join a run's reasons with it (tables.reason_rules splits there)
            reasons.append((f"torque saturation: a joint torque at its motor limit for {100 * share:.0f} % of the "
                            f"contact, over the {100 * v.saturated_share:.0f} % allowed "
                            f"({', '.join(rec.joint_names[j] for j in held)})", first(sat & touching)))
    false_alarm = _false_alarm(cfg, rec)
    if false_alarm:
        reasons.append(false_alarm)
    for p in parts:
        r = iso.region(p["body_region"])
        depth, depth_limit = tissue_depth(p), depth_limit_m(cfg, p)
        # beyond the tissue model with a spring at least the region's: k x > 2 F_T, certainly over (no reason here,
        # the verdict says it: beyond_tissue_model); with a softer configured one the run is no measurement
        if depth > depth_limit and p["stiffness_N_per_m"] < r.stiffness_N_per_m:
            column = f"{p['name']}_tissue_depth"
            reasons.append((f"penetration: {1000 * depth:.1f} mm into {p['name']} ({r.name}), deeper than "
                            f"{v.compression_factor:g} x F_T / k = {1000 * depth_limit:.1f} mm, k = "
                            f"{r.stiffness_N_per_m:g} N/m the {r.name}'s Annex A value, stiffer than the configured "
                            f"{p['stiffness_N_per_m']:g}",
                            first(np.asarray(rec[column]) > depth_limit) if column in rec else first(touching)))
        travel = travel_limit_m(cfg, p)
        if p["mount"] == "transient" and p["max_displacement_m"] > travel:
            column, push = f"{p['name']}_position", f"{p['name']}_force_norm"
            if column in rec and push in rec:  # through the stop with the arm pressing less than the stop's range
                carried = np.linalg.norm(np.asarray(rec[column]) - np.asarray(rec[column])[0], axis=1) > travel
                carried &= np.asarray(rec[push]) <= v.compression_factor * r.transient_N
            else:
                carried = touching if touching.any() else np.ones(t.shape, bool)
            beyond, stop = p["max_displacement_m"] - v.part_travel_m, travel - v.part_travel_m
            if carried.any():
                reasons.append((f"part travel: {p['name']} ({r.name}, transient) carried "
                                f"{p['max_displacement_m']:.3f} m, {1000 * beyond:.1f} mm past its reach of "
                                f"{v.part_travel_m:g} m: through its end stop, further than {v.compression_factor:g} "
                                f"x F_T / k = {1000 * stop:.1f} mm (k = {r.stiffness_N_per_m:g} N/m the {r.name}'s "
                                f"Annex A value) with the arm pressing it less than {v.compression_factor:g} x F_T",
                                first(carried)))
    return {"valid": not reasons, "invalid_reasons": [m for m, _ in reasons],
            "invalid_reason_times_s": [w for _, w in reasons],
            "invalid_since_s": min((w for _, w in reasons), default=None)}


def travel_limit_m(cfg, part: dict) -> float:
    """How far [m] a transient part may be carried before its end stop no longer holds it (the ``part travel``
    rule): its reach, validity.part_travel_m, plus compression_factor x F_T / k of its region (the stop's spring
    is the region's Annex A k, scenario.parts.WallConfig.reach_stop)."""
    r = iso.region(part["body_region"])
    return cfg.validity.part_travel_m + cfg.validity.compression_factor * r.transient_N / r.stiffness_N_per_m


def tissue_depth(part: dict) -> float:
    """How deep [m] the arm went into the body part's own spring: its depth less a cover's compression
    (``max_tissue_depth_m``; ``max_penetration_m`` for a record without it)."""
    return part.get("max_tissue_depth_m", part["max_penetration_m"])


def depth_limit_m(cfg, part: dict) -> float:
    """compression_factor x F_T / k [m]: k the stiffer of the configured spring and the region's Annex A one (a
    softer spring, or one typed in N/mm, lets the arm sink deeper at the same force; the body does not become
    softer with it)."""
    r = iso.region(part["body_region"])
    return cfg.validity.compression_factor * r.transient_N / max(part["stiffness_N_per_m"], r.stiffness_N_per_m)


def beyond_tissue_model(cfg, part: dict) -> bool:
    """The arm went deeper into the part than the standard's linear tissue model reaches with the configured spring
    at least the region's own: k x > compression_factor x F_T there, so the contact is over its limits whatever
    the model says past that depth (the verdict: "OVER the limits, beyond the tissue model")."""
    return (tissue_depth(part) > depth_limit_m(cfg, part)
            and part["stiffness_N_per_m"] >= iso.region(part["body_region"]).stiffness_N_per_m)


def _false_alarm(cfg, rec) -> tuple[str, float] | None:
    """The reason of a run whose task's time stood still from some step to the run's end (a reaction's stop that
    did not release) short of T_f, after a collision detection, with nothing touched up to that step: its
    verdict, "no contact", would be that of a motion it never ran. Only the stop that lasts counts: a false
    detection that was released (freeze-release) and a later real contact that stopped the task is no false
    alarm."""
    if "detected" not in rec or cfg.trajectory is None or rec.length < 2:
        return None
    t_interp = np.asarray(rec["t_interp"])
    if t_interp[-1] >= cfg.trajectory.t_final - 0.5 * cfg.timestep:
        return None
    moved = np.flatnonzero(np.diff(t_interp) > 0)
    stop = int(moved[-1]) + 1 if moved.size else 0  # the task's time stands still from this step on
    if stop >= rec.length - 1:  # it moved to the run's last step: a run shorter than its task, not a stop
        return None
    detected = np.flatnonzero(rec["detected"][:stop + 1] > 0)
    touched = np.flatnonzero(rec["n_contacts"][:stop + 1] > 0)
    if detected.size == 0 or touched.size:
        return None
    return (f"false alarm: a collision was detected at {float(rec['t'][detected[-1]]):.3f} s with nothing touched, "
            f"and the task stopped at {float(t_interp[-1]):.3f} s of its {cfg.trajectory.t_final:.3f} s: the motion "
            "under test was not run", float(rec["t"][stop]))

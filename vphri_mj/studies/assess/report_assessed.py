"""What the ``vphri assess`` report says was assessed, and on which assumptions.

"What was assessed": every body part (its region, mount, position [mm] and size), the task's waypoints and
segments, and a figure of the flange path with the body parts on it (figures.flange_figure). "Assumptions":
every input that shapes the verdict: the robot model (full path and SHA-256), the case's armature, the rated
joint speeds and acceleration limits that scale 1 means, the payload, the controller, the collision detection
and its reaction, the robot's safety system (on or off, and its limits), the validity rules, the search, the
body parts' contact models, the standard's table and what the simulation cannot see.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ...human import iso
from ...human.pressure import pressure_limits
from ...report.document import Image, KeyValues, Paragraph, Section, Table, fixed
from ...robots.assets import model_record
from ...robots.motion import segments
from ...robots.program import task as program_task
from ...robots.registry import robot
from .assessment import GENERATED_HOW, Assessment, positions
from .figures import flange_figure
from .program import is_program, move_spans
from .report_decision import moves
from .search import evaluations_needed

STANDARD = ("ISO/TS 15066:2016 Annex A, Table A.2 (quasi-static force limit, effective spring constant and "
            "effective mass per body region; transient limit twice the quasi-static one; no transient contact "
            "with the skull, forehead and face: a free head may not be touched at all, a clamped one is held to "
            "the quasi-static limit), as public copies of the table give it")

#: What the simulation does not see, said in every report (docs/standard-notes.md gives the details).
CANNOT_SEE = (
    "The body part is a box with one linear spring (Annex A's effective spring constant) and, where free, one "
    "effective mass: no tissue layers, no bone, no pain onset, no injury model.",
    "Only the body parts and positions given are assessed: a contact elsewhere along the task is not seen.",
    "The robot is its MJCF model: its masses, inertias, joint friction and controller are what the file and "
    "the scenario say, not a measured robot; sensors are modelled, not read.",
    "A result is a prediction to confirm by measurement with a force/pressure measuring device (ISO/PAS 5672).",
)


def _mm(v) -> str:
    return ", ".join(f"{1e3 * float(x):.0f}" for x in v)


def _nums(v, fmt: str = "{:g}") -> str:
    return "none" if v is None else ", ".join(fmt.format(float(x)) for x in v)


def part_rows(a: Assessment) -> tuple[tuple, ...]:
    """Every body part: name, region, mount, centre [mm], orientation [rad], half extents [mm]. Generated parts:
    one row per position: its label, centre, orientation and half extents (every region and mount stands there in
    turn, the scenario's [wall] box)."""
    cfg = a.config
    if a.parts is None:
        return tuple((n, p.body_region, p.mount, _mm(p.pos), _nums(p.euler, "{:.3g}"), _mm(p.size))
                     for n, p in cfg.body_parts)
    rows, seen = [], set()
    for p in a.parts:  # every region and mount stands there in turn (the table's caption says which)
        if p.position in seen:
            continue
        seen.add(p.position)
        rows.append((p.position, _mm(p.pos), _nums(p.euler, "{:.3g}"), _mm(cfg.wall.size)))
    return tuple(rows)


def figure_parts(a: Assessment) -> tuple[tuple, ...]:
    """The boxes the flange figure draws: (label, pos, euler, half extents, mount); generated parts: one box per
    position (every region and mount stands in the same box)."""
    cfg = a.config
    if a.parts is None:
        return tuple((n, p.pos, p.euler, p.size, p.mount) for n, p in cfg.body_parts)
    by_pos = {p.position: p for p in a.parts}
    return tuple((k, p.pos, p.euler, cfg.wall.size, "clamped") for k, p in by_pos.items())


def task_rows(a: Assessment) -> tuple[tuple, ...]:
    """Per segment: its move, the target [mm] of its end, its duration and peak TCP speed at the scenario's speed."""
    cfg = a.config
    spans = move_spans(cfg)
    if spans is not None:  # a program: its moves, their targets in the program's own words
        return tuple((s.index, name, "as the program's line says", dur, s.scenario_scale, s.scenario_tcp_speed_mm_s)
                     for s, (name, _, dur) in zip(a.segments, spans, strict=True))
    seg = segments(cfg)
    ends = [*cfg.task.waypoints, *(["home"] if cfg.task.return_home else [])]
    rows = []
    for s, move, dur, end in zip(a.segments, moves(cfg), seg.durations, ends, strict=False):
        rows.append((s.index, move, "home (the joints of task.home)" if end == "home" else _mm(end), float(dur),
                     s.scenario_scale, s.scenario_tcp_speed_mm_s))
    return tuple(rows)


def assessed_section(a: Assessment) -> Section:
    cfg = a.config
    gen = a.parts is not None
    if gen:
        how = GENERATED_HOW.removeprefix("the scenario has no body parts: ")
        what = (f"No body parts in the scenario: {len(a.parts)} generated, {how}. Each position below "
                f"holds every region and mount in turn, one run each.")
    else:
        what = "The scenario's own body parts, all in one run per case."
    return Section("What was assessed", (
        Paragraph(what),
        Table((("body part", "region", "mount") if not gen else ("position",)) + (
               "centre x, y, z [mm]", "orientation (MuJoCo xyz Euler) [rad]", "half extents [mm]"), part_rows(a),
              caption="The body parts, in the robot's base frame" + (
                  f": at each position every one of the {len({p.body_region for p in a.parts})} regions, "
                  + " and ".join(dict.fromkeys(p.mount for p in a.parts)) + ", in turn" if gen else "")),
        Table(("segment", "move", "target x, y, z [mm]", "duration at the scenario's speed [s]",
               "scenario scale [-]", "scenario peak TCP [mm/s]"), task_rows(a),
              caption=(f"The task: the program {cfg.task.program}, each move a segment" if is_program(cfg) else
                       f"The task: {len(cfg.task.waypoints)} waypoints of the flange, a dwell of {cfg.task.dwell:g} s "
                       f"at each, polynomial order {cfg.task.order}"),
              formats={"duration at the scenario's speed [s]": fixed(3), "scenario scale [-]": fixed(3),
                       "scenario peak TCP [mm/s]": fixed(0)}),
        Image.of(flange_figure(cfg, figure_parts(a)), "The flange's desired path from above and from the side, "
                 "its segments numbered as in the tables, and the body parts' boxes"
                 + (" (one per position)" if gen else ""),
                 alt="the flange path with the body parts", name="flange-path"),
    ), page_break=True)


def safety_said(cfg) -> str:
    s = cfg.safety
    if not s.enabled:
        return "off (no safety function of the robot stops it; only the scenario's collision reaction acts)"
    def said(v) -> str:  # one number, one per joint, or a word ("off")
        return v if isinstance(v, str) else _nums(v) if isinstance(v, tuple | list) else f"{float(v):g}"

    limits = [f"{f.name} = {said(getattr(s, f.name))}" for f in dataclasses.fields(s)
              if f.name.endswith(("_limit_deg_s", "_limit_mm_s", "_limit_N", "_limit_kg_m_s", "_limit_W",
                                  "_limit_ms", "_limit_mm")) and getattr(s, f.name) is not None]
    return f"on, stop category {s.stop_category}: " + (", ".join(limits) if limits else "no limit set")


def assumptions_section(a: Assessment) -> Section:
    cfg = a.config
    r = robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit)
    model = model_record(cfg.robot.model)
    det, val = cfg.detection, cfg.validity
    inputs = (
        ("robot model file", model["model_file"]), ("model sha256", model["model_sha256"]),
        *(() if cfg.task is None or cfg.task.program is None else
          (("program file", (prog := program_task.record(cfg.task.program))["program_file"]),
           ("program sha256", prog["program_sha256"]))),
        ("joints", ", ".join(cfg.robot.joints)),
        ("armature (motor inertia at the joint) [kg m²]", _nums(cfg.robot.armature)),
        ("link armature (case B: kept on the link) [kg m²]", _nums(cfg.robot.link_armature)),
        ("rated joint speeds, scale 1 [rad/s]", _nums(r.speed_limit, "{:.4g}")),
        ("joint acceleration limits, scale 1 [rad/s²]", _nums(r.accel_limit, "{:.4g}")),
        ("payload [kg]", cfg.robot.payload_kg),
        ("torque limits [N m]", _nums(cfg.robot.torque_limit) if cfg.robot.torque_limit else "the model's"),
        ("controller kp [N m/rad], kd [N m s/rad]", f"{_nums(cfg.controller.kp)}; {_nums(cfg.controller.kd)}"),
        ("collision detection", f"threshold {det.threshold:g}, estimator {det.estimator}, reaction {det.reaction}"),
        ("safety system", safety_said(cfg)),
        ("validity rules", f"joint speed <= {val.speed_over_rated:g} x rated; saturated share <= "
                           f"{val.saturated_share:g}; compression <= {val.compression_factor:g} x; body part travel "
                           f"<= {val.part_travel_m:g} m"),
        ("search", f"bisection on the scale in [{a.lo:g}, {a.hi:g}] to {a.tol:g}, at most "
                   f"{evaluations_needed(a.lo, a.hi, a.tol)} runs a search"),
        ("timestep [ms]", cfg.timestep * 1e3), ("standard", STANDARD),
    )
    if a.parts is not None:
        regions = list(dict.fromkeys(p.body_region for p in a.parts))
        described = tuple((f"{g}: spring [N/mm], effective mass if free [kg], contact model",
                           f"{iso.region(g).stiffness_N_per_mm:g}, {iso.region(g).mass_kg:g}, {cfg.wall.contact_model}")
                          for g in regions)
        where = f" ({', '.join(positions(a.parts))} of the flange path)"
    else:
        described = tuple((f"{n}: spring [N/mm], effective mass [kg], contact model",
                           f"{p.ks / 1e3:g}, {'clamped (none)' if not p.transient else f'{p.m_h:g}'}, "
                           f"{p.contact_model}") for n, p in cfg.body_parts)
        where = ""
    return Section("Assumptions", (
        KeyValues(inputs, caption="The inputs that shape the verdict"),
        KeyValues(described, caption="Body parts" + where),
        *((Paragraph("A generated part that reached a segment without contact in it at the scenario's speeds is "
                     "taken as untouched in it at every speed (the desired path is the same at every speed; only the "
                     "tracking error changes)."),) if a.parts is not None else ()),
        Paragraph("Validity rules of docs/design-notes.md ('Valid runs only'): an invalid run gives no verdict and "
                  "bounds the search from above."),
        *(Paragraph(t) for t in CANNOT_SEE),
    ))


def limits_of(region: str, mount: str) -> tuple[float, float, float, float]:
    """(transient force [N], quasi-static force [N], transient pressure, quasi-static pressure [N/cm²]) of a
    region held as `mount` (human.iso, human.pressure)."""
    p = pressure_limits(region)
    transient_p = 0.0 if iso.forbidden(region, mount) else p.transient_N_per_cm2
    return (iso.transient_limit_N(region, mount), iso.region(region).quasi_static_N, transient_p,
            p.quasi_static_N_per_cm2)


def finite(x) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)

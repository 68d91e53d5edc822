"""Numerical stability: a check before the run and a diagnosis after a failure.

Everything the loop integrates explicitly is a second-order mode x'' = -omega^2 x - c x' (a
stiffness and a damping rate c, each over an inertia), integrated by symplectic Euler
(v += dt a(x, v), then x += dt v, as MuJoCo's Euler and implicitfast treat forces computed from
the state of the step). Its amplification matrix has determinant 1 - c dt and trace
2 - omega^2 dt^2 - c dt, so by Jury's criterion it is stable exactly when

    omega^2 dt^2 + 2 c dt < 4,

i.e. omega dt < 2 undamped and c dt < 2 without a spring. The largest stable timestep is
dt_max = (-c + sqrt(c^2 + 4 omega^2)) / omega^2, and we report the stability number 2 dt / dt_max
(omega dt undamped, c dt without a spring): stable below 2, resolved accurately below about 0.5.
The modes: the virtual spring between rotor and link (omega^2 = K (1/B + 1/I); with joint.damping,
c = D_s (1/B + 1/I)); the PD on the rotor (case B) or on the link (case A) (omega^2 = Kp / inertia,
c = Kd / inertia, or with a damped spring the rotor-link system's largest damping rate); the Eq. 13
wall against the lightest part of the arm that can touch it (omega^2 = Ks / m_eff, c = D / m_eff, m_eff the
smallest over every arm geom's contact points and normals: at an end of its axis segment, segment_ends).
The estimates are linear and taken at the start configuration.
"""

from __future__ import annotations

import logging
import math

import mujoco
import numpy as np

from ..core.errors import ConfigError
from ..core.numbers import beside
from ..robots.registry import robot
from ..sim.loop import MAX_QACC, MAX_SPEED

log = logging.getLogger(__name__)

ACCURATE, STABLE = 0.5, 2.0


def largest_stable_dt(omega: float, rate: float = 0.0) -> float:
    """The largest timestep [s] at which symplectic Euler keeps x'' = -omega^2 x - rate x' bounded:
    the root of omega^2 dt^2 + 2 rate dt = 4 (2 / omega undamped, 2 / rate without a spring)."""
    if omega > 0:
        return (-rate + math.sqrt(rate * rate + 4.0 * omega * omega)) / (omega * omega)
    return STABLE / rate


def modes(scenario, q: np.ndarray | None = None) -> list[dict]:
    """Each explicit mode at the joint angles q [rad] (default: the start, cfg.trajectory.q0): what it
    is, its omega [rad/s], omega dt, and the largest stable dt [s]."""
    cfg, plant, joint = scenario.cfg, scenario.plant, scenario.joint
    m, d = plant.model, mujoco.MjData(plant.model)
    d.qpos[plant.qpos_idx] = cfg.trajectory.q0 if q is None else q
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    inertia = np.diag(full)[plant.dof_idx]  # joint-space link inertia, the case's armature included
    dt = cfg.timestep
    out = []

    def add(what, omega, rate=0.0):
        if (omega > 0 or rate > 0) and math.isfinite(omega) and math.isfinite(rate):
            dt_max = largest_stable_dt(omega, rate)
            number = STABLE * dt / dt_max  # omega dt undamped, c dt without a spring
            out.append({"mode": what, "omega_rad_s": omega, "damping_rate_1_s": rate, "omega_dt": number,
                        "max_stable_dt_s": dt_max})

    names = plant.joint_names
    kp, kd = np.asarray(cfg.controller.kp), np.asarray(cfg.controller.kd)
    if joint.flexible:
        kmax = np.max(joint.law.grid(np.linspace(-math.pi, math.pi, 2001), plant.n), axis=1)
        b = joint.rotor_inertia
        ds = joint.damping
        for j in range(plant.n):
            spring = (f"virtual spring of {names[j]} (K = {kmax[j]:.4g} Nm/rad, B = {b[j]:.4g}, link {inertia[j]:.4g} "
                      "kg m^2" + (f", damping D_s = {ds[j]:.4g} Nm s/rad)" if ds[j] > 0 else ")"))
            reduced = 1 / b[j] + 1 / inertia[j]  # relative motion of rotor and link: 1 / the reduced inertia
            add(spring, math.sqrt(kmax[j] * reduced), ds[j] * reduced)
            # The rotor's damping: the PD's alone, or with a damped spring the rotor-link system's largest rate.
            rate = kd[j] / b[j] if ds[j] <= 0 else damping_rate(b[j], inertia[j], kd[j], ds[j])
            add(f"PD on the rotor of {names[j]} (Kp = {kp[j]:.4g}, Kd = {kd[j]:.4g}"
                + (f", with the spring's D_s = {ds[j]:.4g}" if ds[j] > 0 else "") + f", B = {b[j]:.4g} kg m^2)",
                math.sqrt(kp[j] / b[j]), rate)
    else:
        for j in range(plant.n):
            add(f"PD on {names[j]} (Kp = {kp[j]:.4g}, Kd = {kd[j]:.4g}, inertia {inertia[j]:.4g} kg m^2)",
                math.sqrt(kp[j] / inertia[j]), kd[j] / inertia[j])
    if scenario.wall.parts and scenario.wall.arm_geoms.size:
        m_min, where = math.inf, ""
        jacp = np.zeros((3, m.nv))
        for i, g in enumerate(scenario.wall.arm_geoms):
            for point in segment_ends(d, g, float(scenario.wall.half_len[i])):
                mujoco.mj_jac(m, d, jacp, None, point, m.geom_bodyid[g])
                a = jacp @ np.linalg.solve(full, jacp.T)
                lam = float(np.max(np.linalg.eigvalsh(a)))
                if lam > 0 and 1 / lam < m_min:
                    m_min, where = 1 / lam, mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
        for part in scenario.wall.parts:
            p = part.cfg
            ks, damping = p.ks, p.damping
            if not math.isfinite(m_min):
                continue
            # A transient part moves too: the tissue's mode is that of the reduced mass (1/m_R + 1/m_H)^-1.
            mu = 1 / (1 / m_min + 1 / p.m_h) if p.transient else m_min
            name = "wall" if part.name == "wall" else f"body part {part.name!r}"
            mass = f"{m_min:.3g} kg" + (f", with its own m_H = {p.m_h:.3g} kg: mu = {mu:.3g} kg" if p.transient else "")
            add(f"{name} (Ks = {ks:.4g} N/m, D = {damping:.4g} N s/m) against the lightest contact ({where}, "
                f"{mass})", math.sqrt(ks / mu), damping / mu)
    return out


def segment_ends(data: mujoco.MjData, geom: int, half_len: float) -> list[np.ndarray]:
    """Where the lightest contact of a round arm geom is: the two ends of its axis segment (a capsule's,
    half length half_len [m] along its z axis; a sphere's centre). A frictionless contact's normal passes
    through that segment (sim/contact.contact_normal: MuJoCo's witness direction), so a contact point's
    speed along its normal is that of its foot on the segment; the point's Jacobian there is affine in the
    position s along it, and 1/m_eff = n^T J M^-1 J^T n, a convex quadratic in s (and its largest value over
    n, the largest eigenvalue, convex too), is largest at an end."""
    centre = data.geom_xpos[geom].copy()
    if half_len <= 0.0:
        return [centre]
    axis = data.geom_xmat[geom].reshape(3, 3)[:, 2]
    return [centre - half_len * axis, centre + half_len * axis]


def damping_rate(b: float, link: float, kd: float, ds: float) -> float:
    """The largest damping rate [1/s] of rotor (inertia b, PD damping kd to ground) and link (inertia
    link) coupled by a damper ds: the largest eigenvalue of M^-1 C, C = [[kd + ds, -ds], [-ds, ds]],
    M = diag(b, link). Explicit Euler on the velocities is stable for rate dt < 2."""
    tr = (kd + ds) / b + ds / link
    det = kd * ds / (b * link)
    return tr / 2 + math.sqrt(max(tr * tr / 4 - det, 0.0))


def check(scenario) -> list[dict]:
    """Refuse a scenario with an unstable mode (ConfigError naming it and the largest stable timestep);
    log a warning for modes resolved too coarsely for accuracy. Returns the modes."""
    found = modes(scenario)
    worst = max(found, key=lambda x: x["omega_dt"], default=None)
    if worst and worst["omega_dt"] >= STABLE:
        raise ConfigError(
            f"timestep: {scenario.cfg.timestep} s is too large for the {worst['mode']}: omega = "
            f"{worst['omega_rad_s']:.4g} rad/s, damping rate c = {worst['damping_rate_1_s']:.4g} 1/s: stable only "
            f"while omega^2 dt^2 + 2 c dt < 4, i.e. dt < {worst['max_stable_dt_s']:.3g} s (stability number "
            f"{worst['omega_dt']:.3g} >= {STABLE}). "
            f"Use timestep <= {worst['max_stable_dt_s']:.3g} s (about {worst['max_stable_dt_s'] / 4:.2g} s for "
            "accuracy), or lower that stiffness, damping or gain (or pass --force to run it anyway)")
    for mode in found:
        if mode["omega_dt"] > ACCURATE:
            log.warning("%s: stability number %s > %g, integrated coarsely; timestep <= %.3g s would resolve it",
                        mode["mode"], beside(mode["omega_dt"], ACCURATE), ACCURATE,
                        mode["max_stable_dt_s"] * ACCURATE / STABLE)
    return found


def runaway(scenario, rec, step: int) -> list[dict]:
    """What ran away before `step`, in the order it did, read from the recording: per joint the first
    step at which its link or its rotor ran faster than the robot's rated speed (what no real arm
    does; the loop's MAX_SPEED for a robot without ratings), and, with a virtual joint, at which its
    deflection passed the one where the spring's torque K(d) d is largest (beyond it the torque falls
    as the deflection grows: the spring lets the link go). Each: {joint, what, step, t_s, value, limit,
    unit, bound}."""
    plant, cfg = scenario.plant, scenario.cfg
    names, n, end = plant.joint_names, plant.n, min(step + 1, rec.length)
    rated = robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site).speed_limit
    bound = "its rated" if rated is not None else "the loop's limit"
    rated = np.full(n, MAX_SPEED) if rated is None else np.asarray(rated, float)
    watched = [("link speed", rec["qd"][:end], rated, "rad/s"), ("rotor speed", rec["theta_dot"][:end], rated, "rad/s")]
    if scenario.joint.flexible:
        watched.append(("deflection", rec["deflection"][:end], scenario.joint.capacity_deflection(), "rad"))
    events = []
    for what, values, limit, unit in watched:
        if what == "rotor speed" and not scenario.joint.flexible:
            continue  # case A has no rotor of its own: the recorded rotor is the link
        for j in range(n):
            over = np.flatnonzero(~(np.abs(values[:, j]) <= limit[j]))  # NaN counts as over
            if over.size:
                k = int(over[0])
                events.append({"joint": names[j], "what": what, "step": k, "t_s": k * cfg.timestep,
                               "value": float(values[k, j]), "limit": float(limit[j]), "unit": unit, "bound": bound})
    return sorted(events, key=lambda e: (e["step"], e["what"] != "link speed"))


def diagnose(scenario, rec, step: int) -> str:
    """Which joint ran away first at the failure at `step` (from the recording), what drove it, and
    only the remedies that would change the outcome: a timestep only if an explicit mode is unstable
    at the run's timestep (at the start or where the runaway began); otherwise what the runaway
    itself shows (a virtual spring that let go, a link left without its motor's inertia)."""
    plant, dt = scenario.plant, scenario.cfg.timestep
    d, names, rotor = plant.data, plant.joint_names, scenario.components.spring[1]
    parts = []
    checks = (("link speed", d.qvel[plant.dof_idx], MAX_SPEED), ("link acceleration", d.qacc[plant.dof_idx], MAX_QACC),
              ("rotor speed", rotor.theta_dot, MAX_SPEED))
    for label, vals, limit in checks:
        bad = [j for j in range(plant.n) if not abs(vals[j]) < limit]
        if bad:
            parts.append(f"{label} of {', '.join(names[j] for j in bad)} = {', '.join(f'{vals[j]:.3g}' for j in bad)}")
    force = rec.data["contact_force_norm"][step, 0]
    if not np.isfinite(force):
        parts.append(f"contact force {force}")
    what = "; ".join(parts) or "a non-finite state"
    head = f"the simulation became unstable at t = {step * dt:.4f} s (step {step}): {what}."
    events = runaway(scenario, rec, step)
    first = events[0] if events else None
    story, touched = "", np.zeros(0, int)
    if first is not None:
        touched = np.flatnonzero(np.asarray(rec["contact_force_norm"][: first["step"] + 1]) > 0)
        when = (f", {first['t_s'] - touched[0] * dt:.3g} s after the arm first touched {_part_names(scenario)} "
                f"(t = {touched[0] * dt:.4g} s)") if touched.size else ", in free motion (no contact before it)"
        story = f" It began at {first['joint']}: {_event(first)} at t = {first['t_s']:.4g} s{when}."
        later = events[1:5]  # each joint's first crossing of each bound, in time order
        if later:
            story += " Then " + "; ".join(f"{e['joint']}: {_event(e)} at {e['t_s']:.4g} s" for e in later) + "."
    # A numerical instability only if a mode is unstable at this timestep, at the start or where it began.
    onset = first["step"] if first is not None else step
    found = [(mo, "the start") for mo in modes(scenario)]
    found += [(mo, f"t = {onset * dt:.4g} s") for mo in modes(scenario, rec["q"][onset])]
    worst, where = max(found, key=lambda x: x[0]["omega_dt"], default=(None, ""))
    if worst is not None and worst["omega_dt"] >= STABLE:
        return (f"{head}{story} Probable cause: the {worst['mode']} is numerically unstable at this timestep "
                f"(stability number {worst['omega_dt']:.3g} >= {STABLE} at {where}). Remedy: timestep <= "
                f"{worst['max_stable_dt_s']:.3g} s (now {dt:g} s), or a softer spring, wall or gain.")
    cause = ""
    if worst is not None:
        cause = (f" Not a timestep problem: every explicit mode is stable at dt = {dt:g} s (largest stability number "
                 f"{worst['omega_dt']:.3g} < {STABLE}, the {worst['mode']}, at {where}); a smaller timestep integrates "
                 "the same runaway.")
    return head + story + cause + _physical_remedy(scenario, events, bool(touched.size))


def _part_names(scenario) -> str:
    """The body parts, as a reader knows them: 'the hand (the wall)', or the [[body]] tables' names."""
    parts = scenario.wall.parts
    if not parts:
        return "the wall"
    return ", ".join(f"the {p.cfg.body_region.replace('_', ' ')} ({p.name})" for p in parts)


def _event(e: dict) -> str:
    if e["what"] == "deflection":
        return (f"its virtual spring let go (deflection {e['value']:.3g} rad past {e['limit']:.3g} rad, where its "
                "torque K(d) d is largest)")
    return f"{e['what']} {e['value']:.3g} {e['unit']}, over {e['bound']} {e['limit']:.3g}"


def _physical_remedy(scenario, events: list[dict], after_contact: bool) -> str:
    """What the runaway shows and what would change it; nothing for a runaway without a known cure."""
    if not events or not scenario.joint.flexible:
        return ""
    names = scenario.plant.joint_names
    light = [e["joint"] for e in events if e["what"] != "rotor speed" and
             scenario.armature[names.index(e["joint"])] <= 0]
    light = list(dict.fromkeys(light))
    if scenario.cfg.armature_behind_spring and light:
        which = "every link" if len(light) == len(names) else f"the links of {', '.join(light)}"
        return (f" Probable cause: case B moves every motor's inertia behind the virtual spring (Eq. 8-9), which "
                f"leaves {which} with no armature (robot.link_armature = 0): "
                + ("the contact knocks" if after_contact else "the motion drives")
                + " those light links to speeds the spring cannot hold. Remedy: keep the motor inertia on "
                "the links (case = \"B-physical\", what a geared arm has, or robot.link_armature > 0 on those joints).")
    return ""

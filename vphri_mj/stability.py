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
wall against the lightest part of the arm that can touch it (omega^2 = Ks / m_eff, c = D / m_eff).
The estimates are linear and taken at the start configuration.
"""

from __future__ import annotations

import logging
import math

import mujoco
import numpy as np

from .errors import ConfigError
from .loop import MAX_QACC, MAX_SPEED  # the loop's own limits: what made it stop

log = logging.getLogger(__name__)

ACCURATE, STABLE = 0.5, 2.0


def largest_stable_dt(omega: float, rate: float = 0.0) -> float:
    """The largest timestep [s] at which symplectic Euler keeps x'' = -omega^2 x - rate x' bounded:
    the root of omega^2 dt^2 + 2 rate dt = 4 (2 / omega undamped, 2 / rate without a spring)."""
    if omega > 0:
        return (-rate + math.sqrt(rate * rate + 4.0 * omega * omega)) / (omega * omega)
    return STABLE / rate


def modes(scenario) -> list[dict]:
    """Each explicit mode: what it is, its omega [rad/s], omega dt, and the largest stable dt [s]."""
    cfg, plant, joint = scenario.cfg, scenario.plant, scenario.joint
    m, d = plant.model, mujoco.MjData(plant.model)
    d.qpos[plant.qpos_idx] = cfg.trajectory.q0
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
        for g in scenario.wall.arm_geoms:
            mujoco.mj_jac(m, d, jacp, None, d.geom_xpos[g], m.geom_bodyid[g])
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
            log.warning("%s: stability number %.2f > %.1f, integrated coarsely; timestep <= %.3g s would resolve it",
                        mode["mode"], mode["omega_dt"], ACCURATE, mode["max_stable_dt_s"] * ACCURATE / STABLE)
    return found


def diagnose(scenario, rec, step: int) -> str:
    """Which joint or contact exploded at `step`, and the probable cause with a remedy."""
    plant = scenario.plant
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
    worst = max(modes(scenario), key=lambda x: x["omega_dt"], default=None)
    cause = ""
    if worst is not None:
        cause = (f" Probable cause: the {worst['mode']} (omega dt = {worst['omega_dt']:.3g}; stable below 2). "
                 f"Remedy: timestep <= {worst['max_stable_dt_s']:.3g} s, or a softer spring, wall or gain.")
    return f"the simulation became unstable at t = {step * scenario.cfg.timestep:.4f} s (step {step}): {what}.{cause}"

"""The scenario's own robot in ISO/TS 15066's power-and-force-limiting formula, and a run's TCP speeds.

The formula's robot (``robot_mass``): M, the robot's moving mass, is the mass of the model's bodies
that move with a joint less what the arm carries beyond its flange; the payload m_L is that carried
mass (vphri_mj.robots.derive.carried_mass: the bodies below the flange site's body that are not robot links)
plus ``[robot] payload_kg`` (a mass the model does not hold: the formula carries it, the simulation
does not); m_R = M/2 + m_L (iso.robot_reduced_mass). Every output that evaluates the formula (the
summary, the envelope, the risk map, scripts/pfl_comparison.py) takes these from here.

A program's set_payload is a body on the flange (run.scene), so it counts in m_L as carried, with the mass the
program had set when the contact began (``program_payload_at``: its set_payload lines in time, as sim.payload
carries them): a body part's formula speeds with the payload at its first contact, the run's payload keys with
the one at the run's first contact (the heaviest without a contact); its set_tcp moves the point whose speed is
reported from the flange site to the TCP.

The TCP speeds (``tcp_speeds``) are the flange site's speed |J_site(q) qd| [mm/s], computed after the
run from the recorded joint angles and speeds (forward kinematics of the robot's own model: exact for
the recorded state, no finite difference): at the first contact (of the run, and of each body part)
and its peak over the run. The speed at the contact is the one a safe speed is reported in: it is the
speed at which the arm met the body part (what the collision's force depends on, and the speed the
formula's v stands for), in the unit a robot's TCP speed is set in; the peak over the run is what a
TCP speed limit would have to allow for the run to go as it went (a reaction's retreat included).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from ..human import iso
from ..robots.derive import payload
from ..robots.kinematics import kinematics
from ..robots.program.task import flange_point
from ..robots.registry import robot
from ..robots.task import task_payload, task_payloads, task_tcp
from ..sim.mjc import address
from ..sim.payload import EPS as PAYLOAD_EPS
from ..sim.peak import peak_speed, reach_bounds
from ..sim.speeds import site_speeds
from .contact_pressure import pressure_speed


@dataclass(frozen=True)
class RobotMass:
    """The robot of a scenario as the PFL formula takes it."""

    robot: str  # its name (vphri robots; a file's stem)
    moving_mass_kg: float  # M: the moving bodies without what is carried beyond the flange [kg]
    carried_kg: float  # the model's bodies beyond the flange [kg]
    configured_payload_kg: float  # robot.payload_kg: carried, not in the model [kg]

    @property
    def payload_kg(self) -> float:
        """m_L [kg]: the carried bodies and the configured payload."""
        return self.carried_kg + self.configured_payload_kg

    @property
    def reduced_mass_kg(self) -> float:
        """m_R = M/2 + m_L [kg]."""
        return iso.robot_reduced_mass(self.moving_mass_kg, self.payload_kg)

    def pfl_speed(self, region: str, mount: str) -> float:
        """The formula's speed [m/s] for a body region held as `mount`, like with like (iso.pfl_speed_for_mount)."""
        return iso.pfl_speed_for_mount(region, mount, self.moving_mass_kg, self.payload_kg)

    def pfl_speed_two_body(self, region: str, mount: str) -> float:
        """The standard's formula as written, two-body mu whatever the mount (iso.pfl_speed_two_body) [m/s]."""
        return iso.pfl_speed_two_body(region, mount, self.moving_mass_kg, self.payload_kg)


def _robot(cfg):
    return robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit)


def robot_mass(cfg, program_payload_kg: float | None = None) -> RobotMass:
    """The formula's robot of scenario `cfg` (module docstring), carrying `program_payload_kg` of a program's
    set_payload (None: its heaviest); a ConfigError for a robot that cannot load."""
    r = _robot(cfg)
    arm, carried = payload(r)
    if program_payload_kg is None:
        program_payload_kg = task_payload(getattr(cfg, "task", None))[0]
    carried += program_payload_kg  # a program's set_payload: a body on the flange (run.scene)
    return RobotMass(r.name, arm, carried, float(cfg.robot.payload_kg))


def row_at(t: np.ndarray, time: float) -> int:
    """The first recorded row at or after `time` [s] (within round-off), the last row past the recording's end."""
    return min(int(np.searchsorted(t, time - 1e-12)), t.size - 1)


def payload_changes(cfg) -> tuple:
    """Scenario `cfg`'s program payload in time (robots.task.task_payloads: (from [s], m [kg], cog [m]) per change);
    () for waypoints, a program that sets none, and a scenario without a task."""
    task = getattr(cfg, "task", None)
    return task_payloads(task, _robot(cfg), cfg.timestep) if task is not None else ()


def program_payload_at(schedule: tuple, rec, t_run: float | None) -> float | None:
    """The mass [kg] a program's set_payload lines (`schedule`: payload_changes) had put on the flange at the
    run's time `t_run` [s] (as sim.payload carries it: the payload in force at the previous step's interpolation
    time); None for a task without a payload schedule or without a time."""
    if not schedule or t_run is None or not rec["t"].size:
        return None
    k = row_at(np.asarray(rec["t"]), t_run)
    t_interp = float(np.asarray(rec["t_interp"])[k - 1]) if k > 0 else 0.0
    return float([m for start, m, _ in schedule if start <= t_interp + PAYLOAD_EPS][-1])


def flange_model(cfg):
    """(model, Kinematics) whose site is the TCP whose speed is reported (the flange site, or a program's set_tcp
    on a copy); None for a robot without a flange site."""
    r = _robot(cfg)
    if r.flange_site is None:
        return None
    kin = kinematics(r)
    model = kin.model
    tcp = task_tcp(getattr(cfg, "task", None))
    if tcp is not None:  # a program's set_tcp: the speed of its TCP (the flange site moved there, on a copy)
        model = copy.deepcopy(model)
        model.site_pos[kin.site] = flange_point(r, tcp.position)[1]
        model.site_sameframe[kin.site] = 0  # its frame no longer its body's (MuJoCo would not read site_pos)
    return model, kin


def speeds_of(model, kin, q: np.ndarray, qd: np.ndarray):
    """rows -> |J_site(q[rows]) qd[rows]| by the compiled loop (site_speeds), on one MjData."""
    data = mujoco.MjData(model)
    args = (address(model), address(data), data.qpos, np.asarray(kin.qpos_idx, np.int64),
            np.asarray(kin.dof_idx, np.int64), int(model.site_bodyid[kin.site]), data.site_xpos, int(kin.site))
    jac, point = np.zeros((3, model.nv)), np.zeros(3)

    def speeds(rows) -> np.ndarray:
        out = np.empty(len(rows))
        site_speeds(*args, np.ascontiguousarray(q[rows]), np.ascontiguousarray(qd[rows]), jac, point, out)
        return out

    return speeds


def flange_speeds(cfg, q: np.ndarray, qd: np.ndarray) -> np.ndarray | None:
    """|J_site(q) qd| of the flange site [m/s] for each row of joint angles q and speeds qd (rows, n),
    in the robot's joint order; None for a robot without a flange site. The Jacobian is mj_jacSite's
    (mj_jac at the site's position, after mj_kinematics and mj_comPos), evaluated by a compiled loop
    over the rows (site_speeds): in Python the same loop cost half as much as the run it reads."""
    found = flange_model(cfg)
    if found is None:
        return None
    model, kin = found
    q = np.ascontiguousarray(q, dtype=float).reshape(-1, len(kin.qpos_idx))
    qd = np.ascontiguousarray(qd, dtype=float).reshape(q.shape)
    return speeds_of(model, kin, q, qd)(np.arange(q.shape[0]))


def _mm(v) -> float | None:
    return None if v is None else round(1000.0 * float(v), 3)  # [mm/s], to the um/s


def tcp_speeds(cfg, rec, parts: list[dict]) -> tuple[dict, list[float | None]]:
    """({tcp_speed_at_contact_mm_s, peak_tcp_speed_mm_s} of the run, each part's TCP speed at its first
    contact [mm/s]); None where there is no contact or no flange site. The speed is computed at the rows these
    read and, for the peak, at the rows that could hold it (sim.peak.peak_speed: the same value as the
    maximum over every row's flange_speeds, bit for bit)."""
    found = flange_model(cfg) if rec["t"].size else None
    if found is None:
        return {"tcp_speed_at_contact_mm_s": None, "peak_tcp_speed_mm_s": None}, [None] * len(parts)
    model, kin = found
    n = len(kin.qpos_idx)
    q = np.ascontiguousarray(rec["q"], dtype=float).reshape(-1, n)
    qd = np.ascontiguousarray(rec["qd"], dtype=float).reshape(q.shape)
    speeds = speeds_of(model, kin, q, qd)
    t = np.asarray(rec["t"])
    touching = np.flatnonzero(np.asarray(rec["n_contacts"]) > 0)
    rows = [row_at(t, p["first_contact_time_s"]) if p.get("first_contact_time_s") is not None else None
            for p in parts]
    wanted = ([int(touching[0])] if touching.size else []) + [k for k in rows if k is not None]
    at_row = dict(zip(wanted, speeds(np.array(wanted, np.int64)).tolist(), strict=True)) if wanted else {}
    peak = peak_speed(speeds, q, qd, reach_bounds(model, kin.joint_ids, kin.site))
    run = {"tcp_speed_at_contact_mm_s": _mm(at_row[int(touching[0])]) if touching.size else None,
           "peak_tcp_speed_mm_s": _mm(peak)}
    return run, [None if k is None else _mm(at_row[k]) for k in rows]


def summary(cfg, rec, parts: list[dict], pressure: dict | None = None) -> dict:
    """The summary keys of the robot's PFL formula and the TCP speeds: robot, robot_moving_mass_kg,
    payload_kg (and its two shares), iso_robot_reduced_mass_kg, tcp_speed_at_contact_mm_s,
    peak_tcp_speed_mm_s, and body_parts: `parts` with each part's pfl_speed_m_s (the formula for its
    region and mount, like with like: a clamped part with mu = m_R, iso.pfl_speed_for_mount; 0 for a free
    skull or face, iso.forbidden), pfl_speed_two_body_m_s (the standard's two-body mu whatever the mount,
    iso.pfl_speed_two_body: for comparison), pfl_contact (which limit
    that is, iso.pfl_contact: "none permitted" for those) and tcp_speed_at_contact_mm_s;
    with `pressure` (analysis.contact_pressure.series) also the pressure speed of the surface that touched
    (analysis.contact_pressure.pressure_speed: pfl_pressure_speed_m_s, pfl_safe_speed_m_s, pfl_speed_governed_by)."""
    run, at = tcp_speeds(cfg, rec, parts)
    touching = np.flatnonzero(np.asarray(rec["n_contacts"]) > 0) if rec["t"].size else np.zeros(0, int)
    schedule = payload_changes(cfg)  # planned once: the run's payload and each part's are read from it
    m = robot_mass(cfg, program_payload_at(schedule, rec, float(rec["t"][touching[0]]) if touching.size else None))
    masses = [robot_mass(cfg, program_payload_at(schedule, rec, p.get("first_contact_time_s"))) for p in parts]
    scheduled = bool(schedule) if parts else False
    extra = [pressure_speed(pressure[p["name"]], p["body_region"], p["mount"], mp.moving_mass_kg, mp.payload_kg)
             if pressure and p["name"] in pressure else {} for p, mp in zip(parts, masses, strict=True)]
    return {"robot": m.robot, "robot_moving_mass_kg": round(m.moving_mass_kg, 6), "payload_kg": round(m.payload_kg, 6),
            "payload_in_model_kg": round(m.carried_kg, 6), "payload_configured_kg": m.configured_payload_kg,
            "iso_robot_reduced_mass_kg": round(m.reduced_mass_kg, 6), **run,
            "body_parts": [{**p, "pfl_speed_m_s": mp.pfl_speed(p["body_region"], p["mount"]),
                            "pfl_speed_two_body_m_s": mp.pfl_speed_two_body(p["body_region"], p["mount"]),
                            "pfl_contact": iso.pfl_contact(p["body_region"], p["mount"]),
                            "tcp_speed_at_contact_mm_s": v, **({"payload_kg": round(mp.payload_kg, 6)} if scheduled
                                                               else {}), **x}
                           for p, v, x, mp in zip(parts, at, extra, masses, strict=True)]}

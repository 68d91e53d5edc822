"""The robot's safety system of a run: sim/safety.py's component built from the scenario's resolved [safety]."""

from __future__ import annotations

import mujoco
import numpy as np

from ..robots.registry import robot
from ..robots.safety import brakes
from ..scenario.safety import threshold
from ..sim import safety
from ..sim.codes import SafetyFunction as F
from ..sim.plant import Plant


def component(plant: Plant, cfg) -> tuple:
    """(params, state) of the safety system of the resolved scenario `cfg` on `plant`; the disabled component
    when [safety] is off or `cfg` is None (an open-loop run). The stopping predictions use the brake given, on
    the calibration's inertia and gravity torque (robots/safety.py); the brake holds a joint at rest up to twice
    its motor's torque limit (assumed: a holding brake rated above the drive's peak torque)."""
    if cfg is None or not cfg.safety.enabled:
        return safety.disabled(plant.n, plant.model.nv)
    s, dt = cfg.safety, cfg.timestep
    limits = np.full(8, np.inf)
    limits[F.TCP_SPEED] = threshold(s.tcp_speed_limit_mm_s, s.tcp_speed_tolerance_mm_s, 1e-3)
    limits[F.TCP_FORCE] = threshold(s.tcp_force_limit_N, s.tcp_force_tolerance_N, 1.0)
    limits[F.MOMENTUM] = threshold(s.momentum_limit_kg_m_s, s.momentum_tolerance_kg_m_s, 1.0)
    limits[F.POWER] = threshold(s.power_limit_W, s.power_tolerance_W, 1.0)
    limits[F.STOPPING_TIME] = threshold(s.stopping_time_limit_ms, s.stopping_time_tolerance_ms, 1e-3)
    limits[F.STOPPING_DISTANCE] = threshold(s.stopping_distance_limit_mm, s.stopping_distance_tolerance_mm, 1e-3)
    delays = np.zeros(8, np.int64)
    for code, key in zip((F.JOINT_SPEED, F.TCP_SPEED, F.TCP_FORCE, F.MOMENTUM, F.POWER, F.STOPPING_TIME,
                          F.STOPPING_DISTANCE), s.delays(), strict=True):
        delays[code] = int(round(getattr(s, key) * 1e-3 / dt))
    joint_speed = np.radians(np.asarray(s.joint_speed_limit_deg_s, float) + s.joint_speed_tolerance_deg_s)
    calibration = brakes(cfg.robot.model, tuple(cfg.robot.joints), cfg.robot.flange_site,
                         float(_rated_payload(cfg)))
    torque, damping = np.asarray(s.brake_torque_Nm, float), np.asarray(s.brake_damping_Nm_s_per_rad, float)
    inertia, gravity = np.asarray(calibration.inertia), np.asarray(calibration.gravity_Nm)
    site = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SITE, cfg.robot.flange_site)
    return safety.build(plant.model, plant.data, plant.dof_idx, site, joint_speed, limits, delays, s.stop_category,
                        cfg.robot.payload_kg, torque, damping, damping / inertia,
                        np.maximum(torque - gravity, 0.0) / inertia, np.asarray(s.controlled_stop_deceleration_rad_s2),
                        dt, hold_torque=2.0 * plant.torque_limit, **govern_targets(s, plant.n))


def govern_targets(s, n: int) -> dict:
    """The path control's targets (sim/pathcontrol.py) of the resolved [safety] `s`: each governed limit times
    path_control_fraction, in SI units, inf for a function not governed (or its limit "off")."""
    joint, limits = np.full(n, np.inf), np.full(3, np.inf)
    on = set(s.path_control_functions) if s.path_control else set()
    x = s.path_control_fraction
    if "joint_speed" in on:
        joint = x * np.radians(np.asarray(s.joint_speed_limit_deg_s, float))
    for i, (name, key) in enumerate((("tcp_speed", "tcp_speed_limit_mm_s"), ("stopping_time", "stopping_time_limit_ms"),
                                     ("stopping_distance", "stopping_distance_limit_mm"))):
        if name in on:
            limits[i] = threshold(getattr(s, key), 0.0, 1e-3 * x)
    return {"govern_joint": joint, "govern_limits": limits}


def _rated_payload(cfg) -> float:
    """The payload the brake is calibrated with: the robot's rated one (its datasheet's; 0 for a user's MJCF)."""
    return robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site).payload_kg or 0.0

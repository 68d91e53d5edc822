"""The scenario's [safety] table: the robot's own safety system as its controller holds it (sim/safety.py runs it;
robots/safety.py gives each robot's factory defaults). scenario.config re-exports it.

``enabled = false`` (the default, and the paper's idealised setting) runs the arm without one. A limit is a
number or "off"; an unset limit is the robot's factory default, filled in by resolve when enabled. The
tolerances are the UR manuals' published ones (UR5e user manual, "Configurable Safety Functions"; UR5/CB3 user
manual v3.1, 5.1), the detection delays the CB3's worst-case detection times (UR5/CB3 user manual v3.1, 5.1:
250 ms for joint speed, TCP speed, TCP force, momentum and power; the stopping time and distance functions,
e-Series only, assumed the same). A function trips beyond limit + tolerance, and its stop is issued its delay
later.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError
from ..robots.motion import flange_path, reference, segments
from ..robots.safety import brakes, factory_limits, model_defaults
from ..sim.pathcontrol import DEADBAND
from .fields import number, param, vector

#: The stop categories (IEC 60204-1): 0, power removed at once (brakes); 1, a controlled stop, then power
#: removed; 2, a controlled stop with power kept.
STOP_CATEGORIES = (0, 1, 2)
#: The limits that may be "off", with their units (the key's suffix).
LIMITS = ("tcp_speed_limit_mm_s", "tcp_force_limit_N", "momentum_limit_kg_m_s", "power_limit_W",
          "stopping_time_limit_ms", "stopping_distance_limit_mm")
OFF = "off"
#: The functions the controller's path control may keep by slowing the motion (sim/pathcontrol.py), and those it
#: keeps by default: the TCP speed (UR3/CB3 user manual v3.10, 2.3: path control "decreases speed" before a
#: limit; UR5/CB3 user manual v3.4.5, 10.4) and the e-Series's stopping time and distance ("dynamically reduce the
#: speed", the e-Series user manuals' "Configurable Safety Functions"). The joint speed (UR5/CB3 v3.4.5, 10.11:
#: "automatically adjusted") is available, not default: a task's timing already keeps each joint within its
#: rated speed, the factory joint speed limit.
PATH_CONTROL = ("joint_speed", "tcp_speed", "stopping_time", "stopping_distance")
PATH_CONTROL_DEFAULT = ("tcp_speed", "stopping_time", "stopping_distance")


def _limit(where: str, value):
    if value is None or value == OFF:
        return value
    if isinstance(value, str):
        raise ConfigError(f"{where}: expected a number > 0 or \"off\", got {value!r}")
    return number(where, value, lo=0.0, lo_open=True)


@dataclass(frozen=True)
class SafetyConfig:
    """The robot's safety system (sim/safety.py): its limits, tolerances, detection delays and stop."""

    enabled: bool = param(False, doc="the robot's safety system on; false: the paper's idealised arm, without one")
    stop_category: int = param(
        0, doc="a violation's stop: 0 (power off, brakes), 1 (controlled, then brakes), 2 (held)")
    joint_speed_limit_deg_s: tuple[float, ...] | float | None = param(
        None, unit="deg/s", doc="per joint or one [deg/s]; unset: the robot's")
    tcp_speed_limit_mm_s: float | str | None = param(
        None, unit="mm/s", doc="at the flange [mm/s] or \"off\"; unset: the robot's")
    tcp_force_limit_N: float | str | None = param(
        None, unit="N", doc="the estimate's force at the flange [N] or \"off\"")
    momentum_limit_kg_m_s: float | str | None = param(
        None, unit="kg m/s", doc="sum of the links' m |v| and the payload's [kg m/s] or \"off\"")
    power_limit_W: float | str | None = param(None, unit="W", doc="power delivered to the environment [W] or \"off\"")
    stopping_time_limit_ms: float | str | None = param(
        None, unit="ms", doc="the stop's predicted duration [ms] or \"off\"")
    stopping_distance_limit_mm: float | str | None = param(
        None, unit="mm", doc="the flange's predicted stopping travel [mm] or \"off\"")
    path_control: bool = param(
        True, doc="the controller slows the motion along its path to keep the governed limits (UR's path control)")
    path_control_functions: tuple[str, ...] = param(
        PATH_CONTROL_DEFAULT, doc="the limits it keeps: any of joint_speed, tcp_speed, stopping_time, "
        "stopping_distance [-]")
    path_control_fraction: float = param(
        1.0, unit="1", doc="the fraction of each governed limit the commanded motion is kept at [1]")
    joint_speed_tolerance_deg_s: float = param(1.15, unit="deg/s", doc="the joint speed function's tolerance [deg/s]")
    tcp_speed_tolerance_mm_s: float = param(50.0, unit="mm/s", doc="the TCP speed function's tolerance [mm/s]")
    tcp_force_tolerance_N: float = param(25.0, unit="N", doc="the TCP force function's tolerance [N]")
    momentum_tolerance_kg_m_s: float = param(3.0, unit="kg m/s", doc="the momentum function's tolerance [kg m/s]")
    power_tolerance_W: float = param(10.0, unit="W", doc="the power function's tolerance [W]")
    stopping_time_tolerance_ms: float = param(50.0, unit="ms", doc="the stopping time function's tolerance [ms]")
    stopping_distance_tolerance_mm: float = param(
        40.0, unit="mm", doc="the stopping distance function's tolerance [mm]")
    joint_speed_delay_ms: float = param(250.0, unit="ms", doc="the joint speed function's detection delay [ms]")
    tcp_speed_delay_ms: float = param(250.0, unit="ms", doc="the TCP speed function's detection delay [ms]")
    tcp_force_delay_ms: float = param(250.0, unit="ms", doc="the TCP force function's detection delay [ms]")
    momentum_delay_ms: float = param(250.0, unit="ms", doc="the momentum function's detection delay [ms]")
    power_delay_ms: float = param(250.0, unit="ms", doc="the power function's detection delay [ms]")
    stopping_time_delay_ms: float = param(
        250.0, unit="ms", doc="the stopping time function's detection delay [ms] (assumed: the CB3's speed functions')")
    stopping_distance_delay_ms: float = param(
        250.0, unit="ms", doc="the stopping distance function's detection delay [ms] (assumed)")
    controlled_stop_deceleration_rad_s2: tuple[float, ...] | float | None = param(
        None, unit="rad/s^2", doc="Category 1 and 2 stops' deceleration per joint [rad/s^2]; unset: the robot's")
    brake_torque_Nm: tuple[float, ...] | float | None = param(
        None, unit="Nm", doc="Category 0's Coulomb brake per joint [Nm]; unset: calibrated")
    brake_damping_Nm_s_per_rad: tuple[float, ...] | float | None = param(
        None, unit="Nm s/rad", doc="Category 0's dynamic braking per joint [Nm s/rad]; unset: calibrated")

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"safety.enabled: expected true or false, got {self.enabled!r}")
        if isinstance(self.stop_category, bool) or self.stop_category not in STOP_CATEGORIES:
            raise ConfigError(f"safety.stop_category: expected 0, 1 or 2 (IEC 60204-1: 0 power off and brakes, 1 a "
                              f"controlled stop then brakes, 2 a controlled stop held under power), got "
                              f"{self.stop_category!r}")
        if not isinstance(self.path_control, bool):
            raise ConfigError(f"safety.path_control: expected true or false, got {self.path_control!r}")
        funcs = self.path_control_functions
        if isinstance(funcs, str) or not all(isinstance(f, str) for f in funcs) or len(set(funcs)) != len(funcs):
            raise ConfigError(f"safety.path_control_functions: expected a list of distinct names, got {funcs!r}")
        for f in funcs:
            if f not in PATH_CONTROL:
                raise ConfigError(f"safety.path_control_functions: {f!r} is no function the path control keeps "
                                  f"(allowed: {', '.join(PATH_CONTROL)})")
        object.__setattr__(self, "path_control_functions", tuple(funcs))
        object.__setattr__(self, "path_control_fraction", number("safety.path_control_fraction",
                                                                 self.path_control_fraction, lo=0.0, hi=1.0,
                                                                 lo_open=True))
        if self.joint_speed_limit_deg_s is not None:
            object.__setattr__(self, "joint_speed_limit_deg_s", vector("safety.joint_speed_limit_deg_s",
                                                                     self.joint_speed_limit_deg_s, positive=True))
        for key in LIMITS:
            object.__setattr__(self, key, _limit(f"safety.{key}", getattr(self, key)))
        for key in ("joint_speed_tolerance_deg_s", "tcp_speed_tolerance_mm_s", "tcp_force_tolerance_N",
                    "momentum_tolerance_kg_m_s", "power_tolerance_W", "stopping_time_tolerance_ms",
                    "stopping_distance_tolerance_mm"):
            object.__setattr__(self, key, number(f"safety.{key}", getattr(self, key), lo=0.0))
        for key in self.delays():
            object.__setattr__(self, key, number(f"safety.{key}", getattr(self, key), lo=0.0, hi=10000.0))
        for key in ("controlled_stop_deceleration_rad_s2", "brake_torque_Nm", "brake_damping_Nm_s_per_rad"):
            value = getattr(self, key)
            if value is not None:
                damping = key == "brake_damping_Nm_s_per_rad"
                object.__setattr__(self, key, vector(f"safety.{key}", value, positive=not damping, nonneg=True))

    @staticmethod
    def delays() -> tuple[str, ...]:
        return ("joint_speed_delay_ms", "tcp_speed_delay_ms", "tcp_force_delay_ms", "momentum_delay_ms",
                "power_delay_ms", "stopping_time_delay_ms", "stopping_distance_delay_ms")

    def unset(self) -> list[str]:
        """The keys still unset (resolve fills them from the robot's defaults)."""
        keys = ("joint_speed_limit_deg_s", *LIMITS, "controlled_stop_deceleration_rad_s2", "brake_torque_Nm",
                "brake_damping_Nm_s_per_rad")
        return [k for k in keys if getattr(self, k) is None]


def threshold(value, tolerance: float, scale: float) -> float:
    """A limit + tolerance in SI units (`scale` per unit of the key), inf for "off"."""
    return math.inf if value == OFF else (float(value) + tolerance) * scale


#: The sampling of the unslowed path for slowed_end [s].
END_SAMPLE_S = 0.005
#: slowed_end's results by (task, trajectory, robot, safety): a study resolves the same motion for many body parts.
ENDS: dict = {}


def slowed_end(cfg, safety: SafetyConfig) -> float:
    """The end of `cfg`'s task [s of run time] under the path control of the resolved `safety`: the unslowed path
    sampled every END_SAMPLE_S, its flange speed (forward kinematics) and joint speeds at full speed, the override
    s = min(1, target / speed) of the governed TCP and joint speed targets, the end the integral of dt / s. The
    task's own end, exactly, when nothing is slowed. The stopping time and distance targets are not estimated
    (docs/design-notes.md, "The path control")."""
    end = float(segments(cfg).t_final)
    on = set(safety.path_control_functions) if safety.enabled and safety.path_control else set()
    x = safety.path_control_fraction
    tcp = threshold(safety.tcp_speed_limit_mm_s, 0.0, 1e-3 * x) if "tcp_speed" in on else math.inf
    if tcp == math.inf and "joint_speed" not in on:
        return end
    key = (cfg.task, cfg.trajectory, cfg.robot, safety)
    if key not in ENDS:
        if len(ENDS) > 4096:
            ENDS.clear()
        ENDS[key] = estimate(cfg, safety, end, on, tcp)
    return ENDS[key]


def estimate(cfg, safety: SafetyConfig, end: float, on: set, tcp: float) -> float:
    """slowed_end's integral, computed."""
    x = safety.path_control_fraction
    times, flange = flange_path(cfg, max(2, math.ceil(end / END_SAMPLE_S) + 1))
    dt = float(times[1] - times[0])
    speed = np.linalg.norm(np.gradient(flange, dt, axis=0), axis=1)
    with np.errstate(divide="ignore"):
        s = np.minimum(1.0, tcp / speed)
        if "joint_speed" in on:
            rates = np.abs(np.gradient(reference(cfg, times), dt, axis=0))
            s = np.minimum(s, np.min(x * np.radians(np.asarray(safety.joint_speed_limit_deg_s)) / rates, axis=1))
    if np.all(s > 1.0 - DEADBAND):
        return end
    return float(np.sum(0.5 * (1.0 / s[1:] + 1.0 / s[:-1]) * np.diff(times)))


def resolved(cfg: SafetyConfig, robot) -> SafetyConfig:
    """[safety] with every unset value filled for `robot` (robots.registry.Robot) when enabled: the factory
    limits (robots.safety.factory_limits), the controlled stop's deceleration (the robot's acceleration limits),
    the brake (robots.safety.brakes, calibrated with the robot's rated payload at its flange); per-joint vectors
    checked against its joints; a user's MJCF may carry its own defaults (robots.safety.model_defaults:
    <numeric name="safety_KEY">), which take the factory's place. A disabled table is kept as given."""
    if not cfg.enabled:
        return cfg
    n, who = robot.n, f"the {robot.name}"
    if robot.flange_site is None:
        raise ConfigError(f"safety.enabled: {who} has no flange site (robot.flange_site), where the TCP speed, force "
                          "and stopping distance are evaluated; name one or set safety.enabled = false")
    try:
        carried = {} if robot.builtin else model_defaults(robot.path, n)  # a user's MJCF may carry its own
    except ValueError as exc:
        raise ConfigError(f"robot.model: {exc}") from None
    factory = {**factory_limits(robot.speed_limit), **carried}
    values: dict = {}
    for key in ("joint_speed_limit_deg_s", *LIMITS):
        value = getattr(cfg, key)
        if value is None:
            if key not in factory:
                raise ConfigError(f"safety.{key}: {who} has no factory default (no rated joint speeds in its model); "
                                  "give one number per joint [deg/s]")
            value = factory[key]
        values[key] = value
    decel = cfg.controlled_stop_deceleration_rad_s2 or carried.get("controlled_stop_deceleration_rad_s2")
    if decel is None:
        if robot.accel_limit is None:
            raise ConfigError(f"safety.controlled_stop_deceleration_rad_s2: {who} has no acceleration limits "
                              "(max_joint_acceleration in its model); give one per joint [rad/s^2]")
        decel = tuple(robot.accel_limit)
    values["controlled_stop_deceleration_rad_s2"] = decel
    cfg = dataclasses.replace(cfg, **{k: carried[k] for k in ("brake_torque_Nm", "brake_damping_Nm_s_per_rad")
                                      if getattr(cfg, k) is None and k in carried})
    if cfg.brake_torque_Nm is None or cfg.brake_damping_Nm_s_per_rad is None:
        b = brakes(robot.model, tuple(robot.joints), robot.flange_site, float(robot.payload_kg or 0.0))
        values["brake_torque_Nm"] = cfg.brake_torque_Nm or tuple(round(v, 6) for v in b.torque_Nm)
        values["brake_damping_Nm_s_per_rad"] = cfg.brake_damping_Nm_s_per_rad if \
            cfg.brake_damping_Nm_s_per_rad is not None else tuple(round(v, 6) for v in b.damping_Nm_s_per_rad)
    for key in ("joint_speed_limit_deg_s", "controlled_stop_deceleration_rad_s2", "brake_torque_Nm",
                "brake_damping_Nm_s_per_rad"):
        value = values.get(key, getattr(cfg, key))
        if isinstance(value, float):
            value = (value,) * n
        if len(value) != n:
            raise ConfigError(f"safety.{key}: {who} has {n} joints; expected {n} numbers, got {len(value)}")
        values[key] = tuple(float(v) for v in value)
    return dataclasses.replace(cfg, **values)

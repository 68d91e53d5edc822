"""Typed, frozen scenario configuration. Each field's unit and meaning are its metadata (fields.param).

A ``ScenarioConfig`` is everything a run needs; the same config gives the same numbers. Presets
are TOML files (vphri_mj/presets/*.toml) loaded by ``vphri_mj.scenario.toml`` into these classes.
Every value is checked in ``__post_init__`` and a bad one raises ConfigError naming the field
(dotted, as in the TOML file), the value and what is allowed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError
from ..core.outputs import safe_name
from ..human.covers import Cover
from ..human.surfaces import SurfaceOverride
from ..robots.task import check_program_task, program_end, task_segments
from ..sim.stiffness import (
    D_HIGH,
    D_LOW,
    ConstantStiffness,
    CustomStiffness,
    PaperStiffness,
    RigidJoint,
    StiffnessLaw,
)
from .fields import (
    CASES,
    JOINT_RANGE,
    LAWS,
    ORDERS,
    ROTOR_SPEED_LIMITS,
    STARTS,
    TRIGGERS,
    angle,
    check_kmin_kmax,
    choice,
    number,
    param,
    vector,
)
from .parts import WALL_NAME, BodyConfig, WallConfig
from .safety import SafetyConfig
from .sensing import DetectionConfig, SensorConfig
from .thresholds import ValidityConfig

#: A task scenario's duration when not given: the task's end plus this settling time [s] (the PD's
#: critically damped 40 rad/s mode settles in about 0.15 s; 0.5 s leaves the end of a run at rest).
SETTLE_S = 0.5


@dataclass(frozen=True)
class TrajectoryConfig:
    """Joint-space polynomial time scaling from q0 at 0 s to qf at t_final (paper §5-6)."""

    q0: tuple[float, ...] = param(unit="rad", doc="start [rad]")
    qf: tuple[float, ...] = param(unit="rad", doc="goal [rad]")
    t_final: float = param(2.0, unit="s", doc="T_f [s]")
    order: int = param(6, doc="polynomial order: 5 (quintic), 6 (paper: + zero jerk at start), 7 (zero jerk both ends)")

    def __post_init__(self):
        object.__setattr__(self, "q0", vector("trajectory.q0", self.q0, bounds=JOINT_RANGE))
        object.__setattr__(self, "qf", vector("trajectory.qf", self.qf, bounds=JOINT_RANGE))
        object.__setattr__(self, "t_final", number("trajectory.t_final", self.t_final, lo=0.0, lo_open=True))
        choice("trajectory.order", self.order, ORDERS)


@dataclass(frozen=True)
class TaskConfig:
    """A task: the flange through Cartesian waypoints from home, IK by mink, one polynomial per segment; or a
    robot program's moves (task.program: robots.moves, docs/programs.md)."""

    home: tuple[float, ...] = param(
        unit="rad", doc="home configuration [rad], one angle per joint: the task starts (and ends) here")
    waypoints: tuple[tuple[float, float, float], ...] | None = param(
        None, unit="m", doc="flange site positions in the world frame [m], in order (or task.program)")
    orientation: tuple[float, float, float, float] | None = param(
        None, doc="flange quaternion (w, x, y, z), world; unset: home's")
    speed_scale: float = param(0.5, unit="1",
                               doc="fraction in (0, 1] of the robot's joint speed and acceleration limits [1]")
    dwell: float = param(0.0, unit="s", doc="rest at each waypoint [s]")
    order: int = param(6, doc="polynomial order per segment, rest to rest: 5, 6 (the paper's) or 7")
    return_home: bool = param(True, doc="a last segment from the last waypoint back to home")
    joints: tuple[tuple[float, ...], ...] | None = param(None, unit="rad",
                                                         doc="the IK's joint waypoints [rad]; unset: solved (mink)")
    durations: tuple[float, ...] | None = param(
        None, unit="s", doc="segment durations [s]: derived (shortest within the scaled limits; a program's run time)")
    segment_speed_scales: tuple[float, ...] | None = param(
        None, unit="1", doc="per segment, x speed_scale [1] (a program's: per move, x its v and a); unset: 1")
    program: str | None = param(None, doc="a URScript program (.script, relative to the scenario file) run from "
                                          "home instead of waypoints: its moves are the task (docs/programs.md)")

    def __post_init__(self):
        object.__setattr__(self, "home", vector("task.home", self.home, bounds=JOINT_RANGE))
        if isinstance(self.home, float):
            raise ConfigError(f"task.home: expected one angle per joint [rad], got {self.home!r}")
        if self.program is not None or self.waypoints is None:
            return check_program_task(self)  # the waypoints' fields are left unset (robots.task)
        if isinstance(self.waypoints, (str, bytes)) or not isinstance(self.waypoints, (list, tuple)) or \
                not self.waypoints:
            raise ConfigError(f"task.waypoints: expected a list of [x, y, z] positions [m], got {self.waypoints!r}")
        object.__setattr__(self, "waypoints", tuple(vector(f"task.waypoints[{i}]", w, 3)
                                                    for i, w in enumerate(self.waypoints)))
        if self.orientation is not None:
            q = np.asarray(vector("task.orientation", self.orientation, 4))
            if abs(np.linalg.norm(q) - 1.0) > 1e-6:
                raise ConfigError(f"task.orientation: a unit quaternion (w, x, y, z) is needed, got {q.tolist()} "
                                  f"(norm {np.linalg.norm(q):.6g})")
            object.__setattr__(self, "orientation", tuple(float(v) for v in q))
        object.__setattr__(self, "speed_scale", number("task.speed_scale", self.speed_scale, lo=0.0, lo_open=True,
                                                     hi=1.0))
        object.__setattr__(self, "dwell", number("task.dwell", self.dwell, lo=0.0))
        choice("task.order", self.order, ORDERS)
        if not isinstance(self.return_home, bool):
            raise ConfigError(f"task.return_home: expected true or false, got {self.return_home!r}")
        if self.joints is not None:
            if isinstance(self.joints, (str, bytes)) or not isinstance(self.joints, (list, tuple)) or \
                    not all(isinstance(q, (list, tuple)) for q in self.joints):
                raise ConfigError(f"task.joints: expected a list of joint waypoints [rad], got {self.joints!r}")
            object.__setattr__(self, "joints", tuple(vector(f"task.joints[{i}]", list(q), bounds=JOINT_RANGE)
                                                     for i, q in enumerate(self.joints)))
        if self.durations is not None:
            d = vector("task.durations", self.durations, positive=True)
            object.__setattr__(self, "durations", (d,) if isinstance(d, float) else d)
        if self.segment_speed_scales is not None:
            n_seg = len(self.waypoints) + (1 if self.return_home else 0)
            where = "task.segment_speed_scales"
            allowed = (f"one factor per segment ({n_seg}: {len(self.waypoints)} waypoints"
                       f"{' and the return home' if self.return_home else ''}), each > 0 and at most "
                       f"1 / task.speed_scale = {1.0 / self.speed_scale:.6g} (the product is the segment's fraction "
                       "of the joint speed and acceleration limits, in (0, 1])")
            try:
                f = vector(where, self.segment_speed_scales, positive=True)
            except ConfigError as e:
                raise ConfigError(f"{e}; allowed: {allowed}") from None
            f = (f,) if isinstance(f, float) else f
            bad = [(i, v) for i, v in enumerate(f) if v * self.speed_scale > 1.0]
            if len(f) != n_seg or bad:
                got = f"{len(f)} factors" if len(f) != n_seg else f"[{bad[0][0]}] = {bad[0][1]}"
                raise ConfigError(f"{where}: {got} ({list(self.segment_speed_scales)!r}); allowed: {allowed}")
            object.__setattr__(self, "segment_speed_scales", f)

    @property
    def end(self) -> float:
        """The task's end on the interpolation time [s] (resolved tasks only): its last segment's end (a program's
        run time as planned, its one task.durations value)."""
        return program_end(self) if self.program is not None else task_segments(self).t_final


@dataclass(frozen=True)
class RobotConfig:
    """The robot (vphri robots), its joints, and the inertia of its motors and where it sits."""

    model: str = param("ur3", doc="a robot of `vphri robots` or an MJCF scene file (relative to the scenario file)")
    joints: tuple[str, ...] | None = param(None, doc="the joints driven in order; unset: the robot's (a file's hinges)")
    flange_site: str | None = param(None, doc="the flange site; unset: the model's attachment_site (if it has one)")
    armature: tuple[float, ...] | None = param(None, unit="kg m^2",
                                               doc="motor reflected inertia [kg m^2]; unset: the model's armature")
    link_armature: tuple[float, ...] | float = param(0.0, unit="kg m^2",
                                                     doc="case B: armature left on the joint [kg m^2]")
    torque_limit: tuple[float, ...] | None = param(None, unit="Nm",
                                                   doc="motor torque limits [Nm]; unset: the actuators' force ranges")
    payload_kg: float = param(0.0, unit="kg",
                              doc="mass carried beyond the flange that the model does not hold [kg]; ISO/TS 15066 only")

    def __post_init__(self):
        if not isinstance(self.model, str) or not self.model:
            raise ConfigError(f"robot.model: expected a robot name or an MJCF file path, got {self.model!r}")
        if self.joints is not None:
            if isinstance(self.joints, str) or not all(isinstance(j, str) and j for j in self.joints) or \
                    not self.joints:
                raise ConfigError(f"robot.joints: expected a list of joint names, got {self.joints!r}")
            object.__setattr__(self, "joints", tuple(self.joints))
        if self.flange_site is not None and (not isinstance(self.flange_site, str) or not self.flange_site):
            raise ConfigError(f"robot.flange_site: expected a site name, got {self.flange_site!r}")
        if self.armature is not None:
            object.__setattr__(self, "armature", vector("robot.armature", self.armature, nonneg=True))
        object.__setattr__(self, "link_armature", vector("robot.link_armature", self.link_armature, nonneg=True))
        if self.torque_limit is not None:
            object.__setattr__(self, "torque_limit", vector("robot.torque_limit", self.torque_limit, positive=True))
        object.__setattr__(self, "payload_kg", number("robot.payload_kg", self.payload_kg, lo=0.0))


@dataclass(frozen=True)
class JointConfig:
    """The virtual flexible joint of case B (Eq. 9-11). Ignored in case A."""

    law: str = param("paper", doc='"paper" (Eq. 11), "constant", or "custom" (Python only: set `custom`)')
    kmin: tuple[float, ...] | float = param(0.001, unit="Nm/rad", doc="Eq. 11 Kmin [Nm/rad] (the paper's Fig. 3)")
    kmax: tuple[float, ...] | None = param(None, unit="Nm/rad",
                                           doc="Eq. 11 Kmax [Nm/rad]; unset: derived (docs/paper-notes.md)")
    d_low: float = param(D_LOW, unit="rad", doc="Eq. 11 lower threshold [rad]")
    d_high: float = param(D_HIGH, unit="rad", doc="Eq. 11 upper threshold [rad]")
    k: tuple[float, ...] | None = param(None, unit="Nm/rad", doc="constant law stiffness [Nm/rad]; unset: kmax")
    rotor_inertia: tuple[float, ...] | None = param(None, unit="kg m^2", doc="B [kg m^2]; None: robot.armature")
    trigger: str = param("deflection",
                         doc='"deflection": K on theta - q (Eq. 11); "gravity-aware": beyond the tau_hat one')
    damping: tuple[float, ...] | float = param(
        0.0, unit="Nm s/rad", doc="spring damping D_s [Nm s/rad]: F = K d + D_s d_dot; 0: none (paper)")
    start: str = param("equilibrium", unit="rad",
                       doc='theta(0) [rad]: "equilibrium" (q0 + static deflection), "q0" or "rotor-zero" (0)')
    # The drive's speed limit on the rotor (the virtual motor) [rad/s, joint side]: "none" (the paper's
    # unlimited rotor), "rated" (the robot's rated joint speeds, vphri_mj.robots.registry: Robot.speed_limit, from
    # the datasheets) or one number per joint. A rotor driven past it is held at it, the drive's torque
    # reduced (never beyond the motor's torque limit) to what keeps it there (vphri_mj/sim/spring.py).
    rotor_speed_limit: str | tuple[float, ...] = param("none", unit="rad/s",
                                                       doc='drive\'s rotor speed limit: "none", "rated" or [rad/s]')
    custom: StiffnessLaw | None = param(None, doc='a user law object (law = "custom"); not stored in TOML')

    def __post_init__(self):
        choice("joint.law", self.law, LAWS)
        choice("joint.trigger", self.trigger, TRIGGERS)
        choice("joint.start", self.start, STARTS)
        object.__setattr__(self, "kmin", vector("joint.kmin", self.kmin, positive=True))
        if self.kmax is not None:
            object.__setattr__(self, "kmax", vector("joint.kmax", self.kmax, positive=True))
            check_kmin_kmax(self.kmin, self.kmax)
        object.__setattr__(self, "d_low", angle("joint.d_low", self.d_low))
        object.__setattr__(self, "d_high", angle("joint.d_high", self.d_high))
        if not self.d_low < self.d_high:
            raise ConfigError(f"joint.d_high: thresholds must be ordered d_low < d_high, got d_low = {self.d_low}, "
                              f"d_high = {self.d_high} [rad]")
        if self.k is not None:
            object.__setattr__(self, "k", vector("joint.k", self.k, positive=True))
        if self.rotor_inertia is not None:
            object.__setattr__(self, "rotor_inertia", vector("joint.rotor_inertia", self.rotor_inertia, positive=True))
        object.__setattr__(self, "damping", vector("joint.damping", self.damping, nonneg=True))
        if isinstance(self.rotor_speed_limit, str):
            choice("joint.rotor_speed_limit", self.rotor_speed_limit, ROTOR_SPEED_LIMITS)
        else:
            limit = vector("joint.rotor_speed_limit", self.rotor_speed_limit, positive=True)
            object.__setattr__(self, "rotor_speed_limit", limit if isinstance(limit, tuple) else (limit,))
        if self.law == "custom" and not isinstance(self.custom, StiffnessLaw):
            raise ConfigError("joint.custom: law = 'custom' needs a StiffnessLaw object "
                              f"(e.g. CustomStiffness(fn=...)), got {self.custom!r}")

    def rotor_speed_limits(self, rated: tuple[float, ...] | None, n: int) -> np.ndarray:
        """The rotor's speed limit per joint [rad/s] (inf: none), given the robot's rated joint speeds."""
        if self.rotor_speed_limit == "none":
            return np.full(n, np.inf)
        if self.rotor_speed_limit == "rated":
            if rated is None:
                raise ConfigError("joint.rotor_speed_limit: 'rated', but the robot has no rated joint speeds "
                                  "(a <numeric name=\"max_joint_speed\"> in its MJCF); give one number per joint "
                                  "[rad/s] or 'none'")
            return np.asarray(rated, float).copy()
        if len(self.rotor_speed_limit) != n:
            raise ConfigError(f"joint.rotor_speed_limit: expected {n} numbers (one per joint) [rad/s], 'rated' or "
                              f"'none', got {list(self.rotor_speed_limit)}")
        return np.asarray(self.rotor_speed_limit, float)

    def make_law(self) -> StiffnessLaw:
        if self.law == "paper":
            return PaperStiffness(kmin=self.kmin, kmax=self.kmax, d_low=self.d_low, d_high=self.d_high)
        if self.law == "constant":
            return ConstantStiffness(k=self.k)
        return self.custom  # type: ignore[return-value]


@dataclass(frozen=True)
class ControllerConfig:
    """Feedforward (Eq. 14 at the desired state) plus PD. Case A: on the link; case B: on the rotor."""

    kp: tuple[float, ...] | None = param(None, unit="Nm/rad", doc="[Nm/rad]; unset: the robot's (docs/paper-notes.md)")
    kd: tuple[float, ...] | None = param(None, unit="Nm s/rad", doc="[Nm s/rad]; unset: the robot's")
    feedforward: bool = param(True, doc="add tau_hat (and B qdd_d in case B)")

    def __post_init__(self):
        if self.kp is not None:
            object.__setattr__(self, "kp", vector("controller.kp", self.kp, nonneg=True))
        if self.kd is not None:
            object.__setattr__(self, "kd", vector("controller.kd", self.kd, nonneg=True))
        if not isinstance(self.feedforward, bool):
            raise ConfigError(f"controller.feedforward: expected true or false, got {self.feedforward!r}")


@dataclass(frozen=True)
class ScenarioConfig:
    """One collision scenario: robot, trajectory, wall, case, controller, estimator, sensors."""

    trajectory: TrajectoryConfig | None = None  # with a task: derived (q0 = home, t_final = the task's end)
    name: str = param("scenario", doc="letters, digits and -_. only: it names the default output directory")
    description: str = ""
    case: str = param(
        "B", doc='"A": rigid, FF + PD; "B": + the virtual joint; "B-physical": B, motor inertia left on the link')
    duration: float | None = param(None, unit="s", doc="simulated time [s]; unset: 2 s, or a task's end + SETTLE_S")
    timestep: float = param(0.001, unit="s", doc="physics and control period [s]")
    model: str = param("scene", doc='the robot\'s model, as robot.model (kept for older files; "scene" is the UR3)')
    robot: RobotConfig = field(default_factory=RobotConfig)
    joint: JointConfig = field(default_factory=JointConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    wall: WallConfig | None = None  # the [wall] body part; unset: the default wall, or none when `bodies` are given
    bodies: tuple[BodyConfig, ...] = ()  # more body parts ([[body]] tables)
    detection: DetectionConfig = field(default_factory=DetectionConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    task: TaskConfig | None = None  # Cartesian waypoints instead of [trajectory] (vphri_mj.robots.task)
    validity: ValidityConfig = field(default_factory=ValidityConfig)  # when a run gets no verdict
    safety: SafetyConfig = field(default_factory=SafetyConfig)  # the robot's own safety system ([safety])
    covers: tuple[Cover, ...] = ()  # soft covers on robot links ([[cover]] tables, human.covers.parse_covers)
    surface: tuple[SurfaceOverride, ...] = ()  # [[surface]] tables: a robot geom's or body's contact geometry

    def __post_init__(self):
        choice("case", self.case, CASES)
        if self.duration is not None:
            object.__setattr__(self, "duration", number("duration", self.duration, lo=0.0, lo_open=True, hi=600.0))
        object.__setattr__(self, "timestep", number("timestep", self.timestep, lo=0.0, lo_open=True, hi=0.01))
        if self.task is None and self.trajectory is None:
            raise ConfigError("missing table [trajectory] (needs at least q0 and qf) or [task] (home and waypoints)")
        if self.task is not None and not isinstance(self.task, TaskConfig):
            raise ConfigError(f"task: expected a TaskConfig, got {self.task!r}")

        safe_name("name", self.name)  # it names the default output directory: a name, never a path
        if not isinstance(self.description, str):
            raise ConfigError(f"description: expected a string, got {self.description!r}")
        if not isinstance(self.model, str) or not self.model or any(ord(c) < 32 for c in self.model):
            raise ConfigError(f"model: expected a bundled model name or an MJCF file path (no control "
                              f"characters), got {self.model!r}")
        self._resolve_bodies()
        if not isinstance(self.covers, (tuple, list)) or not all(isinstance(c, Cover) for c in self.covers):
            raise ConfigError(f"cover: expected [[cover]] tables (human.covers.parse_covers), got {self.covers!r}")
        object.__setattr__(self, "covers", tuple(self.covers))
        heavy = [name for name, part in self.body_parts if part.device and part.moving_mass_kg > 0.0]
        if self.covers and heavy:  # massless: cover, pad and spring in series (sim/series.series2_step)
            where = "wall" if heavy[0] == "wall" else f"body.{heavy[0]}"
            raise ConfigError(f"cover: a cover measured on a measuring device whose plate has a mass ({where}."
                              "moving_mass_kg > 0) is not modelled (the cover's node would sit inside the plate's "
                              "sub-steps, its bottoming coupled to the pad's); set moving_mass_kg = 0 (cover, pad "
                              "and spring in series through massless nodes), or measure the bare arm")
        surface = self.surface
        if not isinstance(surface, (tuple, list)) or not all(isinstance(o, SurfaceOverride) for o in surface):
            raise ConfigError(f"surface: expected [[surface]] tables (human.surfaces.parse_surfaces), got {surface!r}")
        object.__setattr__(self, "surface", tuple(self.surface))
        if self.duration is not None and self.duration < self.timestep:
            raise ConfigError(f"duration: must be at least one timestep ({self.timestep} s), got {self.duration}")

    def _resolve_bodies(self) -> None:
        """The body parts: [wall] (unset: the default wall, or none when [[body]] tables are given) and the
        [[body]] tables, uniquely named; MuJoCo's native contact only for a scene whose one part is [wall]."""
        bodies = self.bodies
        if isinstance(bodies, BodyConfig) or not isinstance(bodies, (tuple, list)) or \
                not all(isinstance(b, BodyConfig) for b in bodies):
            raise ConfigError(f"body: expected a list of [[body]] tables (BodyConfig), got {bodies!r}")
        object.__setattr__(self, "bodies", tuple(bodies))
        if self.wall is None:
            object.__setattr__(self, "wall", WallConfig(enabled=not bodies))
        elif not isinstance(self.wall, WallConfig) or isinstance(self.wall, BodyConfig):
            raise ConfigError(f"wall: expected a [wall] table (WallConfig), got {self.wall!r}")
        seen: set[str] = set()
        for b in self.bodies:
            if b.name in seen:
                raise ConfigError(f"body.name: two [[body]] tables are named {b.name!r}; names must differ")
            seen.add(b.name)
        parts = self.body_parts
        native = [name for name, part in parts if part.contact_model == "native"]
        if native and (len(parts) > 1 or native != [WALL_NAME]):
            where = "wall" if native[0] == WALL_NAME else f"body.{native[0]}"
            raise ConfigError(f"{where}.contact_model: 'native' (MuJoCo's soft contact, read by the scene's one "
                              "contact sensor) needs the [wall] to be the scene's only body part; with "
                              f"{len(parts)} body parts use 'eq13'")

    @property
    def body_parts(self) -> tuple[tuple[str, WallConfig], ...]:
        """The enabled body parts, (name, config): the [wall] first (named "wall"), then the [[body]] tables."""
        parts = [(WALL_NAME, self.wall)] if self.wall is not None and self.wall.enabled else []
        return tuple(parts + [(b.name, b) for b in self.bodies if b.enabled])

    @property
    def flexible(self) -> bool:
        return self.case in ("B", "B-physical")

    @property
    def armature_behind_spring(self) -> bool:
        """Case B moves the motor inertia behind the virtual spring (Eq. 8-9); A and B-physical keep it
        on the joint (what a geared UR3 has, whatever its controller does)."""
        return self.case == "B"

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.timestep))

    def stiffness_law(self) -> StiffnessLaw:
        return self.joint.make_law() if self.flexible else RigidJoint()

    def rotor_inertia(self) -> tuple[float, ...]:
        if self.joint.rotor_inertia is not None:
            return self.joint.rotor_inertia
        return tuple(max(a, 1e-6) for a in self.robot.armature)


__all__ = ["CustomStiffness", "ControllerConfig", "DetectionConfig", "JointConfig", "RobotConfig", "ScenarioConfig",
           "SensorConfig", "TaskConfig", "TrajectoryConfig", "SafetyConfig", "ValidityConfig", "WallConfig",
           "BodyConfig"]

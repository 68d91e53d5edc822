"""Resolving a scenario: the one explicit step from the data a user wrote to what the simulation runs.

A ScenarioConfig is pure data: constructing one validates each field and loads no robot. ``resolve`` chooses
the robot (robot.model; the top-level ``model`` of older files names it too), solves a task's IK and segment
durations, checks every per-joint vector against the robot's joint count and ranges, fills the unset values by
the rules of docs/paper-notes.md, "Other robots: derived parameters" (robots.derive), and sets the default
duration. It returns a ResolvedScenario: the filled config (every derived value written in, so that
``scenario_to_toml`` of it reproduces the run) and the robot it runs. The simulation, the studies and the
outputs take that; ``resolve`` of a resolved scenario is the scenario itself, and resolving a filled config
again gives the same config (a fixed point: tests/test_scenario.py).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import ConfigError
from ..robots.derive import ADMITTANCE_RATE, derived
from ..robots.motion import segments
from ..robots.registry import Robot, robot
from ..robots.task import final_joints, resolve_program
from ..robots.task import resolve as resolve_task
from ..sim.trajectory import Segments
from .config import SETTLE_S, ScenarioConfig, TrajectoryConfig
from .fields import DEFAULT_ROBOT, check_kmin_kmax, robot_name
from .safety import resolved as resolved_safety
from .safety import slowed_end
from .toml import is_file_spec, load_scenario_file, preset_path


@dataclass(frozen=True, eq=False)  # eq=False: compare .config (a Robot holds no arrays, but identity is enough)
class ResolvedScenario:
    """A scenario with everything derived: what the simulation, the studies and the outputs take."""

    config: ScenarioConfig  # every derived value written in: robot.*, joint.*, controller.kp/kd,
    # detection.admittance_gain, task.joints/durations, trajectory (from a task), duration
    robot: Robot  # the robot it runs (rated speeds, torque limits, joint ranges), looked up once

    @property
    def segments(self) -> Segments:
        """The desired motion on the interpolation time: the task's segments, or the one polynomial."""
        return segments(self.config)

    @property
    def n_steps(self) -> int:
        return self.config.n_steps


def resolve(cfg: ScenarioConfig | ResolvedScenario) -> ResolvedScenario:
    """The scenario with its robot, task, per-joint vectors, derived gains and duration resolved. ConfigError
    names the dotted field, the value and what is allowed."""
    if isinstance(cfg, ResolvedScenario):
        return cfg
    if not isinstance(cfg, ScenarioConfig):
        raise ConfigError(f"expected a scenario (ScenarioConfig), got {type(cfg).__name__}")
    legacy, chosen = robot_name(cfg.model), robot_name(cfg.robot.model)
    if legacy != DEFAULT_ROBOT and chosen != DEFAULT_ROBOT and legacy != chosen:
        raise ConfigError(f"model: {cfg.model!r} and robot.model {cfg.robot.model!r} name different robots; "
                          "give the robot once, as robot.model")
    name = chosen if chosen != DEFAULT_ROBOT else legacy
    r = robot(name, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit)
    n, who = r.n, f"the {r.name}" if r.builtin else f"the robot of {r.path.name}"

    def fit(where: str, value):
        if isinstance(value, float):
            return (value,) * n
        if len(value) != n:
            raise ConfigError(f"{where}: {who} has {n} joints; expected {n} numbers, got {len(value)}")
        return tuple(value)

    task, tr = cfg.task, cfg.trajectory
    if task is not None:  # IK and segment times; the trajectory summarises them for the rest of the code
        task = resolve_program(task, r, cfg.timestep) if task.program is not None else resolve_task(task, r)
        tr = TrajectoryConfig(q0=task.home, qf=final_joints(task, r, cfg.timestep), t_final=task.end,
                              order=task.order)
    q0, qf = fit("trajectory.q0", tr.q0), fit("trajectory.qf", tr.qf)
    for where, q in (("trajectory.q0", q0), ("trajectory.qf", qf)):
        for i, (v, rng) in enumerate(zip(q, r.joint_range, strict=True)):
            if rng is not None and not rng[0] - 1e-9 <= v <= rng[1] + 1e-9:
                raise ConfigError(f"{where}: joint {i + 1} ({r.joints[i]}) value {v} is outside {who}'s range "
                                  f"[{rng[0]:.4f}, {rng[1]:.4f}] rad")
    # the motion resolved, the derived values computed along it (robots.derive.derived reads the trajectory,
    # the task and the detection threshold of this half-resolved scenario)
    half = dataclasses.replace(cfg, task=task, trajectory=dataclasses.replace(tr, q0=q0, qf=qf))
    given = {"robot.armature": cfg.robot.armature, "robot.link_armature": cfg.robot.link_armature,
             "joint.kmin": cfg.joint.kmin, "joint.kmax": cfg.joint.kmax, "joint.k": cfg.joint.k,
             "joint.damping": cfg.joint.damping, "joint.rotor_inertia": cfg.joint.rotor_inertia,
             "controller.kp": cfg.controller.kp, "controller.kd": cfg.controller.kd}
    values = {k: (None if v is None else fit(k, v)) for k, v in given.items()}
    if values["joint.kmax"] is not None:
        check_kmin_kmax(values["joint.kmin"], values["joint.kmax"])
    values = derived(r, half, values)
    joint = dataclasses.replace(cfg.joint, kmin=values["joint.kmin"], kmax=values["joint.kmax"], k=values["joint.k"],
                                damping=values["joint.damping"], rotor_inertia=values["joint.rotor_inertia"])
    check_kmin_kmax(joint.kmin, joint.kmax)
    controller = dataclasses.replace(cfg.controller, kp=values["controller.kp"], kd=values["controller.kd"])
    detection = cfg.detection
    if detection.admittance_gain is None:  # the UR3's reflex loop rate K_R Kp on any robot
        detection = dataclasses.replace(detection, admittance_gain=ADMITTANCE_RATE / max(controller.kp))
    safety = resolved_safety(cfg.safety, r)
    duration = cfg.duration
    if duration is None:  # a task's end, later where the path control slows it (scenario.safety.slowed_end)
        duration = 2.0 if task is None else round(
            slowed_end(dataclasses.replace(half, robot=dataclasses.replace(half.robot, model=r.model)), safety)
            + SETTLE_S, 6)
    filled = dataclasses.replace(
        half, model=r.model, duration=duration, joint=joint, controller=controller, detection=detection,
        safety=safety,
        robot=dataclasses.replace(cfg.robot, model=r.model, joints=r.joints, flange_site=r.flange_site,
                                  armature=values["robot.armature"], link_armature=values["robot.link_armature"]))
    return ResolvedScenario(filled, r)


def load_resolved(spec, overrides=None) -> ResolvedScenario:
    """A preset name or a scenario file (scenario.toml.load_scenario), resolved; a ConfigError that resolving
    raises names the file, as one found while reading it does."""
    path = Path(spec) if is_file_spec(spec) else preset_path(str(spec))
    cfg = load_scenario_file(path, overrides)
    try:
        return resolve(cfg)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None

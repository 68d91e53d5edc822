"""A scenario's desired motion, unfrozen: its segments (a task's, else the one joint-space polynomial), the
trajectory component the loop runs, the joint reference along it, and the flange's path by forward kinematics.

sim.trajectory holds the engine's motion (Segments, the compiled interpolation and freeze); this module is
where a scenario's data becomes that motion.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import ConfigError
from ..sim.trajectory import Params, PiecewiseTrajectory, Segments, State, build_segments
from .kinematics import flange_positions, kinematics
from .program import task as program_task
from .registry import robot
from .task import program_outline as program_outline_of
from .task import program_trajectory, task_segments


def build_for(cfg, dt: float) -> tuple[Params, State]:
    """The trajectory component of a scenario: its segments (one for a joint-space scenario)."""
    seg = segments(cfg)
    det = cfg.detection
    linear = seg.order == program_task.LINEAR_ORDER  # a program's pieces (robots.program.task)
    params, state = build_segments(seg.starts, seg.durations, seg.q0, seg.delta, 6 if linear else seg.order, dt,
                                   det.reaction, det.release_hold, seg.accel)
    if linear:
        c, c1, c2 = program_task.LINEAR
        params = params._replace(c=c.copy(), c1=c1.copy(), c2=c2.copy())
    return params, state


def segments(cfg) -> Segments:
    """The segments of a scenario: its task's (vphri_mj.robots.task), else the one joint-space polynomial."""
    if getattr(cfg, "task", None) is not None and cfg.task.program is not None:
        starts, durations, q0, delta, accel = program_task.segments(program_trajectory(cfg.task, _robot(cfg),
                                                                                      cfg.timestep))
        return Segments(starts, durations, q0, delta, program_task.LINEAR_ORDER, accel)
    if getattr(cfg, "task", None) is not None:
        return task_segments(cfg.task)
    tr = cfg.trajectory
    q0 = np.asarray(tr.q0, float)
    return Segments(np.zeros(1), np.array([float(tr.t_final)]), q0[None, :], (np.asarray(tr.qf, float) - q0)[None, :],
                    tr.order)


def _robot(cfg):
    return robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit)


def program(cfg):
    """The planned trajectory (robots.moves.Trajectory) of a program scenario, None for any other: each move's
    window, the TCP path, at the scenario's timestep."""
    if getattr(cfg, "task", None) is None or cfg.task.program is None:
        return None
    return program_trajectory(cfg.task, _robot(cfg), cfg.timestep)


def program_outline(cfg):
    """``program``'s run time, windows and last sample (robots.program.task.Outline), None for any other
    scenario: from the plan this process made of the same task if any, without its samples."""
    if getattr(cfg, "task", None) is None or cfg.task.program is None:
        return None
    return program_outline_of(cfg.task, _robot(cfg), cfg.timestep)


def path(cfg) -> PiecewiseTrajectory:
    """The scenario's desired motion, unfrozen, for evaluation from Python (a program's: its samples, with their
    accelerations, robots.program.task.SampledTrajectory)."""
    planned = program(cfg)
    if planned is not None:
        return program_task.SampledTrajectory(planned)
    return PiecewiseTrajectory(segments(cfg))


def reference(cfg, times) -> np.ndarray:
    """The scenario's desired joint positions [rad] at interpolation times `times` [s], the motion
    unfrozen (no collision): shape (len(times), n). For figures and for placing things along the path;
    a task scenario's segments as the loop runs them."""
    traj = path(cfg)
    n = traj.traj.q.shape[1] if isinstance(traj, program_task.SampledTrajectory) else traj.seg.q0.shape[1]
    out = np.zeros((len(times), n))
    qd, qdd = np.zeros(n), np.zeros(n)
    for i, t in enumerate(np.asarray(times, float)):
        traj.evaluate(float(t), out[i], qd, qdd)
    return out


def flange_path(cfg, n: int = 500) -> tuple[np.ndarray, np.ndarray]:
    """(times [s] (n,), flange positions [m] (n, 3)) of the scenario's desired motion, unfrozen, from 0 to
    its end (a task's, or T_f), by forward kinematics of trajectory.reference."""
    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        raise ConfigError(f"flange_path: n must be a whole number >= 2, got {n!r}")
    r = _robot(cfg)
    kin = kinematics(r)
    times = np.linspace(0.0, segments(cfg).t_final, n)
    return times, flange_positions(kin.model, kin.qpos_idx, reference(cfg, times), r.flange_site)

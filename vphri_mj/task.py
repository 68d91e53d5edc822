"""Tasks: a path through Cartesian waypoints of the flange (a pick-and-place cycle), as joint-space
segments the loop runs on the interpolation time (trajectory.py).

- The joint waypoints by inverse kinematics with mink (differential IK on the MuJoCo model, a QP
  per iteration with the joint limits as constraints): each waypoint's solve starts from the
  previous solution (the home configuration for the first), so the path stays on one continuous
  branch; the flange keeps its orientation at home (a tool pointing down) unless ``orientation`` is
  given. A waypoint the solve cannot reach within POSITION_TOL and ORIENTATION_TOL is refused with
  a ConfigError naming it (``task.waypoints[3]``), its position and the residual.
- Between consecutive joint waypoints one polynomial of the paper's time scaling, rest to rest
  (q0 + s(t/T) delta, s of trajectory.py). Its peak speed and acceleration are closed forms,
  max|s'| |delta| / T and max|s''| |delta| / T^2, so the shortest T within the scaled limits is
  exact: T = max_j max(S1 |delta_j| / (a v_j), sqrt(S2 |delta_j| / (a acc_j))), a = speed_scale.
  A dwell at each waypoint; with ``return_home``, a last segment back to home.

The IK result (``joints``) and the segment durations (``durations``) are part of the resolved
config (config.TaskConfig), so that the scenario.toml written beside a run reproduces it.
docs/paper-notes.md, "Tasks", gives the choices and their sources.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from .errors import ConfigError

#: Position tolerance of a waypoint [m]: 0.1 mm, the UR3 (CB3) datasheet's repeatability (+-0.1 mm):
#: a waypoint reached as well as the robot itself repeats a pose.
POSITION_TOL = 1e-4
#: Orientation tolerance [rad]: 1 mrad, which moves a point 0.1 m beyond the flange (a gripper's
#: fingertips) by 0.1 mm, the position tolerance.
ORIENTATION_TOL = 1e-3
#: The IK iterates until the residual is below 1/100 of the tolerances (well converged: Newton-like
#: steps at dt = 1 with gain 1 shrink it by orders of magnitude per step near a solution), at most
#: IK_MAX_ITER steps.
IK_MAX_ITER = 500
#: The posture cost that settles the null space of a redundant arm (the Panda's 7th joint) near home
#: [1/rad], small beside the frame task's unit costs [1/m, 1/rad] so that it never pulls the flange
#: off its waypoint; it also makes the solve deterministic on one branch.
POSTURE_COST = 1e-3
#: The IK follows the straight line from the previous waypoint in steps of at most this [m], each solved
#: from the last: a continuation that stays on the seed's branch (one full-length Newton step from far can
#: jump to another branch or stall in a local minimum).
IK_STEP = 0.02
#: The IK iterations with the posture task (then the frame task alone).
POSTURE_ITER = 20
#: IK's Levenberg-Marquardt damping: regularises the QP near a singularity.
LM_DAMPING = 1e-6
#: A task scenario's duration when not given: the task's end plus this settling time [s] (the PD's
#: critically damped 40 rad/s mode settles in about 0.15 s; 0.5 s leaves the end of a run at rest).
SETTLE_S = 0.5


def _rot(quat) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(quat, float))
    return m.reshape(3, 3)


class Kinematics:
    """The robot's model for forward kinematics of the flange at given joint angles."""

    def __init__(self, r):
        if r.flange_site is None:
            raise ConfigError("task: the robot has no flange site; give robot.flange_site (the site the waypoints "
                              "are for; unset, it is the file's site named attachment_site, and this file has none)")
        self.model = mujoco.MjModel.from_xml_path(str(r.path))
        self.data = mujoco.MjData(self.model)
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, r.flange_site)
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in r.joints]
        self.joint_ids = np.array(ids)
        self.qpos_idx = self.model.jnt_qposadr[ids]
        self.dof_idx = self.model.jnt_dofadr[ids]
        self.robot = r

    def flange(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(position [m], rotation matrix) of the flange site at joint angles q, by mj_kinematics."""
        self.data.qpos[:] = self.model.qpos0
        self.data.qpos[self.qpos_idx] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site].copy(), self.data.site_xmat[self.site].reshape(3, 3).copy()


@functools.lru_cache(maxsize=16)
def kinematics(r) -> Kinematics:
    """The robot's Kinematics, built once per robot and process (the model is read from its file)."""
    return Kinematics(r)


def orientation_error(rot, target) -> float:
    """The angle of rot^T target [rad]."""
    c = (np.trace(rot.T @ target) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def solve_ik(r, home, waypoints, orientation=None) -> tuple[np.ndarray, np.ndarray]:
    """Joint waypoints (m, n) [rad] reaching each flange waypoint, each solve seeded from the previous
    one; and the residuals (m, 2): position [m], orientation [rad] by forward kinematics. Refuses an
    unreachable waypoint (ConfigError naming it). Deterministic: the same inputs give the same
    numbers (cached per process: a preset loaded twice solves once)."""
    key = (r, tuple(map(float, home)), tuple(tuple(map(float, w)) for w in waypoints),
           None if orientation is None else tuple(map(float, orientation)))
    q, res = _solve_ik(*key)
    return q.copy(), res.copy()


@functools.lru_cache(maxsize=64)
def _solve_ik(r, home, waypoints, orientation) -> tuple[np.ndarray, np.ndarray]:
    import mink

    kin = kinematics(r)
    model = kin.model
    home = np.asarray(home, float)
    _, rot_home = kin.flange(home)
    target_rot = rot_home if orientation is None else _rot(orientation)
    conf = mink.Configuration(model)
    q = model.qpos0.copy()
    q[kin.qpos_idx] = home
    conf.update(q)
    frame = mink.FrameTask(r.flange_site, "site", position_cost=1.0, orientation_cost=1.0, lm_damping=LM_DAMPING)
    posture = mink.PostureTask(model, cost=POSTURE_COST)
    tasks = [frame, posture]
    others = [j for j in range(model.njnt) if j not in set(kin.joint_ids.tolist())]
    width = {int(mujoco.mjtJoint.mjJNT_FREE): 6, int(mujoco.mjtJoint.mjJNT_BALL): 3}
    frozen = [int(model.jnt_dofadr[j]) + d for j in others for d in range(width.get(int(model.jnt_type[j]), 1))]
    # joints of the scene that are not the robot's (a gripper's fingers) are held exactly (an equality constraint)
    constraints = [mink.DofFreezingTask(model, dof_indices=frozen)] if frozen else None
    limits = [mink.ConfigurationLimit(model)]
    target_quat = np.zeros(4)
    mujoco.mju_mat2Quat(target_quat, target_rot.reshape(-1))
    solution, residual = [], []
    for i, p in enumerate(np.asarray(waypoints, float)):
        posture.set_target(conf.q)  # the seed: home for the first waypoint, then the previous solution
        start, _ = kin.flange(conf.q[kin.qpos_idx])
        steps = max(1, int(np.ceil(np.linalg.norm(p - start) / IK_STEP)))
        for k in range(1, steps + 1):  # along the straight line to the waypoint: one continuous branch
            target = start + (p - start) * (k / steps)
            frame.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(target_quat), target))
            tol = 1.0 / 100 if k == steps else 1.0  # the last target tightly, the ones on the way to the tolerance
            for it in range(IK_MAX_ITER):
                pos, rot = kin.flange(conf.q[kin.qpos_idx])
                if np.linalg.norm(pos - target) < POSITION_TOL * tol and orientation_error(rot, target_rot) < \
                        ORIENTATION_TOL * tol:
                    break
                # the posture task steers the first steps (a redundant arm's null space near the seed), then
                # the frame task alone converges (the posture's pull would otherwise bias the solution)
                active = tasks if it < POSTURE_ITER else [t for t in tasks if t is not posture]
                vel = mink.solve_ik(conf, active, 1.0, "daqp", damping=1e-9, limits=limits, constraints=constraints)
                conf.integrate_inplace(vel, 1.0)
        qi = conf.q[kin.qpos_idx].copy()
        pos, rot = kin.flange(qi)
        err_p, err_r = float(np.linalg.norm(pos - p)), orientation_error(rot, target_rot)
        if err_p > POSITION_TOL or err_r > ORIENTATION_TOL:
            raise ConfigError(f"task.waypoints[{i}]: the flange cannot reach ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m "
                              f"with the orientation kept: IK residual {err_p * 1e3:.3g} mm, {err_r * 1e3:.3g} mrad "
                              f"after {IK_MAX_ITER} iterations (tolerances {POSITION_TOL * 1e3:g} mm, "
                              f"{ORIENTATION_TOL * 1e3:g} mrad); move it within the {r.name}'s reach")
        check_range(r, qi, f"task.joints[{i}]")
        solution.append(qi)
        residual.append((err_p, err_r))
    return np.array(solution), np.array(residual)


def check_range(r, q, where: str) -> None:
    for j, (v, rng) in enumerate(zip(q, r.joint_range, strict=True)):
        if rng is not None and not rng[0] - 1e-9 <= v <= rng[1] + 1e-9:
            raise ConfigError(f"{where}: joint {j + 1} ({r.joints[j]}) value {v:.4f} is outside the {r.name}'s range "
                              f"[{rng[0]:.4f}, {rng[1]:.4f}] rad")


def residuals(r, joints, waypoints, target_rot) -> np.ndarray:
    """(m, 2) position [m] and orientation [rad] residuals of joint waypoints, by forward kinematics."""
    kin = kinematics(r)
    out = []
    for q, p in zip(joints, waypoints, strict=True):
        pos, rot = kin.flange(q)
        out.append((float(np.linalg.norm(pos - np.asarray(p))), orientation_error(rot, target_rot)))
    return np.array(out)


@functools.lru_cache(maxsize=8)
def peaks(order: int) -> tuple[float, float]:
    """(max |s'|, max |s''|) of the time scaling on [0, 1], at the roots of s'' and s''' (closed form)."""
    from numpy.polynomial import polynomial as P

    from .trajectory import time_scaling

    _, c1, c2 = time_scaling(order)
    c3 = P.polyder(c2)

    def peak(c, dc):
        roots = [x.real for x in P.polyroots(dc) if abs(x.imag) < 1e-12 and 0.0 <= x.real <= 1.0]
        return float(max(abs(P.polyval(x, c)) for x in roots + [0.0, 1.0]))

    return peak(c1, c2), peak(c2, c3)


def limits(r) -> tuple[np.ndarray, np.ndarray]:
    """The robot's joint speed [rad/s] and acceleration [rad/s^2] limits (the model file's tables: robots.py)."""
    if r.speed_limit is None or r.accel_limit is None:
        missing = [n for n, v in (("max_joint_speed", r.speed_limit), ("max_joint_acceleration", r.accel_limit))
                   if v is None]
        raise ConfigError(f"task: the robot of {r.path.name} has no {' and no '.join(missing)} table; a task times "
                          "its segments with the rated joint speeds [rad/s] and acceleration limits [rad/s^2]: give "
                          f"the file <custom><numeric name=\"max_joint_speed\" data=\"...\"/> and <numeric "
                          f"name=\"max_joint_acceleration\" data=\"...\"/>, {r.n} values > 0 each, one per joint of "
                          f"robot.joints ({', '.join(r.joints)})")
    return np.asarray(r.speed_limit, float), np.asarray(r.accel_limit, float)


def min_durations(path, speed, accel, speed_scale: float, order: int) -> np.ndarray:
    """The shortest duration of each rest-to-rest segment between consecutive rows of `path` [s] with
    peak speed <= speed_scale speed and peak acceleration <= speed_scale accel on every joint."""
    s1, s2 = peaks(order)
    delta = np.abs(np.diff(np.asarray(path, float), axis=0))
    t_v = s1 * delta / (speed_scale * speed)
    t_a = np.sqrt(s2 * delta / (speed_scale * accel))
    return np.max(np.maximum(t_v, t_a), axis=1)


def joint_path(task) -> np.ndarray:
    """home, each joint waypoint, and home again with return_home: the rows the segments join (m+1, n)."""
    rows = [task.home, *task.joints] + ([task.home] if task.return_home else [])
    return np.array(rows, float)


def task_segments(task):
    """The trajectory.Segments of a resolved task: one per consecutive pair of joint_path, a dwell
    after each waypoint."""
    from .trajectory import Segments

    path = joint_path(task)
    durations = np.array(task.durations, float)
    starts = np.zeros(len(durations))
    for i in range(1, len(durations)):
        starts[i] = starts[i - 1] + durations[i - 1] + task.dwell
    return Segments(starts, durations, path[:-1].copy(), np.diff(path, axis=0), task.order)


def resolve(task, r):
    """The task with its joints (IK, unless given: then checked by forward kinematics) and durations
    (the shortest within the scaled limits; given ones must be those) filled in."""
    import dataclasses

    if len(task.home) != r.n:
        raise ConfigError(f"task.home: the {r.name} has {r.n} joints; expected {r.n} numbers, got {len(task.home)}")
    check_range(r, task.home, "task.home")
    kin = kinematics(r)
    target_rot = kin.flange(np.asarray(task.home))[1] if task.orientation is None else _rot(task.orientation)
    if task.joints is None:
        joints, _ = solve_ik(r, task.home, task.waypoints, task.orientation)
        joints = tuple(tuple(float(v) for v in q) for q in joints)
    else:
        joints = task.joints
        if len(joints) != len(task.waypoints):
            raise ConfigError(f"task.joints: {len(joints)} joint waypoints for {len(task.waypoints)} waypoints; "
                              "delete task.joints to have them solved")
        for i, q in enumerate(joints):
            if len(q) != r.n:
                raise ConfigError(f"task.joints[{i}]: the {r.name} has {r.n} joints; got {len(q)} numbers")
            check_range(r, q, f"task.joints[{i}]")
        res = residuals(r, joints, task.waypoints, target_rot)
        for i, (e_p, e_r) in enumerate(res):
            if e_p > POSITION_TOL or e_r > ORIENTATION_TOL:
                raise ConfigError(f"task.joints[{i}]: the flange there is {e_p * 1e3:.3g} mm, {e_r * 1e3:.3g} mrad off "
                                  f"task.waypoints[{i}] (tolerances {POSITION_TOL * 1e3:g} mm, "
                                  f"{ORIENTATION_TOL * 1e3:g} mrad); delete task.joints to have them solved")
    speed, accel = limits(r)
    rows = joint_path(dataclasses.replace(task, joints=joints))
    shortest = tuple(float(v) for v in min_durations(rows, speed, accel, task.speed_scale, task.order))
    if task.durations is not None and tuple(task.durations) != shortest:
        given = tuple(task.durations)
        if len(given) != len(shortest):
            raise ConfigError(f"task.durations: {len(given)} durations for the task's {len(shortest)} segments; the "
                              "durations are derived, delete task.durations")
        i = next(i for i, (a, b) in enumerate(zip(given, shortest, strict=True)) if a != b)
        raise ConfigError(f"task.durations[{i}]: {given[i]} s is not the segment's duration at speed_scale "
                          f"{task.speed_scale} ({shortest[i]} s): the durations are derived, delete task.durations")
    return dataclasses.replace(task, joints=joints, durations=shortest)


def flange_path(cfg, n: int = 500) -> tuple[np.ndarray, np.ndarray]:
    """(times [s] (n,), flange positions [m] (n, 3)) of the scenario's desired motion, unfrozen, from 0 to
    its end (a task's, or T_f), by forward kinematics of trajectory.reference."""
    from .robots import robot
    from .settling import flange_positions
    from .trajectory import reference, segments

    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        raise ConfigError(f"flange_path: n must be a whole number >= 2, got {n!r}")
    r = robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit)
    kin = kinematics(r)
    times = np.linspace(0.0, segments(cfg).t_final, n)
    return times, flange_positions(kin.model, kin.qpos_idx, reference(cfg, times), r.flange_site)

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
  exact: T = max_j max(S1 |delta_j| / (a v_j), sqrt(S2 |delta_j| / (a acc_j))), a = speed_scale
  (times the segment's factor of segment_speed_scales, where given).
  A dwell at each waypoint; with ``return_home``, a last segment back to home.

The IK result (``joints``) and the segment durations (``durations``) are part of the resolved
config (scenario.config.TaskConfig), so that the scenario.toml written beside a run reproduces it.
docs/design-notes.md, "Tasks", gives the choices and their sources.

Or ``task.program``: a URScript program (robots.program.task) run from home; its one derived value is its run
time (task.durations, one number), and its segments are the planned trajectory's (robots.motion).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..core.errors import ConfigError
from ..sim.trajectory import Segments, time_scaling
from .ik import ORIENTATION_TOL, POSITION_TOL, check_range, residuals, solve_ik
from .kinematics import kinematics, quat_to_mat
from .program import task as program_task

#: The waypoint task's fields that a program task leaves at their defaults: (name, default).
WAYPOINT_ONLY = (("orientation", None), ("speed_scale", 0.5), ("dwell", 0.0), ("order", 6), ("return_home", True),
                 ("joints", None))

#: How far a derived value written in a file (task.durations) may be from the value derived again, relative [1].
#: Each is a sum of square roots and quotients of the joint path and the robot's limits, computed in float64: the
#: same file derives it again to within a few units in the last place (2e-16 relative), not always bit for bit (a
#: copy of a model, another machine's libm or BLAS: 7e-16 seen on a UR5e pick and place). 1e-9 is 10^6 such
#: roundings, and far below any real change of the task: a duration 1e-9 relative longer is 1 ns on a 1 s segment,
#: a millionth of a timestep; a changed waypoint, limit or speed scale moves it by 1e-4 and more.
DERIVED_RTOL = 1e-9


def same_derived(given: float, derived: float) -> bool:
    """Whether a derived value given in a file is the value derived again, within rounding (DERIVED_RTOL)."""
    return math.isclose(given, derived, rel_tol=DERIVED_RTOL, abs_tol=0.0)


@functools.lru_cache(maxsize=8)
def peaks(order: int) -> tuple[float, float]:
    """(max |s'|, max |s''|) of the time scaling on [0, 1], at the roots of s'' and s''' (closed form)."""
    from numpy.polynomial import polynomial as P


    _, c1, c2 = time_scaling(order)
    c3 = P.polyder(c2)

    def peak(c, dc):
        roots = [x.real for x in P.polyroots(dc) if abs(x.imag) < 1e-12 and 0.0 <= x.real <= 1.0]
        return float(max(abs(P.polyval(x, c)) for x in roots + [0.0, 1.0]))

    return peak(c1, c2), peak(c2, c3)


def limits(r) -> tuple[np.ndarray, np.ndarray]:
    """The robot's joint speed [rad/s] and acceleration [rad/s^2] limits (the model file's, robots/registry.py)."""
    if r.speed_limit is None or r.accel_limit is None:
        missing = [n for n, v in (("max_joint_speed", r.speed_limit), ("max_joint_acceleration", r.accel_limit))
                   if v is None]
        raise ConfigError(f"task: the robot of {r.path.name} has no {' and no '.join(missing)} table; a task times "
                          "its segments with the rated joint speeds [rad/s] and acceleration limits [rad/s^2]: give "
                          f"the file <custom><numeric name=\"max_joint_speed\" data=\"...\"/> and <numeric "
                          f"name=\"max_joint_acceleration\" data=\"...\"/>, {r.n} values > 0 each, one per joint of "
                          f"robot.joints ({', '.join(r.joints)})")
    return np.asarray(r.speed_limit, float), np.asarray(r.accel_limit, float)


def min_durations(path, speed, accel, speed_scale, order: int) -> np.ndarray:
    """The shortest duration of each rest-to-rest segment between consecutive rows of `path` [s] with
    peak speed <= speed_scale speed and peak acceleration <= speed_scale accel on every joint.
    `speed_scale` is one number, or one per segment (a column: task.speed_scale x segment_speed_scales)."""
    s1, s2 = peaks(order)
    delta = np.abs(np.diff(np.asarray(path, float), axis=0))
    if not np.isscalar(speed_scale):
        speed_scale = np.asarray(speed_scale, float)[:, None]
    t_v = s1 * delta / (speed_scale * speed)
    t_a = np.sqrt(s2 * delta / (speed_scale * accel))
    return np.max(np.maximum(t_v, t_a), axis=1)


def segment_scales(task):
    """The fraction of the joint limits each segment runs at: task.speed_scale (one number) when
    segment_speed_scales is unset (the durations then exactly as before), else speed_scale x each factor."""
    if task.segment_speed_scales is None:
        return task.speed_scale
    return np.array([task.speed_scale * f for f in task.segment_speed_scales], float)


def joint_path(task) -> np.ndarray:
    """home, each joint waypoint, and home again with return_home: the rows the segments join (m+1, n)."""
    rows = [task.home, *task.joints] + ([task.home] if task.return_home else [])
    return np.array(rows, float)


def task_segments(task):
    """The trajectory.Segments of a resolved task: one per consecutive pair of joint_path, a dwell
    after each waypoint."""
    path = joint_path(task)
    durations = np.array(task.durations, float)
    starts = np.zeros(len(durations))
    for i in range(1, len(durations)):
        starts[i] = starts[i - 1] + durations[i - 1] + task.dwell
    return Segments(starts, durations, path[:-1].copy(), np.diff(path, axis=0), task.order)


def check_program_task(task) -> None:
    """TaskConfig's check of a program task: task.program a file path, task.waypoints unset, the waypoints' own
    fields at their defaults, task.durations (derived) one run time [s]."""
    if task.program is not None and task.waypoints is not None:
        raise ConfigError("task: both task.waypoints and task.program are given; a task is one of them: Cartesian "
                          "waypoints (joined by the time scaling) or a robot program's moves")
    if task.program is None:
        raise ConfigError("task.waypoints: expected a list of [x, y, z] positions [m] (or task.program, a robot "
                          "program), got none")
    if not isinstance(task.program, str) or not task.program.strip() or any(ord(c) < 32 for c in task.program):
        raise ConfigError(f"task.program: expected the path of a URScript file (.script), got {task.program!r}")
    given = [f"task.{name} = {getattr(task, name)!r}" for name, default in WAYPOINT_ONLY
             if getattr(task, name) != default]
    if given:
        raise ConfigError(f"task: {', '.join(given)} applies to waypoints, not to a program (task.program): the "
                          "program's moves set the path and their speeds; delete it")
    if task.durations is not None:
        d = task.durations
        if isinstance(d, (int, float)) and not isinstance(d, bool):
            d = (d,)
        if not (isinstance(d, (list, tuple)) and len(d) == 1 and isinstance(d[0], (int, float))
                and not isinstance(d[0], bool) and math.isfinite(d[0]) and d[0] > 0):
            raise ConfigError(f"task.durations: a program's is one number, its run time [s] > 0 (derived: delete it), "
                              f"got {task.durations!r}")
        object.__setattr__(task, "durations", (float(d[0]),))
    f = task.segment_speed_scales
    if f is not None:  # a program's: one factor per move on its v and a (robots.program.task.scaled)
        f = (f,) if isinstance(f, (int, float)) and not isinstance(f, bool) else f
        if not (isinstance(f, (list, tuple)) and f and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                           and math.isfinite(x) and 0 < x <= 1 for x in f)):
            raise ConfigError(f"task.segment_speed_scales: {task.segment_speed_scales!r}; a program's is one factor "
                              "per move, each in (0, 1]: the move's v and a times it (t divided by it)")
        object.__setattr__(task, "segment_speed_scales", tuple(float(x) for x in f))


def program_end(task) -> float:
    """A program task's end [s]: its run time as planned (resolved tasks only)."""
    if task.durations is None:
        raise ConfigError("task.program: the program's run time is known once the scenario is resolved "
                          "(scenario.resolve)")
    return float(task.durations[0])


def program_trajectory(task, r, dt: float):
    """The planned trajectory (robots.moves.Trajectory) of a program task for robot r at the timestep dt [s], each
    move's v and a times its task.segment_speed_scales factor where given."""
    return program_task.planned(task.program, r, task.home, dt, task.segment_speed_scales)


def program_outline(task, r, dt: float):
    """``program_trajectory``'s run time, windows and last sample (robots.program.task.Outline), from the plan
    this process made of the same task if any (kept for every plan, where the samples are kept for a few)."""
    return program_task.outline(task.program, r, task.home, dt, task.segment_speed_scales)


def resolve_program(task, r, dt: float):
    """A program task with its run time (task.durations: one number) filled in; a given one must be it."""
    import dataclasses

    end = program_outline(task, r, dt).t_final
    if task.durations is not None and not same_derived(task.durations[0], end):
        raise ConfigError(f"task.durations: {task.durations[0]} s is not the run time of the program "
                          f"{task.program} ({end} s at the timestep {dt} s): the program, "
                          "task.segment_speed_scales or the timestep changed; the run time is derived, delete "
                          "task.durations")
    return dataclasses.replace(task, durations=(end if task.durations is None else task.durations[0],))


def task_payload(task) -> tuple[float, tuple[float, float, float]]:
    """The payload a task's program sets (the heaviest set_payload: robots.program.task.payload), m [kg] and cog [m]
    in the tool flange frame; (0, 0) for waypoints and a program without one."""
    if task is None or task.program is None:
        return 0.0, (0.0, 0.0, 0.0)
    return program_task.payload(program_task.load(task.program))


def task_payloads(task, r, dt: float) -> tuple:
    """A program task's payload in time (robots.program.task.payloads: (from [s] of the task's time, m [kg], cog
    [m] in the tool flange frame) per change); () for waypoints and a program that sets none."""
    if task is None or task.program is None or task_payload(task)[0] <= 0.0:
        return ()
    return program_task.payloads(program_outline(task, r, dt))


def task_tcp(task):
    """The TCP of a task's program (its first move's set_tcp, a moves.Pose in the tool flange frame); None for
    waypoints (the flange site) and a program without set_tcp."""
    if task is None or task.program is None:
        return None
    pose = program_task.tcp(program_task.load(task.program))
    return None if not any(pose.values) else pose


def final_joints(task, r, dt: float) -> tuple[float, ...]:
    """Where a resolved task ends [rad]: its last joint waypoint (home with return_home), a program's last sample."""
    if task.program is not None:
        return program_outline(task, r, dt).q_end
    return tuple(float(v) for v in joint_path(task)[-1])


def resolve(task, r):
    """The task with its joints (IK, unless given: then checked by forward kinematics) and durations
    (the shortest within the scaled limits; given ones must be those) filled in. A segment's limits are
    scaled by task.speed_scale times its task.segment_speed_scales factor (1 where unset)."""
    import dataclasses

    if len(task.home) != r.n:
        raise ConfigError(f"task.home: the {r.name} has {r.n} joints; expected {r.n} numbers, got {len(task.home)}")
    check_range(r, task.home, "task.home")
    kin = kinematics(r)
    target_rot = kin.flange(np.asarray(task.home))[1] if task.orientation is None else quat_to_mat(task.orientation)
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
    scale = segment_scales(task)
    shortest = tuple(float(v) for v in min_durations(rows, speed, accel, scale, task.order))
    if task.durations is not None:
        given = tuple(task.durations)
        if len(given) != len(shortest):
            raise ConfigError(f"task.durations: {len(given)} durations for the task's {len(shortest)} segments; the "
                              "durations are derived, delete task.durations")
        bad = [i for i, (a, b) in enumerate(zip(given, shortest, strict=True)) if not same_derived(a, b)]
        if bad:
            i = bad[0]
            raise ConfigError(f"task.durations[{i}]: {given[i]} s is not the segment's duration at speed_scale "
                              f"{task.speed_scale} x segment factor ({shortest[i]} s, compared within a relative "
                              f"{DERIVED_RTOL:g}, rounding): the durations are derived, delete task.durations")
        shortest = given  # the file's own values (within rounding of these): its run is the one it records
    return dataclasses.replace(task, joints=joints, durations=shortest)



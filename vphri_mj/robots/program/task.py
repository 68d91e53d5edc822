"""A robot program as a scenario's task (``[task] program = "pick.script"``): the file read and planned once per
process, and the planned trajectory (robots.moves.plan, sampled at the scenario's timestep) in the two forms the
rest of the code takes, the engine's segments and a trajectory evaluated from Python.

The engine (sim.trajectory) runs rest-to-rest pieces q0 + s(tau) delta with one time law s for all of them. A
program's trajectory is given as one linear piece (s(tau) = tau) per sample k, centred on it: from (k - 1/2) dt
for dt, q0 = q_k - qd_k dt/2, delta = qd_k dt, so that at the engine's own ticks (t = k dt, the middle of piece
k) the reference is the planned q_k and qd_k exactly. Each piece carries the plan's acceleration at its sample
(qdd_k: the profile's for a movej, central differences of the exact qd for Cartesian moves), which the engine
gives as qdd_d (sim.trajectory, ``accel``), so the controller's inverse-dynamics feedforward has its M(q) qdd
term (docs/programs.md, "A program as the task"). The last piece ends at the program's last sample, at rest.
``SampledTrajectory`` is the same plan with its qdd, for Python (the derived gains' peak load, figures, the flange
path).
"""

from __future__ import annotations

import dataclasses
import functools
import threading
from pathlib import Path

import mujoco
import numpy as np

from ...core.errors import ConfigError
from ...core.provenance import sha256
from ..ik import check_range
from ..kinematics import kinematics
from .arm import FLANGE_TO_TOOL0
from .parse import Program, ProgramError, parse
from .plan import Trajectory, plan
from .statements import Move, Pose, SetPayload, SetTcp

#: The linear time law of a program's pieces: s = tau, s' = 1, s'' = 0 (numpy.polynomial order).
LINEAR = (np.array([0.0, 1.0]), np.array([1.0]), np.array([0.0]))
#: Segments.order of a program's pieces (the linear law; not one of the paper's polynomials).
LINEAR_ORDER = 1


@functools.lru_cache(maxsize=16)
def _read(path: str, mtime_ns: int, size: int) -> Program:
    return parse(Path(path).read_text(encoding="utf-8"))


def load(path) -> Program:
    """The program in the file `path` (robots.urscript.parse); a ConfigError naming the file and the line."""
    p = Path(path)
    try:
        found = p.is_file()
        st = p.stat() if found else None
    except OSError as exc:
        raise ConfigError(f"task.program: {str(path)!r} is not a usable file path ({exc.strerror})") from None
    if not found:
        raise ConfigError(f"task.program: the program file {str(path)!r} does not exist (a .script file; a relative "
                          "path is read from the scenario file's folder)")
    try:
        return _read(str(p.resolve()), st.st_mtime_ns, st.st_size)
    except UnicodeDecodeError as exc:
        raise ConfigError(f"task.program: {p}: not UTF-8 text ({exc})") from None
    except ProgramError as exc:
        raise ProgramError(f"task.program: {p}: {exc}") from None


def record(path) -> dict:
    """What identifies a program file in a result's provenance (run.json, assessment.json): {"program_file": its
    absolute path, "program_sha256": the SHA-256 of its bytes (None if it cannot be read)}, so that a result names
    the exact program it ran even where the file at that path has changed since."""
    p = Path(path).resolve()
    return {"program_file": str(p), "program_sha256": sha256(p)}


def payload(program: Program) -> tuple[float, tuple[float, float, float]]:
    """The heaviest payload the program sets (set_payload: m [kg], cog [m] in the flange frame); (0, 0) without
    one. The model is compiled with it (run.scene.add_payload); a run carries each in its time (``payloads``,
    sim.payload), and the ISO/TS 15066 formula counts it where no contact gives a time (the conservative mass,
    m_R = M/2 + m_L)."""
    sets = [s for s in program.statements if isinstance(s, SetPayload)]
    if not sets:
        return 0.0, (0.0, 0.0, 0.0)
    best = max(sets, key=lambda s: s.mass)  # the first of equal masses
    return float(best.mass), tuple(float(c) for c in best.cog)


def payloads(traj: Trajectory | Outline) -> tuple[tuple[float, float, tuple[float, float, float]], ...]:
    """The payload a planned program carries, in time: (from [s] on the program's clock, m [kg], cog [m] in the
    flange frame) per change, the first from 0 (the first move's payload: set before it); a change where the
    first move after its set_payload line starts (its window's start). A set_payload after the last move changes
    nothing that moves."""
    out: list[tuple[float, float, tuple[float, float, float]]] = []
    for w in traj.windows:
        m, cog = float(w.payload[0]), tuple(float(c) for c in w.payload[1])
        if not out:
            out.append((0.0, m, cog))
        elif (m, cog) != out[-1][1:]:
            out.append((float(w.start), m, cog))
    return tuple(out)


def tcp(program: Program) -> Pose:
    """The TCP of the program's first move (set_tcp before it, in the flange frame; the flange without one): the
    point whose speed a run reports (analysis.pfl)."""
    active = Pose((0.0,) * 6)
    for s in program.statements:
        if isinstance(s, SetTcp):
            active = s.pose
        elif isinstance(s, Move):
            break
    return active


@dataclasses.dataclass(frozen=True)
class Outline:
    """What a planned program is besides its samples: its run time [s], each move's window (robots.moves: its
    start, end, name, line and payload), its last joint sample [rad] and each move's peak TCP speed. Resolving a
    scenario's task (the run time, the last joints), its segments' windows, its payload in time and an
    assessment's TCP speeds read only these."""

    t_final: float
    windows: tuple
    q_end: tuple[float, ...]
    tcp_peaks_mm_s: tuple[float, ...]  # each move's peak TCP speed over its motion [mm/s] (``tcp_peaks_mm_s``)


def tcp_peaks_mm_s(traj: Trajectory) -> tuple[float, ...]:
    """Each move's peak TCP speed over its motion [mm/s], of the planned program (its TCP path, central
    differences at the control step)."""
    speed, t = traj.tool_speed() * 1e3, traj.time
    return tuple(float(speed[(t >= w.start - 1e-9) & (t <= w.end + 1e-9)].max(initial=0.0)) for w in traj.windows)


def outline_of(traj: Trajectory) -> Outline:
    """A plan's Outline."""
    return Outline(traj.t_final, tuple(traj.windows), tuple(float(v) for v in traj.q[-1]), tcp_peaks_mm_s(traj))


#: Every plan's Outline this process made, by _planned's key: a few kB each, never evicted, so that an assessment
#: (dozens of searches, each resolving its runs and reading their windows) plans each set of factors once; the
#: full samples (megabytes for a long program) stay in _planned's few-entry cache. A plan is a pure function of
#: its key (the parsed program, the robot, home, dt, the factors), so a kept outline is the plan's exactly.
_OUTLINES: dict[tuple, Outline] = {}
_OUTLINES_LOCK = threading.Lock()


@functools.lru_cache(maxsize=8)
def _planned(program: Program, r, home: tuple[float, ...], dt: float, scales: tuple | None = None) -> Trajectory:
    traj = _plan(program, r, home, dt, scales)
    with _OUTLINES_LOCK:
        _OUTLINES[(program, r, home, dt, scales)] = outline_of(traj)
    return traj


def _plan(program: Program, r, home: tuple[float, ...], dt: float, scales: tuple | None) -> Trajectory:
    if scales is None:
        return plan(r, program.statements, np.asarray(home, float), dt=dt)
    base = _planned(program, r, home, dt)
    if len(scales) != len(base.windows):
        raise ConfigError(f"task.segment_speed_scales: {len(scales)} factors for the program's {len(base.windows)} "
                          f"moves ({', '.join(w.name for w in base.windows)}); one per move, each in (0, 1]")
    return plan(r, scaled(program.statements, base, scales), np.asarray(home, float), dt=dt)


def scaled(statements, base: Trajectory, scales) -> tuple:
    """The statements with move i's (base.windows[i]: the moves as planned, skipped ones left out) v and a times
    scales[i] and its t divided by it: the same path, each move slower by its factor."""
    factor = {w.line: f for w, f in zip(base.windows, scales, strict=True)}
    if None in factor or len(factor) != len(base.windows):
        raise ConfigError("task.segment_speed_scales: the program's moves need one line each (a program file's)")
    out = []
    for s in statements:
        f = factor.get(s.line) if isinstance(s, Move) else None
        out.append(s if f is None or f == 1.0 else dataclasses.replace(s, v=s.v * f, a=s.a * f, t=s.t / f))
    return tuple(out)


def planned(path, r, home, dt: float, scales=None) -> Trajectory:
    """The program of file `path` planned for robot `r` (a registry.Robot) from the joints `home` [rad], sampled
    every dt [s], move i's v and a times scales[i] where given (``scaled``); once per process for the same file,
    robot, home, dt and scales (the last few of them: a plan of a long program holds megabytes)."""
    key = _key(path, r, home, dt, scales)
    try:
        traj = _planned(*key)
    except ConfigError as exc:
        raise type(exc)(f"task.program: {Path(path).name}: {exc}") from None
    if not traj.windows:
        raise ConfigError(f"task.program: {Path(path).name} holds no move (movej, movel, movep, movec): a task moves")
    return traj


def outline(path, r, home, dt: float, scales=None) -> Outline:
    """``planned``'s Outline (run time, windows, last sample, TCP peaks): kept for every plan this process made, so
    asking again never plans again; the first time, ``planned`` (which keeps it)."""
    key = _key(path, r, home, dt, scales)
    with _OUTLINES_LOCK:
        found = _OUTLINES.get(key)
    if found is None:
        traj = planned(path, r, home, dt, scales)
        with _OUTLINES_LOCK:
            found = _OUTLINES.get(key)
        found = found or outline_of(traj)  # the samples' cache had it, the outlines not (emptied): made again
    return found


def _key(path, r, home, dt: float, scales) -> tuple:
    """_planned's key of a program file's plan (the file read: robots.program.task.load), home checked."""
    program = load(path)
    home = tuple(float(v) for v in home)
    if len(home) != r.n:
        raise ConfigError(f"task.home: the {r.name} has {r.n} joints; expected {r.n} numbers, got {len(home)}")
    check_range(r, home, "task.home")
    return program, r, home, float(dt), None if scales is None else tuple(float(f) for f in scales)


def segments(traj: Trajectory):
    """The engine's pieces of a planned program (module docstring): (starts, durations, q0, delta, accel)
    [s, rad, rad/s^2]."""
    n, dt = len(traj.time), traj.dt
    k = np.arange(n, dtype=float)
    starts = (k - 0.5) * dt
    durations = np.full(n, dt)
    durations[-1] = 0.5 * dt  # the last piece ends at the last sample: the program's end, at rest
    delta = traj.qd * dt
    delta[-1] = 0.0
    q0 = traj.q - 0.5 * delta
    q0[-1] = traj.q[-1]
    accel = traj.qdd.copy()
    accel[-1] = 0.0  # at rest
    return starts, durations, q0, delta, accel


class SampledTrajectory:
    """A planned program evaluated like sim.trajectory.PiecewiseTrajectory (``evaluate(t, q, qd, qdd, rate)``):
    q, qd and qdd interpolated linearly between the samples; held at the ends."""

    def __init__(self, traj: Trajectory):
        self.traj = traj
        self.t_final = traj.t_final

    def evaluate(self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, rate: float = 1.0) -> None:
        tr = self.traj
        x = min(max(float(t) / tr.dt, 0.0), len(tr.time) - 1.0)
        i = min(int(x), len(tr.time) - 2)
        f = x - i
        q[:] = tr.q[i] + f * (tr.q[i + 1] - tr.q[i])
        qd[:] = rate * (tr.qd[i] + f * (tr.qd[i + 1] - tr.qd[i]))
        qdd[:] = rate * rate * (tr.qdd[i] + f * (tr.qdd[i + 1] - tr.qdd[i]))


def flange_point(r, point) -> tuple[str, np.ndarray]:
    """Where a point given in UR's tool flange frame (DH frame 6: set_tcp's and set_payload's frame) [m] sits on the
    robot: (the name of the flange site's body, the point in that body's frame [m])."""
    kin = kinematics(r)
    model, site = kin.model, kin.site
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(model.site_quat[site], float))
    in_site = FLANGE_TO_TOOL0.get(r.name, np.eye(3)) @ np.asarray(point, float)
    body = model.body(int(model.site_bodyid[site])).name
    return body, np.asarray(model.site_pos[site], float) + rot.reshape(3, 3) @ in_site

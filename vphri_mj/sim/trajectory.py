"""The desired trajectory (paper §5, Fig. 5) and the time-freezing selector (Eq. 16-19).

Time scaling: q_d(t) = q0 + s(t / T_f) (qf - q0), s a polynomial on [0, 1] with s(0) = 0,
s(1) = 1 and these boundary conditions (``order``):

- 5: s' = s'' = 0 at both ends (the quintic): s = 10 t^3 - 15 t^4 + 6 t^5
- 6: the paper's sixth order: s' = s'' = 0 at both ends and s''' = 0 at the start:
     s = 15 t^4 - 24 t^5 + 10 t^6 (peak speed at 0.6 T_f)
- 7: s' = s'' = s''' = 0 at both ends: s = 35 t^4 - 84 t^5 + 70 t^6 - 20 t^7

Time sampling and strategy selector (Eq. 16-19), in whole steps so that "t_i1 equals t_i2" is
exact: t_i2 counts every step (Eq. 19); t_i1 counts only steps with fs = 1 (Eq. 16); both stop at
T_f. The interpolation time is t_i2 while they agree and t_i1 once they differ. Whether a
detection stops t_i1 for good, for a while, or never is the reaction's (codes.Reaction).

The speed override (the robot's path control, sim/pathcontrol.py, sets it): a step with fs = 1 advances the
interpolation time by s dt instead of dt, s in (0, 1] (``override``: s and ds/dt); the time it lost (``lag``,
in steps) is subtracted from the selected clock, the rate is fs s (the desired speed s qd, the acceleration
s^2 qdd + ds/dt qd / s), and the task ends when the interpolation time reaches T_f. With s = 1 throughout (no
path control) the lag stays exactly 0 and every number is the unscaled clocks'.

A task (vphri_mj.robots.task) is several such polynomials rest to rest, segment i from its start time
for its duration, holding its end in between (a dwell); a joint-space scenario is one segment from
0 s. The clocks below run on the whole piecewise time, so the freeze acts on the task's time.

A sampled trajectory (a robot program, robots.program.task) is one linear piece per sample with its own
acceleration (``accel``, one row per piece): the desired acceleration is the piece's row times rate^2 rather
than the time law's s'' (which is 0 for a linear piece). A polynomial task has no rows (shape (0, n)) and its
numbers are the time law's alone.

The loop's component: ``build_for`` from the config, then per step ``desired`` (the reference at the
selector's time) and, once the detection is known, ``advance``. ``PolynomialTrajectory`` and
``TimeSelector`` are the same compiled code for use from Python (figures, tests).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..core.errors import ConfigError
from . import kernels as K
from .codes import REACTIONS, Reaction
from .jit import jit

#: Coefficients of s(t) = sum c_i t^i, i = 0..order.
_SCALINGS = {
    5: (0, 0, 0, 10, -15, 6),
    6: (0, 0, 0, 0, 15, -24, 10),
    7: (0, 0, 0, 0, 35, -84, 70, -20),
}


def time_scaling(order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients of s, s' and s'' (numpy.polynomial order: lowest power first)."""
    if order not in _SCALINGS:
        raise ConfigError(f"trajectory.order: must be one of {sorted(_SCALINGS)}, got {order}")
    c = np.array(_SCALINGS[order], dtype=float)
    c1 = np.polynomial.polynomial.polyder(c)
    c2 = np.polynomial.polynomial.polyder(c1)
    return c, c1, c2


class Params(NamedTuple):
    starts: np.ndarray  # each segment's start on the interpolation time [s] (m,)
    durations: np.ndarray  # each segment's duration [s] (m,)
    q0: np.ndarray  # each segment's start [rad] (m, n)
    delta: np.ndarray  # each segment's end minus its start [rad] (m, n)
    t_final: float  # the end of the last segment [s]: T_f of a joint-space scenario
    c: np.ndarray  # s, s', s'' coefficients
    c1: np.ndarray
    c2: np.ndarray
    accel: np.ndarray  # a sampled trajectory's acceleration per piece [rad/s^2] (m, n); (0, n): the time law's
    dt: float  # one count of the clocks [s]
    n_final: int  # T_f in steps: both clocks stop there
    hold: int  # freeze-release: steps below the threshold before resuming
    reaction: int  # codes.Reaction


class State(NamedTuple):
    n1: np.ndarray  # t_i1 in steps (1 value, int64): counts steps with fs = 1
    n2: np.ndarray  # t_i2 in steps: counts every step
    fs: np.ndarray  # this step's fs (Eq. 16)
    latched: np.ndarray  # 1 from a detection until a release (or for good)
    quiet: np.ndarray  # freeze-release: steps since the last detection
    lag: np.ndarray  # the interpolation time the speed override took [steps] (1 value, float)
    override: np.ndarray  # the speed override s [1] and its rate ds/dt [1/s] (2 values): set by the path control


def build(q0, qf, t_final: float, order: int, dt: float, reaction: str = "freeze",
          release_hold: float = 0.0) -> tuple[Params, State]:
    """One joint-space segment q0 -> qf over [0, t_final] (the paper's motion)."""
    q0 = np.asarray(q0, dtype=float)
    return build_segments([0.0], [t_final], [q0], [np.asarray(qf, dtype=float) - q0], order, dt, reaction,
                          release_hold)


def build_segments(starts, durations, q0, delta, order: int, dt: float, reaction: str = "freeze",
                   release_hold: float = 0.0, accel=None) -> tuple[Params, State]:
    """Segments rest to rest: segment i from q0[i] to q0[i] + delta[i], from starts[i] for durations[i]; with
    `accel` (one row per segment [rad/s^2]) the desired acceleration is its row's (a sampled trajectory)."""
    c, c1, c2 = time_scaling(order)
    starts, durations = np.array(starts, dtype=float), np.array(durations, dtype=float)
    q0, delta = np.array(q0, dtype=float, ndmin=2), np.array(delta, dtype=float, ndmin=2)
    accel = np.zeros((0, q0.shape[1])) if accel is None else np.array(accel, dtype=float, ndmin=2)
    if accel.shape[0] not in (0, q0.shape[0]) or accel.shape[1] != q0.shape[1]:
        raise ConfigError(f"trajectory: accel has shape {accel.shape}; one row per segment, {q0.shape} expected")
    t_final = float(starts[-1] + durations[-1])
    params = Params(starts=starts, durations=durations, q0=q0, delta=delta, t_final=t_final, c=c, c1=c1, c2=c2,
                    accel=accel, dt=float(dt), n_final=int(round(t_final / dt)), hold=int(round(release_hold / dt)),
                    reaction=int(REACTIONS[reaction]))
    one = lambda v: np.full(1, v, dtype=np.int64)  # noqa: E731
    return params, State(n1=one(0), n2=one(0), fs=one(1), latched=one(0), quiet=one(0), lag=np.zeros(1),
                         override=np.array([1.0, 0.0]))


class Segments(NamedTuple):
    """A scenario's desired motion as rest-to-rest segments on the interpolation time."""

    starts: np.ndarray  # [s] (m,)
    durations: np.ndarray  # [s] (m,)
    q0: np.ndarray  # [rad] (m, n)
    delta: np.ndarray  # [rad] (m, n)
    order: int
    accel: np.ndarray | None = None  # a sampled trajectory's acceleration per segment [rad/s^2] (m, n)

    @property
    def t_final(self) -> float:
        return float(self.starts[-1] + self.durations[-1])


@jit
def interpolation_time(p, s):
    """(interpolation time [s], rate): t_i2 while t_i1 = t_i2, else t_i1, less the override's lag; rate fs s,
    0 once frozen or at T_f."""
    n = s.n2[0] if s.n1[0] == s.n2[0] else s.n1[0]
    e = n - s.lag[0]
    rate = float(s.fs[0]) * s.override[0] if e < p.n_final else 0.0
    return e * p.dt, rate


@jit(inline=True)
def desired(p, s, t_i1, t_i2, t_interp, q_d, qd_d, qdd_d):
    """The desired state at the selector's time, and the clocks for the record. Returns (t_i, rate)."""
    t_i, rate = interpolation_time(p, s)
    t_i1[0], t_i2[0], t_interp[0] = s.n1[0] * p.dt, s.n2[0] * p.dt, t_i
    if p.accel.shape[0] == 0:
        K.piecewise(t_i, rate, p.starts, p.durations, p.q0, p.delta, p.c, p.c1, p.c2, q_d, qd_d, qdd_d)
    else:
        K.sampled(t_i, rate, p.starts, p.durations, p.q0, p.delta, p.c, p.c1, p.accel, q_d, qd_d, qdd_d)
    if s.override[1] != 0.0 and rate > 0.0:  # a changing override: d/dt (s u) = s^2 u' + (ds/dt) u
        for i in range(qd_d.shape[0]):
            qdd_d[i] += s.override[1] * qd_d[i] / s.override[0]
    return t_i, rate


@jit(inline=True)
def advance(p, s, detected):
    """Advance both clocks one step (Eq. 16-17, 19) given this step's detection."""
    if p.reaction == Reaction.NONE:
        fs = 1
    elif p.reaction == Reaction.FREEZE_RELEASE:
        if detected:
            s.quiet[0] = 0
            s.latched[0] = 1
        elif s.latched[0]:
            s.quiet[0] += 1
            if s.quiet[0] >= p.hold:
                s.latched[0] = 0
        fs = 0 if s.latched[0] else 1
    else:  # the freeze, and the reactions that latch like it
        if detected:
            s.latched[0] = 1
        fs = 0 if s.latched[0] else 1
    s.fs[0] = fs
    if s.n1[0] - s.lag[0] < p.n_final:  # the override's lost time: the task ends at T_f of interpolation time
        s.n1[0] += fs
        s.lag[0] += fs * (1.0 - s.override[0])
        if s.n1[0] - s.lag[0] > p.n_final:
            s.lag[0] = s.n1[0] - p.n_final
    s.n2[0] = min(s.n2[0] + 1, p.n_final)


class PolynomialTrajectory:
    """q_d, qd_d, qdd_d at an interpolation time t in [0, T_f]; constant outside (kernels.trajectory)."""

    def __init__(self, q0, qf, t_final: float, order: int = 6):
        self.q0 = np.asarray(q0, dtype=float)
        self.delta = np.asarray(qf, dtype=float) - self.q0
        self.t_final = float(t_final)
        self.c, self.c1, self.c2 = time_scaling(order)
        self.order = order

    def evaluate(self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, rate: float = 1.0) -> None:
        """Write q_d, qd_d, qdd_d at interpolation time t, advancing at `rate` s per s (0 when frozen)."""
        K.trajectory(float(t), float(rate), self.t_final, self.q0, self.delta, self.c, self.c1, self.c2, q, qd, qdd)

    def peak_speed(self) -> np.ndarray:
        """max |qd_d| per joint [rad/s]."""
        tau = np.linspace(0, 1, 2001)
        return np.max(np.abs(np.polynomial.polynomial.polyval(tau, self.c1))) * np.abs(self.delta) / self.t_final


class TimeSelector:
    """Eq. 16-19 in whole steps, the loop's own code. ``update(detected)`` once per step; ``time``
    is the interpolation time.

    reaction: "freeze" (fs = 0 for good after the first detection: the paper's "t_i1 is always
    constant ... during and after the impact"), "freeze-release" (fs = 0 while detected and until
    the estimate has stayed below the threshold for `release_hold` s; with 0 this is Eq. 16-17 read
    literally), "none" (fs = 1 always).
    """

    def __init__(self, dt: float, t_final: float, reaction: str = "freeze", release_hold: float = 0.0):
        self.dt = dt
        self.params, self.state = build(np.zeros(1), np.zeros(1), t_final, 6, dt, reaction, release_hold)

    @property
    def t_i1(self) -> float:
        return int(self.state.n1[0]) * self.dt

    @property
    def t_i2(self) -> float:
        return int(self.state.n2[0]) * self.dt

    @property
    def time(self) -> float:
        """The interpolation time the strategy selector picks."""
        return interpolation_time(self.params, self.state)[0]

    @property
    def rate(self) -> float:
        return interpolation_time(self.params, self.state)[1]

    def update(self, detected: bool) -> None:
        advance(self.params, self.state, bool(detected))


class PiecewiseTrajectory:
    """A scenario's segments (``segments``) evaluated like PolynomialTrajectory (kernels.piecewise)."""

    def __init__(self, seg: Segments):
        self.seg = seg
        self.t_final = seg.t_final
        self.c, self.c1, self.c2 = time_scaling(seg.order)
        self._q0, self._delta = np.ascontiguousarray(seg.q0), np.ascontiguousarray(seg.delta)

    def evaluate(self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, rate: float = 1.0) -> None:
        K.piecewise(float(t), float(rate), self.seg.starts, self.seg.durations, self._q0, self._delta, self.c,
                    self.c1, self.c2, q, qd, qdd)



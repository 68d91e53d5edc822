"""Desired trajectory (paper §5, Fig. 5): polynomial time scaling and the time-freezing selector.

Time scaling: q_d(t) = q0 + s(t / T_f) (qf - q0), s a polynomial on [0, 1] with s(0) = 0,
s(1) = 1 and these boundary conditions (``order``):

- 5: s' = s'' = 0 at both ends (the quintic, 15 t^4 ... ): s = 10 t^3 - 15 t^4 + 6 t^5
- 6: the paper's sixth order: s' = s'' = 0 at both ends and s''' = 0 at the start:
     s = 15 t^4 - 24 t^5 + 10 t^6 (peak speed at 0.6 T_f)
- 7: s' = s'' = s''' = 0 at both ends: s = 35 t^4 - 84 t^5 + 70 t^6 - 20 t^7

Time sampling and strategy selector (Eq. 16-19), in whole steps so that "t_i1 equals t_i2" is
exact: t_i2 counts every step (Eq. 19); t_i1 counts only steps with fs = 1 (Eq. 16); both stop at
T_f. The interpolation time is t_i2 while they agree and t_i1 once they differ.
"""

from __future__ import annotations

import numpy as np

from . import kernels as K
from .errors import ConfigError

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


#: The selector's behaviour for each reaction: the reflexes latch like the freeze.
REACTIONS = {"freeze": K.FREEZE, "freeze-release": K.FREEZE_RELEASE, "none": K.NONE, "stop": K.FREEZE,
             "torque-reflex": K.FREEZE, "admittance": K.FREEZE}
REACTION_CODES = {"freeze": K.R_FREEZE, "freeze-release": K.R_RELEASE, "none": K.R_NONE, "stop": K.R_STOP,
                  "torque-reflex": K.R_TORQUE_REFLEX, "admittance": K.R_ADMITTANCE}


def selector_state(dt: float, t_final: float, reaction: str = "freeze", release_hold: float = 0.0) -> np.ndarray:
    """The selector's state array for kernels.selector_update (whole steps)."""
    sel = np.zeros(8, dtype=np.int64)
    sel[K.FS] = 1
    sel[K.HOLD] = int(round(release_hold / dt))
    sel[K.NFINAL] = int(round(t_final / dt))
    sel[K.REACTION] = REACTIONS[reaction]
    return sel


class TimeSelector:
    """Eq. 16-19 in whole steps (kernels.selector_update). ``update(detected)`` once per step; ``time``
    is the interpolation time.

    reaction: "freeze" (fs = 0 for good after the first detection: the paper's "t_i1 is always
    constant ... during and after the impact"), "freeze-release" (fs = 0 while detected and until
    the estimate has stayed below the threshold for `release_hold` s; with 0 this is Eq. 16-17 read
    literally), "none" (fs = 1 always).
    """

    def __init__(self, dt: float, t_final: float, reaction: str = "freeze", release_hold: float = 0.0):
        self.dt = dt
        self.sel = selector_state(dt, t_final, reaction, release_hold)

    @property
    def t_i1(self) -> float:
        return int(self.sel[K.N1]) * self.dt

    @property
    def t_i2(self) -> float:
        return int(self.sel[K.N2]) * self.dt

    @property
    def time(self) -> float:
        """The interpolation time the strategy selector picks."""
        return K.selector_time(self.sel, self.dt)[0]

    @property
    def rate(self) -> float:
        return K.selector_time(self.sel, self.dt)[1]

    def update(self, detected: bool) -> None:
        K.selector_update(self.sel, bool(detected))

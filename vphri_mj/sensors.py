"""Joint sensors as the paper describes them (§6): digital encoders for positions, velocities and
accelerations by numerical differentiation.

With ``resolution`` = None the sensors are ideal: MuJoCo's q, qd and qacc are passed through.
Otherwise q is quantised to multiples of the resolution [rad], qd is the backward difference of
the quantised q and qdd the backward difference of qd.
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError


class JointSensors:
    """Measured q [rad], qd [rad/s], qdd [rad/s^2] of n joints, updated by ``read``."""

    def __init__(self, n: int, dt: float, resolution: float | None = None):
        if resolution is not None and not (np.isfinite(resolution) and resolution > 0):
            raise ConfigError(f"sensors.resolution: must be > 0 [rad] or none (ideal), got {resolution}")
        self.n, self.dt, self.resolution = n, dt, resolution
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.qdd = np.zeros(n)
        self._q_prev = np.zeros(n)
        self._qd_prev = np.zeros(n)

    def quantise(self, q: np.ndarray) -> np.ndarray:
        return q.copy() if self.resolution is None else np.round(q / self.resolution) * self.resolution

    def reset(self, q: np.ndarray, qd: np.ndarray) -> None:
        self.q[:] = self.quantise(q)
        self.qd[:] = qd if self.resolution is None else 0.0
        self.qdd[:] = 0.0
        self._q_prev[:] = self.q
        self._qd_prev[:] = self.qd

    def read(self, q: np.ndarray, qd: np.ndarray, qacc: np.ndarray) -> None:
        if self.resolution is None:
            self.q[:] = q
            self.qd[:] = qd
            self.qdd[:] = qacc
            return
        r, inv_dt = self.resolution, 1.0 / self.dt
        for i in range(self.n):
            qi = round(q[i] / r) * r
            qdi = (qi - self._q_prev[i]) * inv_dt
            self.qdd[i] = (qdi - self._qd_prev[i]) * inv_dt
            self.q[i] = qi
            self.qd[i] = qdi
            self._q_prev[i] = qi
            self._qd_prev[i] = qdi

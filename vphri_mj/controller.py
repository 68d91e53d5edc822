"""The control unit (paper §5, Fig. 4): trajectory, feedforward + PD, estimator and selector.

Per step, given the sensed joint state and the virtual joint:

1. desired state at the selector's interpolation time (trajectory.py);
2. tau_hat = inverse dynamics at the desired state (Eq. 14);
3. command, saturated at the motor torque limits:
   case A (rigid): joint torque u = tau_hat + Kp (q_d - q) + Kd (qd_d - qd);
   case B (flexible): rotor torque tau_m = tau_hat + B qdd_d + Kp (theta_d - theta) + Kd (qd_d - theta_dot),
   with theta_d = q_d + d(tau_hat), the spring deflection that carries tau_hat (so that the link,
   not the rotor, tracks q_d; De Luca's static compensation for elastic joints);
4. measured joint torque tau (A: the command; B: the spring torque F), tau_ext_est = tau - tau_hat
   (Eq. 15), g (Eq. 18), detection (Eq. 17), and the selector's update (Eq. 16, 19).

The controller only sees what it is given; it never reads MjData.
"""

from __future__ import annotations

import numpy as np

from .config import ScenarioConfig
from .estimator import InverseDynamics, map_torque
from .joint import VirtualJoint
from .recording import Signal
from .sensors import JointSensors
from .trajectory import PolynomialTrajectory, TimeSelector


class DeflectionTable:
    """Inverse of the spring's rising branch: the deflection that carries a torque, by table lookup."""

    def __init__(self, joint: VirtualJoint, samples: int = 4001):
        n = joint.n
        self.d_cap = joint._capacity_deflection()
        self.grid = np.linspace(0.0, 1.0, samples)
        self.torque = np.empty((n, samples))
        self.defl = np.empty((n, samples))
        for j in range(n):
            d = self.grid * self.d_cap[j]
            f = np.array([joint.law.torque(np.full(n, x))[j] for x in d])
            self.torque[j] = np.maximum.accumulate(f)  # Eq. 11's jump at d_low makes f dip; keep it monotone
            self.defl[j] = d

    def __call__(self, load: np.ndarray, out: np.ndarray) -> np.ndarray:
        for j in range(load.shape[0]):
            out[j] = np.sign(load[j]) * np.interp(abs(load[j]), self.torque[j], self.defl[j])
        return out


class PaperController:
    """Feedforward + PD with the paper's estimator and time freeze; writes the command into `out`."""

    def __init__(self, cfg: ScenarioConfig, inverse_dynamics: InverseDynamics, joint: VirtualJoint,
                 torque_limit: np.ndarray, dt: float):
        n = joint.n
        tr = cfg.trajectory
        self.trajectory = PolynomialTrajectory(tr.q0, tr.qf, tr.t_final, tr.order)
        self.selector = TimeSelector(dt, tr.t_final, cfg.detection.reaction, cfg.detection.release_hold)
        self.inverse_dynamics = inverse_dynamics
        self.flexible = joint.flexible
        self.rotor_inertia = joint.rotor_inertia if joint.flexible else np.zeros(n)
        self.deflection_table = DeflectionTable(joint) if joint.flexible else None
        self.kp = np.asarray(cfg.controller.kp)
        self.kd = np.asarray(cfg.controller.kd)
        self.feedforward = cfg.controller.feedforward
        self.torque_limit = torque_limit
        self.threshold = cfg.detection.threshold
        self.mapping = cfg.detection.mapping
        self.detect_enabled = cfg.detection.reaction != "none"
        # Outputs, recorded by the loop.
        self.q_d = np.zeros(n)
        self.qd_d = np.zeros(n)
        self.qdd_d = np.zeros(n)
        self.theta_d = np.zeros(n)
        self.tau_hat = np.zeros(n)
        self.tau_measured = np.zeros(n)
        self.tau_ext_est = np.zeros(n)
        self.g = np.zeros(n)
        self.command_saturated = np.zeros(n, dtype=bool)
        self.detected = False
        self.time = np.zeros(3)  # t_i1, t_i2, interpolation time
        self._defl = np.zeros(n)
        self._u = np.zeros(n)

    signals_spec = (
        ("q_d", "rad"), ("qd_d", "rad/s"), ("qdd_d", "rad/s^2"), ("theta_d", "rad"), ("tau_hat", "Nm"),
        ("tau_measured", "Nm"), ("tau_ext_est", "Nm"), ("g", "1"), ("command_saturated", "1"),
    )

    def signals(self) -> list[Signal]:
        n = self.q_d.size
        return [Signal(name, n, unit) for name, unit in self.signals_spec] + [
            Signal("t_i1", 1, "s"), Signal("t_i2", 1, "s"), Signal("t_interp", 1, "s"), Signal("detected", 1, "1")]

    def outputs(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name, _ in self.signals_spec}

    def initial_deflection(self, q: np.ndarray) -> np.ndarray:
        """Case B's static equilibrium at rest at q: the deflection that carries gravity."""
        zero = np.zeros_like(q)
        g = self.inverse_dynamics(q, zero, zero, np.zeros_like(q))
        return self.deflection_table(g, np.zeros_like(q)) if self.flexible else zero

    def __call__(self, t: float, sensors: JointSensors, joint: VirtualJoint, out: np.ndarray) -> None:
        sel = self.selector
        self.time[0], self.time[1], self.time[2] = sel.t_i1, sel.t_i2, sel.time
        self.trajectory.evaluate(sel.time, self.q_d, self.qd_d, self.qdd_d, sel.rate)
        self.inverse_dynamics(self.q_d, self.qd_d, self.qdd_d, self.tau_hat)
        u = self._u
        ff = self.tau_hat if self.feedforward else 0.0
        if self.flexible:
            self.deflection_table(self.tau_hat, self._defl)
            np.add(self.q_d, self._defl, out=self.theta_d)
            u[:] = ff + self.kp * (self.theta_d - joint.theta) + self.kd * (self.qd_d - joint.theta_dot)
            if self.feedforward:
                u += self.rotor_inertia * self.qdd_d
        else:
            self.theta_d[:] = self.q_d
            u[:] = ff + self.kp * (self.q_d - sensors.q) + self.kd * (self.qd_d - sensors.qd)
        np.greater(np.abs(u), self.torque_limit, out=self.command_saturated)
        np.clip(u, -self.torque_limit, self.torque_limit, out=out)
        # Measured joint torque: the command (A) or the spring torque F at this step (B).
        self.tau_measured[:] = joint.spring if self.flexible else out
        np.subtract(self.tau_measured, self.tau_hat, out=self.tau_ext_est)
        map_torque(self.tau_ext_est, self.torque_limit, self.mapping, self.g)
        self.detected = bool(self.detect_enabled and np.any(self.g >= self.threshold))
        sel.update(self.detected)

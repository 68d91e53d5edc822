"""The virtual flexible joint (paper Eq. 8-10): a motor-side rotor per joint and its spring.

The controller commands the rotor torque tau_m; the rotor integrates Eq. 9,

    B theta'' = tau_m - F(theta, q),    F = K(theta - q) (theta - q)   (Eq. 10, K from a law),

and F is written to the real joint as its actuation (Eq. 8). With ``RigidJoint`` there is no
rotor: tau_m goes to the joint unchanged (the paper's case A, Eq. 1-2).

Integration scheme: semi-implicit (symplectic) Euler, the same scheme as MuJoCo's Euler and
implicitfast integrators use for the link when no velocity-dependent forces are present. With
F computed once per step from (theta_k, q_k) and applied with opposite signs to the rotor and the
link, the coupled rotor-spring-link system is integrated symplectically: energy errors stay
bounded and shrink in proportion to dt (tests/test_joint.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import ConfigError
from .stiffness import StiffnessLaw


def rotor_step(theta: np.ndarray, theta_dot: np.ndarray, tau_m: np.ndarray, spring: np.ndarray,
               inv_b: np.ndarray, dt: float) -> None:
    """One semi-implicit Euler step of Eq. 9, in place: w += dt (tau_m - F) / B; theta += dt w."""
    for i in range(theta.shape[0]):
        theta_dot[i] += dt * (tau_m[i] - spring[i]) * inv_b[i]
        theta[i] += dt * theta_dot[i]


def spring_torque(stiffness: np.ndarray, deflection: np.ndarray, torque: np.ndarray) -> None:
    """Eq. 10 in place: torque = K * deflection, with K already evaluated at the deflection."""
    for i in range(deflection.shape[0]):
        torque[i] = stiffness[i] * deflection[i]


def case_armature(motor_armature: Sequence[float], flexible: bool,
                  link_armature: Sequence[float] | float = 0.0) -> np.ndarray:
    """Joint armature for a case [kg m^2].

    Rigid (case A, Eq. 2): the motor's reflected inertia stays on the joint. Flexible (case B,
    Eq. 8-9): it moves to the virtual rotor (B), and the joint keeps only `link_armature`.
    """
    motor = np.asarray(motor_armature, dtype=float)
    if not flexible:
        return motor.copy()
    return np.broadcast_to(np.asarray(link_armature, dtype=float), motor.shape).copy()


class VirtualJoint:
    """Rotor states and spring of n joints; ``actuate`` turns tau_m into joint torques.

    law: the stiffness law (``RigidJoint`` for none); rotor_inertia: B per joint [kg m^2].
    All per-step arrays are preallocated and updated in place.
    """

    def __init__(self, law: StiffnessLaw, rotor_inertia: Sequence[float]):
        b = np.asarray(rotor_inertia, dtype=float)
        if b.ndim != 1 or np.any(b <= 0) or not np.all(np.isfinite(b)):
            raise ConfigError(f"rotor_inertia: must be one positive finite value per joint [kg m^2], got {b.tolist()}")
        self.law = law
        self.n = b.size
        self.rotor_inertia = b
        self._inv_b = 1.0 / b
        self.theta = np.zeros(self.n)
        self.theta_dot = np.zeros(self.n)
        self.deflection = np.zeros(self.n)
        self.stiffness = np.full(self.n, np.inf if law.rigid else 0.0)
        self.spring = np.zeros(self.n)

    @property
    def flexible(self) -> bool:
        return not self.law.rigid

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None, deflection: np.ndarray | None = None) -> None:
        """Put the rotor at theta = q + deflection, theta_dot = qd; evaluate K and F there."""
        qd = np.zeros(self.n) if qd is None else qd
        d = np.zeros(self.n) if deflection is None or not self.flexible else np.asarray(deflection, float)
        self.theta[:] = q + d
        self.theta_dot[:] = qd
        self.deflection[:] = d
        if self.flexible:
            self.law.evaluate(self.deflection, self.stiffness)
            spring_torque(self.stiffness, self.deflection, self.spring)
        else:
            self.spring[:] = 0.0

    def sense(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Evaluate deflection, K and the spring torque F at the sensed link state (Eq. 10-11).

        q, qd: the joint state the controller senses (the virtual spring lives in the controller).
        """
        if not self.flexible:
            self.theta[:] = q
            self.theta_dot[:] = qd
            return
        np.subtract(self.theta, q, out=self.deflection)
        self.law.evaluate(self.deflection, self.stiffness)
        spring_torque(self.stiffness, self.deflection, self.spring)

    def advance(self, tau_m: np.ndarray, dt: float, joint_torque: np.ndarray) -> None:
        """Advance the rotor by dt under tau_m (Eq. 9) and write the joint torque: F, or tau_m if rigid."""
        if not self.flexible:
            joint_torque[:] = tau_m
            self.spring[:] = tau_m
            return
        rotor_step(self.theta, self.theta_dot, tau_m, self.spring, self._inv_b, dt)
        joint_torque[:] = self.spring

    def actuate(self, tau_m: np.ndarray, q: np.ndarray, qd: np.ndarray, dt: float, joint_torque: np.ndarray) -> None:
        """``sense`` then ``advance``: one step of the virtual joint."""
        self.sense(q, qd)
        self.advance(tau_m, dt, joint_torque)

    def static_deflection(self, load: np.ndarray, iterations: int = 60) -> np.ndarray:
        """The deflection d with K(d) d = load per joint, on the law's rising branch (bisection).

        Where the load exceeds the spring's torque capacity, the deflection of the capacity is
        returned (the spring cannot hold more).
        """
        if not self.flexible:
            return np.zeros(self.n)
        load = np.asarray(load, dtype=float)
        cap_d = self._capacity_deflection()
        lo = np.zeros(self.n)
        hi = cap_d.copy()
        mag = np.abs(load)
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            f = self.law.torque(mid)
            below = f < mag
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        return np.sign(load) * 0.5 * (lo + hi)

    def _capacity_deflection(self, d_max: float = np.pi, samples: int = 4001) -> np.ndarray:
        best_f = np.full(self.n, -np.inf)
        best_d = np.zeros(self.n)
        for d in np.linspace(0.0, d_max, samples):
            f = self.law.torque(np.full(self.n, d))
            better = f > best_f
            best_f = np.where(better, f, best_f)
            best_d = np.where(better, d, best_d)
        return best_d

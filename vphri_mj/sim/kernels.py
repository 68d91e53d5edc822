"""The per-step math the components share, written once as plain functions over preallocated
arrays (compiled by jit.py): Eq. 11 and the other stiffness laws, the rotor step, the time
scaling, interpolation, Eq. 18's mapping, saturation. They take and write numpy arrays only,
never MjData, so they are testable on their own.
"""

from __future__ import annotations

import math

import numpy as np

from .codes import Law, Mapping
from .jit import jit


@jit
def copy(src, dst):
    """dst[:] = src for 1-D arrays, as a loop (numba's slice assignment may allocate a temporary)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@jit
def eq11_stiffness(deflection, kmin, kmax, d_low, d_high, out):
    """Paper Eq. 11 on |deflection|, clamped to [kmin, kmax]; writes and returns `out`."""
    for i in range(deflection.shape[0]):
        a = abs(deflection[i])
        if a < d_low:
            k = kmax[i]
        elif a > d_high:
            k = kmin[i]
        else:
            k = kmin[i] * math.sin(4.0 * a) + kmax[i] * math.cos(3.0 * a)
            k = min(max(k, kmin[i]), kmax[i])
        out[i] = k
    return out


@jit
def stiffness(kind, deflection, kmin, kmax, d_low, d_high, k_const, table_d, table_k, out):
    """K(deflection) per joint for a law kind (codes.Law: RIGID inf, PAPER Eq. 11, CONSTANT, TABLE)."""
    if kind == Law.PAPER:
        eq11_stiffness(deflection, kmin, kmax, d_low, d_high, out)
    elif kind == Law.CONSTANT:
        for i in range(out.shape[0]):
            out[i] = k_const[i]
    elif kind == Law.TABLE:
        for i in range(out.shape[0]):
            out[i] = uniform_interp(deflection[i], table_d[0], table_d[-1], table_k[i])
    else:
        for i in range(out.shape[0]):
            out[i] = np.inf
    return out


@jit
def add_spring_damping(spring, damping, theta_dot, qd):
    """The viscous term of a damped virtual spring, in place: F += D_s (theta_dot - qd)."""
    for i in range(spring.shape[0]):
        spring[i] += damping[i] * (theta_dot[i] - qd[i])


@jit
def rotor_step(theta, theta_dot, tau_m, spring, inv_b, dt):
    """One semi-implicit Euler step of Eq. 9, in place: w += dt (tau_m - F) / B; theta += dt w."""
    for i in range(theta.shape[0]):
        theta_dot[i] += dt * (tau_m[i] - spring[i]) * inv_b[i]
        theta[i] += dt * theta_dot[i]


@jit
def polyval(c, x):
    """sum c[i] x^i (Horner)."""
    y = 0.0
    for i in range(c.shape[0] - 1, -1, -1):
        y = y * x + c[i]
    return y


@jit
def position_speed(t, rate, t_final, q0, delta, c, c1, q, qd):
    """The desired q and qd of ``trajectory`` at interpolation time t; returns the normalised time tau and whether
    t is inside the motion (0 < t < t_final), for the acceleration its caller computes."""
    tau = min(max(t / t_final, 0.0), 1.0)
    s, s1 = polyval(c, tau), polyval(c1, tau)
    inside = 0.0 < t < t_final
    v = rate * s1 / t_final if inside else 0.0
    for i in range(q.shape[0]):
        q[i] = q0[i] + s * delta[i]
        qd[i] = v * delta[i]
    return tau, inside


@jit
def trajectory(t, rate, t_final, q0, delta, c, c1, c2, q, qd, qdd):
    """Desired state at interpolation time t (time scaling s of trajectory.py), advancing at `rate`."""
    tau, inside = position_speed(t, rate, t_final, q0, delta, c, c1, q, qd)
    a = rate * rate * polyval(c2, tau) / (t_final * t_final) if inside else 0.0
    for i in range(qdd.shape[0]):
        qdd[i] = a * delta[i]


@jit
def segment(t, starts):
    """The segment a piecewise trajectory is in at time t: the last one that has started (0 before the first).
    A binary search over the starts (non-decreasing: segments follow each other), where a scan over all of them
    cost a program's run (one piece per millisecond: 46 000 for a 46 s program) that many comparisons a step."""
    i = np.searchsorted(starts, t, side="right") - 1
    return i if i > 0 else 0


@jit
def piecewise(t, rate, starts, durations, q0, delta, c, c1, c2, q, qd, qdd):
    """Desired state of a piecewise trajectory at time t: segment i (rows of q0 and delta) runs from
    starts[i] for durations[i] and holds its end until the next one starts (a dwell). One segment
    starting at 0 is ``trajectory`` exactly (t - 0.0 is t)."""
    i = segment(t, starts)
    trajectory(t - starts[i], rate, durations[i], q0[i], delta[i], c, c1, c2, q, qd, qdd)


@jit
def sampled(t, rate, starts, durations, q0, delta, c, c1, accel, q, qd, qdd):
    """``piecewise`` with each segment's own acceleration (row i of accel, times rate^2, inside the segment; 0
    outside it): a sampled trajectory of linear pieces, whose time law has no s''."""
    i = segment(t, starts)
    local = t - starts[i]
    position_speed(local, rate, durations[i], q0[i], delta[i], c, c1, q, qd)  # its qdd is the sampled one below
    a = rate * rate if 0.0 < local < durations[i] else 0.0
    for j in range(qdd.shape[0]):
        qdd[j] = a * accel[i, j]


@jit
def uniform_interp(x, x0, x1, values):
    """Linear interpolation of `values` sampled uniformly on [x0, x1]; clamped at the ends. O(1)."""
    m = values.shape[0] - 1
    s = (x - x0) / (x1 - x0) * m
    if s <= 0.0:
        return values[0]
    if s >= m:
        return values[m]
    i = int(s)
    f = s - i
    return values[i] + f * (values[i + 1] - values[i])


@jit
def static_deflection(load, capacity, table_defl, out):
    """The deflection at which the spring carries `load` per joint: the inverse of its rising branch,
    tabulated uniformly in torque on [0, capacity]; capped at the capacity's deflection."""
    for j in range(load.shape[0]):
        d = uniform_interp(abs(load[j]), 0.0, capacity[j], table_defl[j])
        out[j] = d if load[j] >= 0.0 else -d


@jit
def map_torque(tau_ext, tau_max, mapping, out):
    """Eq. 18. codes.Mapping ABS: |tau_ext| / tau_max; PAPER: literally, (tau + tau_max) / (2 tau_max)."""
    for i in range(out.shape[0]):
        if mapping == Mapping.ABS:
            out[i] = abs(tau_ext[i]) / tau_max[i]
        else:
            out[i] = (tau_ext[i] + tau_max[i]) / (2.0 * tau_max[i])


@jit
def saturate(x, limit, flags):
    """Clip x to [-limit, limit] in place; flags |= clipped."""
    for i in range(x.shape[0]):
        if x[i] > limit[i]:
            x[i] = limit[i]
            flags[i] = 1.0
        elif x[i] < -limit[i]:
            x[i] = -limit[i]
            flags[i] = 1.0

"""The controller's path control: the speed override that keeps a safety limit by slowing the motion along its
path, and the stop predictions it (and the stopping time and distance functions, sim/safety.py) rests on.

Universal Robots' manuals: "Advanced path control software decreases speed or issues a program execution stop if
the robot arm approaches a safety-related limit. Violations of limits will hence only occur in exceptional cases"
(UR3/CB3 user manual v3.10, 2.3); "the speed of the robot arm is automatically adjusted in order to not exceed
any of the entered values minus the tolerance" (UR5/CB3 user manual v3.4.5, 10.11, the joint speed limits; 10.4
gives the same for the TCP speed); the e-Series's stopping time and stopping distance limits "dynamically reduce
the speed of the robot motion such that it can always be stopped within the limits" (UR3e user manual,
"Configurable Safety Functions"). How the controller slows it is not published; modelled here as a speed
override of the trajectory's interpolation time (sim/trajectory.py), as a teach pendant's speed slider or
Universal Robots' own "speed scaling" does: the path is kept and only its speed drops.

The override for the next step is the largest s <= 1 under which the commanded motion, qd = s u (u the desired
joint velocity at full speed, qd_d / rate of this step), keeps every governed function at its target (the
limit times [safety] path_control_fraction): joint i at |s u_i| <= its target, the flange at |J_p s u| <= the
TCP speed target, the configured stop's predicted time and distance from the speeds s u within theirs (by
bisection: both grow with s). The stop of a limit still passed (by a hit, a link swinging free, a tracking
error beyond the tolerance) is sim/safety.py's.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import jit

#: An override within this of 1 is 1 (the path control does not act): a task timed to exactly its limit (a joint
#: at its rated speed) is not slowed by round-off.
DEADBAND = 1e-6
#: Bisection steps for the stopping time and distance targets: 2^-40 of the override (its floor: an override of 0
#: would give the trajectory a rate of 0, which the path control reads as frozen and never lifts).
BISECTIONS = 40


@jit
def brake_prediction(rate, decel, w):
    """Time and angle to rest from |w| under I w' = -c w - F, lambda = c / I, f = F / I:
    T = ln(1 + lambda w / f) / lambda, D = (w - f T) / lambda (lambda -> 0: w / f, w^2 / (2 f))."""
    if w <= 0.0:
        return 0.0, 0.0
    if decel <= 0.0:
        return np.inf, np.inf
    if rate * w < 1e-6 * decel:
        return w / decel, 0.5 * w * w / decel
    t = math.log1p(rate * w / decel) / rate
    return t, (w - decel * t) / rate


@jit
def flange_norm(jacp, dof_idx, x):
    """|J_p x| [m or m/s]: the flange's displacement (or speed) from the joints' angles (or speeds) `x`."""
    d2 = 0.0
    for c in range(3):
        v = 0.0
        for i in range(x.shape[0]):
            v += jacp[c, dof_idx[i]] * x[i]
        d2 += v * v
    return math.sqrt(d2)


@jit
def extent(category, pred_rate, pred_decel, decel, w, scale, jacp, dof_idx, phi):
    """(time [s], flange distance [m]) of the configured stop from the joint speeds scale * w: Category 0 the
    calibrated brake per joint (brake_prediction), 1 and 2 every joint decelerated in proportion in the time the
    slowest needs at `decel`; the distance |J_p phi|, phi the stopping angles (written to `phi`)."""
    n = w.shape[0]
    t_max = 0.0
    if category == 0:
        for i in range(n):
            t, d = brake_prediction(pred_rate[i], pred_decel[i], abs(scale * w[i]))
            t_max = max(t_max, t)
            phi[i] = d if w[i] >= 0.0 else -d
    else:
        for i in range(n):
            t_max = max(t_max, abs(scale * w[i]) / decel[i])
        for i in range(n):
            phi[i] = 0.5 * scale * w[i] * t_max
    return t_max, flange_norm(jacp, dof_idx, phi)


@jit
def override(joint, tcp, time, distance, category, pred_rate, pred_decel, decel, u, jacp, dof_idx, phi):
    """The largest s in [0, 1] keeping the motion s u within the targets (module docstring): `joint` per joint
    [rad/s], `tcp` [m/s], `time` [s], `distance` [m], inf for a function not governed."""
    n = u.shape[0]
    s = 1.0
    for i in range(n):
        if abs(u[i]) * s > joint[i]:
            s = joint[i] / abs(u[i])
    if tcp < np.inf:
        v = flange_norm(jacp, dof_idx, u)
        if v * s > tcp:
            s = tcp / v
    if time < np.inf or distance < np.inf:
        t, d = extent(category, pred_rate, pred_decel, decel, u, s, jacp, dof_idx, phi)
        if t > time or d > distance:
            lo, hi = 0.0, s
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                t, d = extent(category, pred_rate, pred_decel, decel, u, mid, jacp, dof_idx, phi)
                if t > time or d > distance:
                    hi = mid
                else:
                    lo = mid
            s = lo if lo > 0.0 else hi  # never 0: a zero override would stall the task for good (rate 0)
    return 1.0 if s > 1.0 - DEADBAND else s

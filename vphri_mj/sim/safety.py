"""The robot's own safety system: its configurable safety functions, evaluated every step from what the
controller knows, and the stop (Category 0, 1 or 2) a violated limit issues.

The functions (Universal Robots' "configurable safety functions"; docs/design-notes.md, "The robot's safety
system", gives the sources and the model):

    joint speed        |qd_i| of the sensed joint velocities, per joint
    TCP speed          |J_p(q) qd| at the flange site
    TCP force          |F|, F = (J_p J_p^T + mu I)^-1 J_p tau_ext: the controller's own external-torque
                       estimate (the estimator's tau_ext) mapped through the Jacobian as a force at the flange,
                       not the true contact force
    momentum           sum_i m_i |v_i| over the arm's bodies (MuJoCo's com velocities) + payload |v_flange|
    power              max(0, -tau_ext . qd): the mechanical power the arm delivers to its environment
    stopping time      the configured stop's predicted duration from the current joint speeds
    stopping distance  |J_p phi|, phi the joints' predicted stopping angles

A function passes its limit when its value exceeds limit + tolerance (the manuals' tolerances); the stop is
issued the function's detection delay later (the manuals' worst-case detection times, taken as a latency).
Before that, the controller's path control (sim/pathcontrol.py, `govern`) keeps the governed functions at
their limits by a speed override of the trajectory's time: a stop is for a limit the arm passes anyway.
The stop:

    Category 0  the motor torque cut (the joint torque 0) and each joint braked: a Coulomb torque T_b (the
                holding brake, MuJoCo's dof_frictionloss: it holds at rest) and a viscous one c qd (the drives'
                dynamic braking, dof_damping, integrated implicitly), calibrated to the published stopping
                distances and times (robots/brakes.py)
    Category 1  the desired motion decelerated along its tangent at the controlled-stop deceleration,
                under power, to rest; then the Category 0 brake
    Category 2  the same deceleration, then the position held under power

A braked joint at rest (|qd| < AT_REST) is held up to its holding torque (static over kinetic friction), and
while braking the friction loss is a stiffer soft constraint than MuJoCo's default (BRAKE_TIMECONST,
BRAKE_SOLIMP), so that a braked joint does not creep. The model's damping, friction loss and their softness are
set from the state every step (so that a checkpoint restores them),
and MuJoCo reads them from the next step's mj_step1 on: the brake acts one step (1 ms) after the stop is issued.
In case B (the virtual joint) the virtual rotor is the controller's: once the motor torque is cut it follows the
link (theta = q, theta_dot = qd), since a controller whose drives are off has no rotor to integrate.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .codes import SafetyFunction, SafetyPhase
from .jit import jit
from .mjc import mj_jac
from .pathcontrol import extent, flange_norm, override

# The codes as plain numbers (numba compares and stores floats; an IntEnum does not cast to float).
RUNNING, DETECTING, STOPPING, STOPPED = (float(c) for c in SafetyPhase)
(NONE, JOINT_SPEED, TCP_SPEED, TCP_FORCE, MOMENTUM, POWER, STOPPING_TIME,
 STOPPING_DISTANCE) = (int(c) for c in SafetyFunction)

#: A joint slower than this counts as at rest [rad/s] (0.57 deg/s): where a stop ends.
AT_REST = 0.01
#: The force estimate's regularisation of J_p J_p^T [m^2] (a singular arm gives a finite force).
FORCE_MU = 1e-6
#: The brake's friction loss while braking: MuJoCo's soft-constraint reference time (BRAKE_TIMECONST x dt, the
#: smallest MuJoCo recommends) and impedance, stiffer than the defaults (0.02 s; 0.9-0.95), under which a braked
#: joint creeps at about 0.05 rad/s under the UR3's gravity load; with these, 5e-4 rad/s.
BRAKE_TIMECONST = 2.0
BRAKE_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
#: The signal block's layout (recorder.SAFETY_COLUMNS): the function that stopped the arm (from the stop's
#: issue on), the phase, the function's value at the violation, the joint (joint speed; else -1).
STOP, PHASE, VALUE, JOINT = 0, 1, 2, 3


class Params(NamedTuple):
    enabled: int  # 0: the loop skips every step of it
    category: int  # the stop category, 0, 1 or 2
    dt: float  # [s]
    joint_speed: np.ndarray  # per joint: limit + tolerance [rad/s] (inf: off)
    limits: np.ndarray  # (7,) limit + tolerance by SafetyFunction code [SI units] (inf: off; [0] unused)
    delay: np.ndarray  # (7,) detection delay by code [steps]
    dof_idx: np.ndarray  # the robot's dof addresses
    site: int  # the flange site's id
    site_body: int  # its body
    site_xpos: np.ndarray  # (nsite, 3) view of MjData.site_xpos
    bodies: np.ndarray  # the arm's moving bodies
    body_mass: np.ndarray  # (nbody,) view of MjModel.body_mass [kg] (a program's set_payload writes it: sim.payload)
    root_com: np.ndarray  # (nbody, 3) view of MjData.subtree_com
    body_root: np.ndarray  # each body's root body (MjModel.body_rootid)
    cvel: np.ndarray  # (nbody, 6) view of MjData.cvel
    xipos: np.ndarray  # (nbody, 3) view of MjData.xipos
    payload: float  # the payload at the flange [kg]
    brake_torque: np.ndarray  # T_b per joint [Nm], while it turns
    hold_torque: np.ndarray  # the brake's holding torque per joint at rest (|qd| < AT_REST) [Nm]
    brake_damping: np.ndarray  # c per joint [Nm s/rad]
    pred_rate: np.ndarray  # lambda = c / I per joint at the calibration [1/s], for the predictions
    pred_decel: np.ndarray  # f = (T_b - tau_g) / I [rad/s^2]
    decel: np.ndarray  # Category 1 and 2's deceleration per joint [rad/s^2]
    base_damping: np.ndarray  # the model's own dof_damping and dof_frictionloss of the robot's dofs
    base_friction: np.ndarray
    dof_damping: np.ndarray  # views of MjModel.dof_damping and dof_frictionloss (set every step)
    dof_friction: np.ndarray
    base_solref: np.ndarray  # (n, 2), (n, 5) the model's own dof_solref and dof_solimp (friction loss softness)
    base_solimp: np.ndarray
    dof_solref: np.ndarray  # views of MjModel.dof_solref and dof_solimp (set every step)
    dof_solimp: np.ndarray
    govern_joint: np.ndarray  # per joint: the path control's joint speed target [rad/s] (inf: not governed)
    govern_limits: np.ndarray  # (3,) its TCP speed [m/s], stopping time [s], stopping distance [m] targets (inf: not)


class State(NamedTuple):
    phase: np.ndarray  # codes.SafetyPhase (1 value)
    function: np.ndarray  # the function whose stop is issued or pending (1 value)
    value: np.ndarray  # its value at the violation [SI] (1 value)
    joint: np.ndarray  # the joint (joint speed), else -1 (1 value)
    issue_step: np.ndarray  # the step the stop is issued at (1 value)
    start: np.ndarray  # the step it was issued at, -1 before (1 value)
    q0: np.ndarray  # Category 1/2: the desired state at the stop [rad]
    v0: np.ndarray  # [rad/s]
    t_dec: np.ndarray  # Category 1/2: the deceleration's duration [s] (1 value)
    jacp: np.ndarray  # (3, nv) scratch: the flange's point Jacobian
    point: np.ndarray  # (3,) scratch
    a: np.ndarray  # (3, 3) scratch: J_p J_p^T + mu I
    m: np.ndarray  # (3, 3) scratch: Cramer's matrices
    b: np.ndarray  # (3,) scratch: J_p tau_ext
    phi: np.ndarray  # (n,) scratch: the predicted stopping angles [rad]
    unit: np.ndarray  # (n,) scratch: the desired joint velocity at full speed [rad/s]


def disabled(n: int, nv: int) -> tuple[Params, State]:
    """The component of a run without a safety system: every step returns at once."""
    z, e = np.zeros(n), np.zeros((0, 3))
    i = np.zeros(0, np.int64)
    return (Params(0, 0, 1.0, np.full(n, np.inf), np.full(8, np.inf), np.zeros(8, np.int64), i, 0, 0, e, i,
                   np.zeros(0), e, i, np.zeros((0, 6)), e, 0.0, z, z, z, z, z, z, z, z, z, z, np.zeros((n, 2)),
                   np.zeros((n, 5)), np.zeros((n, 2)), np.zeros((n, 5)), np.full(n, np.inf), np.full(3, np.inf)),
            new_state(n, nv))


def build(model, data, dof_idx, site: int, joint_speed, limits, delay_steps, category: int, payload: float,
          brake_torque, brake_damping, pred_rate, pred_decel, decel, dt: float,
          hold_torque=None, govern_joint=None, govern_limits=None) -> tuple[Params, State]:
    """The enabled component: thresholds (limit + tolerance, SI units, inf for off) per joint and by
    SafetyFunction code (`limits`, `delay_steps`: arrays of 8), the stop and its brake; the arm's moving bodies
    are those below the robot's first joint."""
    dof_idx = np.asarray(dof_idx, np.int64)
    n = dof_idx.size
    first = int(model.dof_bodyid[dof_idx].min())
    moving = []
    for b in range(1, model.nbody):
        a = b
        while a > 0 and a != first:
            a = int(model.body_parentid[a])
        if a == first:
            moving.append(b)
    bodies = np.asarray(moving, np.int64)
    f = lambda v: np.asarray(v, float).copy()  # noqa: E731
    params = Params(
        enabled=1, category=int(category), dt=float(dt), joint_speed=f(joint_speed), limits=f(limits),
        delay=np.asarray(delay_steps, np.int64).copy(), dof_idx=dof_idx, site=int(site),
        site_body=int(model.site_bodyid[site]), site_xpos=data.site_xpos, bodies=bodies,
        body_mass=model.body_mass, root_com=data.subtree_com,
        body_root=np.asarray(model.body_rootid, np.int64).copy(), cvel=data.cvel, xipos=data.xipos,
        payload=float(payload), brake_torque=f(brake_torque),
        hold_torque=f(brake_torque if hold_torque is None else np.maximum(hold_torque, brake_torque)),
        brake_damping=f(brake_damping), pred_rate=f(pred_rate),
        pred_decel=f(pred_decel), decel=f(decel), base_damping=f(model.dof_damping[dof_idx]),
        base_friction=f(model.dof_frictionloss[dof_idx]), dof_damping=model.dof_damping,
        dof_friction=model.dof_frictionloss, base_solref=f(model.dof_solref[dof_idx]),
        base_solimp=f(model.dof_solimp[dof_idx]), dof_solref=model.dof_solref, dof_solimp=model.dof_solimp,
        govern_joint=f(np.full(n, np.inf) if govern_joint is None else govern_joint),
        govern_limits=f(np.full(3, np.inf) if govern_limits is None else govern_limits))
    if params.joint_speed.shape != (n,) or params.limits.shape != (8,) or params.delay.shape != (8,) or \
            params.govern_joint.shape != (n,) or params.govern_limits.shape != (3,):
        raise ValueError("safety.build: one joint speed per joint, limits and delays by function code (8)")
    return params, new_state(n, model.nv)


def new_state(n: int, nv: int) -> State:
    one = lambda v: np.full(1, float(v))  # noqa: E731
    return State(phase=one(RUNNING), function=one(NONE), value=one(0.0), joint=one(-1),
                 issue_step=one(-1), start=one(-1), q0=np.zeros(n), v0=np.zeros(n), t_dec=one(0.0),
                 jacp=np.zeros((3, nv)), point=np.zeros(3), a=np.zeros((3, 3)),
                 m=np.zeros((3, 3)), b=np.zeros(3), phi=np.zeros(n), unit=np.zeros(n))


@jit(inline=True)
def violate(s, k, code, value, joint, delay):
    """A violation of function `code` seen at step k: its stop is issued `delay` steps later, unless one
    already pending is issued sooner."""
    if s.phase[0] == RUNNING or (s.phase[0] == DETECTING and k + delay < s.issue_step[0]):
        s.phase[0] = DETECTING
        s.function[0] = code
        s.value[0] = value
        s.joint[0] = joint
        s.issue_step[0] = k + delay


@jit(inline=True)
def monitor(p, s, k, mp, dp, qd, tau_ext, q_d, qd_d, rate, ov, out):
    """Every function evaluated at step k from the sensed speeds qd and the estimate tau_ext; the path
    control's override `ov` of the next step (govern, from qd_d at this step's `rate`); a stop issued when a
    violation's delay has passed (then Category 1/2 take the desired state q_d, qd_d they decelerate); the phase
    advanced to STOPPED at rest. Writes the signal block `out`."""
    if not p.enabled:
        return
    n = qd.shape[0]
    if s.phase[0] <= DETECTING:
        for i in range(n):
            if abs(qd[i]) > p.joint_speed[i]:
                violate(s, k, JOINT_SPEED, abs(qd[i]), i, p.delay[JOINT_SPEED])
        # the flange: its point Jacobian, its speed, the force the estimate implies there
        for c in range(3):
            s.point[c] = p.site_xpos[p.site, c]
        mj_jac(mp, dp, s.jacp.ctypes.data, 0, s.point.ctypes.data, p.site_body)
        speed = flange_norm(s.jacp, p.dof_idx, qd)
        if speed > p.limits[TCP_SPEED]:
            violate(s, k, TCP_SPEED, speed, -1, p.delay[TCP_SPEED])
        if p.limits[TCP_FORCE] < np.inf:
            force = flange_force(p, s, tau_ext)
            if force > p.limits[TCP_FORCE]:
                violate(s, k, TCP_FORCE, force, -1, p.delay[TCP_FORCE])
        if p.limits[MOMENTUM] < np.inf:
            m = momentum(p, speed)
            if m > p.limits[MOMENTUM]:
                violate(s, k, MOMENTUM, m, -1, p.delay[MOMENTUM])
        power = 0.0
        for i in range(n):
            power -= tau_ext[i] * qd[i]
        if power > p.limits[POWER]:
            violate(s, k, POWER, power, -1, p.delay[POWER])
        if p.limits[STOPPING_TIME] < np.inf or p.limits[STOPPING_DISTANCE] < np.inf:
            predict(p, s, k, qd)
        govern(p, s, qd_d, rate, ov)
        if s.phase[0] == DETECTING and k >= s.issue_step[0]:
            issue(p, s, k, q_d, qd_d)
    elif s.phase[0] == STOPPING:
        ov[1] = 0.0
        rest = True
        for i in range(n):
            if abs(qd[i]) >= AT_REST:
                rest = False
        if rest and (p.category == 0 or (k - s.start[0]) * p.dt >= s.t_dec[0]):
            s.phase[0] = STOPPED
    out[STOP] = s.function[0] if s.phase[0] >= STOPPING else 0.0
    out[PHASE] = s.phase[0]
    out[VALUE] = s.value[0]
    out[JOINT] = s.joint[0]


@jit(inline=True)
def issue(p, s, k, q_d, qd_d):
    """The stop issued at step k: Category 1 and 2 decelerate from the desired state along its tangent, every
    joint in proportion, in the time the slowest to stop needs at its deceleration."""
    s.phase[0] = STOPPING
    s.start[0] = k
    t = 0.0
    for i in range(q_d.shape[0]):
        s.q0[i] = q_d[i]
        s.v0[i] = qd_d[i]
        t = max(t, abs(qd_d[i]) / p.decel[i])
    s.t_dec[0] = t


@jit
def flange_force(p, s, tau_ext):
    """|F| of the force at the flange that best explains tau_ext (least squares: tau_ext = J_p^T F)."""
    a, b, m = s.a, s.b, s.m
    n = tau_ext.shape[0]
    for r in range(3):
        for c in range(3):
            v = 0.0
            for i in range(n):
                v += s.jacp[r, p.dof_idx[i]] * s.jacp[c, p.dof_idx[i]]
            a[r, c] = v + (FORCE_MU if r == c else 0.0)
        v = 0.0
        for i in range(n):
            v += s.jacp[r, p.dof_idx[i]] * tau_ext[i]
        b[r] = v
    det = (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]) - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
           + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))
    f2 = 0.0
    for c in range(3):  # Cramer's rule
        for r in range(3):
            for j in range(3):
                m[r, j] = b[r] if j == c else a[r, j]
        dc = (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]) - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
              + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))
        f2 += (dc / det) ** 2
    return math.sqrt(f2)


@jit
def momentum(p, flange_speed):
    """sum_i m_i |v_i| over the arm's bodies, v_i the com velocity from MuJoCo's cvel, + payload |v_flange|."""
    total = p.payload * flange_speed
    for j in range(p.bodies.shape[0]):
        b = p.bodies[j]
        r = p.body_root[b]
        w0, w1, w2 = p.cvel[b, 0], p.cvel[b, 1], p.cvel[b, 2]
        d0 = p.xipos[b, 0] - p.root_com[r, 0]
        d1 = p.xipos[b, 1] - p.root_com[r, 1]
        d2 = p.xipos[b, 2] - p.root_com[r, 2]
        v0 = p.cvel[b, 3] + w1 * d2 - w2 * d1
        v1 = p.cvel[b, 4] + w2 * d0 - w0 * d2
        v2 = p.cvel[b, 5] + w0 * d1 - w1 * d0
        total += p.body_mass[b] * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    return total


@jit
def predict(p, s, k, qd):
    """The stopping time and distance functions: the configured stop's prediction from the joint speeds."""
    t_max, dist = extent(p.category, p.pred_rate, p.pred_decel, p.decel, qd, 1.0, s.jacp, p.dof_idx, s.phi)
    if t_max > p.limits[STOPPING_TIME]:
        violate(s, k, STOPPING_TIME, t_max, -1, p.delay[STOPPING_TIME])
    if dist > p.limits[STOPPING_DISTANCE]:
        violate(s, k, STOPPING_DISTANCE, dist, -1, p.delay[STOPPING_DISTANCE])


@jit(inline=True)
def govern(p, s, qd_d, rate, ov):
    """The path control (sim/pathcontrol.py): the speed override `ov` = (s, ds/dt) of the trajectory's next
    step, from this step's desired velocity at full speed, qd_d / rate; kept while frozen (rate 0)."""
    if rate <= 0.0:
        ov[1] = 0.0
        return
    for i in range(qd_d.shape[0]):
        s.unit[i] = qd_d[i] / rate
    new = override(p.govern_joint, p.govern_limits[0], p.govern_limits[1], p.govern_limits[2], p.category, p.pred_rate,
                   p.pred_decel, p.decel, s.unit, s.jacp, p.dof_idx, s.phi)
    ov[1] = (new - ov[0]) / p.dt
    ov[0] = new


@jit(inline=True)
def halted(p, s):
    """Whether a stop has been issued: the robot's program is halted (the controller's collision detection no
    longer reacts; the loop ignores it)."""
    return p.enabled and s.phase[0] >= STOPPING


@jit(inline=True)
def desired(p, s, k, q_d, qd_d, qdd_d):
    """Category 1 and 2: the desired state of the controlled stop, from the step after the stop's issue; returns
    whether it replaced the trajectory's (then tau_hat is computed afresh)."""
    if not p.enabled or p.category == 0 or s.phase[0] < STOPPING:
        return False
    t = (k - s.start[0]) * p.dt
    big_t = s.t_dec[0]
    for i in range(q_d.shape[0]):
        if t < big_t:
            q_d[i] = s.q0[i] + s.v0[i] * (t - 0.5 * t * t / big_t)
            qd_d[i] = s.v0[i] * (1.0 - t / big_t)
            qdd_d[i] = -s.v0[i] / big_t
        else:
            q_d[i] = s.q0[i] + 0.5 * s.v0[i] * big_t
            qd_d[i] = 0.0
            qdd_d[i] = 0.0
    return True


@jit(inline=True)
def actuate(p, s, k, q, qd, jt, sat, theta, theta_dot):
    """Category 0 (and 1 once decelerated): the motor torque cut, the brakes on (the model's damping and
    friction loss), the virtual rotor following the link; otherwise the model's own damping and friction."""
    if not p.enabled:
        return
    braking = s.phase[0] >= STOPPING and (
        p.category == 0 or (p.category == 1 and (k - s.start[0]) * p.dt >= s.t_dec[0]))
    for i in range(jt.shape[0]):
        a = p.dof_idx[i]
        if braking:
            jt[i] = 0.0
            sat[i] = 0.0
            theta[i] = q[i]
            theta_dot[i] = qd[i]
            p.dof_damping[a] = p.base_damping[i] + p.brake_damping[i]
            # a brake slips at T_b and holds a joint at rest up to its holding torque (static over kinetic friction)
            p.dof_friction[a] = p.base_friction[i] + (p.hold_torque[i] if abs(qd[i]) < AT_REST else p.brake_torque[i])
            p.dof_solref[a, 0] = BRAKE_TIMECONST * p.dt
            p.dof_solref[a, 1] = 1.0
            for c in range(5):
                p.dof_solimp[a, c] = BRAKE_SOLIMP[c]
        else:
            p.dof_damping[a] = p.base_damping[i]
            p.dof_friction[a] = p.base_friction[i]
            for c in range(2):
                p.dof_solref[a, c] = p.base_solref[i, c]
            for c in range(5):
                p.dof_solimp[a, c] = p.base_solimp[i, c]

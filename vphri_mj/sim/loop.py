"""The step loop: it only wires the components, in the order of one physics step.

Per physics step k (an explicit loop, no process-global mjcb_control); each line is one
component's step, reading and writing the named signals of recorder.Signals:

    payload.carry                 a program's payload at the last step's interpolation time, into both models
    mj_step1                      MuJoCo: kinematics and collisions at q_k
    plant.read                    q_true, qd_true, qacc_true
    spring.sample                 the rotor state at t_k, for the record
    sensors.step                  q, qd, qdd (encoders)
    spring.deflect                deflection, K (Eq. 11), F (Eq. 10)      <- controller's d_load
    trajectory.desired            q_d, qd_d, qdd_d at the selector's time (Eq. 16-19), clocks
    reactions.react               a reaction's own desired state          <- estimator's tau_ext_last
    safety.desired                a Category 1 or 2 stop's decelerating desired state
    dynamics.feedforward          tau_hat (Eq. 14, MuJoCo's RNE on the contact-free copy)
    controller.load_deflection    d_load = d(tau_hat)
    controller.command            FF + PD (or reactions.reflex_torque)    -> tau_m, theta_d
    controller.saturate           the motor's limits                      -> cmd_sat
    estimators.estimate           tau_meas, tau_ext (Eq. 15 or observer), g (Eq. 18), detection (Eq. 17)
    trajectory.advance            the clocks, given the detection
    safety.monitor                the robot's safety functions; a stop issued after a violation's delay;
                                  the path control's speed override of the trajectory's next step
    spring.transmit               rotor (Eq. 9); joint torque F (B) or tau_m (A), saturated -> jt
    safety.actuate                a Category 0 stop: torque cut, brakes on (Category 1 once decelerated)
    plant.actuate                 jt into the actuators; estimators.remember (jt for the observer)
    wall.eq13                     Eq. 13 force of each body part at its deepest arm point, J^T F (Eq. 12)
    mj_step2                      MuJoCo: forces, constraints, integration to q_{k+1}
    wall.native                   (MuJoCo's soft contact instead: read its force)
    recorder.record, exploded     row k; stop on a non-finite or exploding state

A one-step delay is a named state of the component that owns it: the controller's ``d_load`` (read
by the spring), the estimator's ``tau_ext_last`` (read by the reactions) and ``tau_applied_last``
(read by the observer). With ``program.active`` a given motor-torque program replaces the control
unit (open-loop tests of the joint). The loop is compiled as a whole by numba (jit.py) and calls
MuJoCo's C functions directly (mjc.py); NUMBA_DISABLE_JIT=1 runs the same code as Python.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import (
    contact,
    controller,
    dynamics,
    estimators,
    payload,
    plant,
    reactions,
    recorder,
    safety,
    sensors,
    spring,
    trajectory,
)
from .codes import Contact, Reaction
from .jit import jit
from .mjc import mj_step1, mj_step2

#: MuJoCo's bad-acceleration limit (mjMAXVAL): beyond it a state counts as exploded.
MAX_QACC = 1e10
#: A joint or rotor speed beyond this [rad/s] (30x the UR3's fastest joint) counts as exploded.
MAX_SPEED = 100.0


class Program(NamedTuple):
    """An open-loop motor-torque program instead of the control unit (active = 1)."""

    active: int
    tau: np.ndarray  # (n_steps, n) [Nm]


@jit
def run_steps(mp, dp, mp_id, dp_id, k0, k1, dt, program, pl, sig, se, sp, tr, ff, ct, re, es, wa, sa, pa, rec):
    """Steps k0..k1-1 of a run. Each component is a (params, state) pair. Returns -1, or the step at
    which the state became non-finite or exploded."""
    joints, views = pl
    se_p, se_s = se
    sp_p, sp_s = sp
    tr_p, tr_s = tr
    ff_p, ff_s = ff
    ct_p, ct_s = ct
    re_p, re_s = re
    es_p, es_s = es
    wa_p, wa_s = wa
    sa_p, sa_s = sa
    pa_p, pa_s = pa
    for k in range(k0, k1):
        payload.carry(pa_p, pa_s, sig.t_interp[0])
        mj_step1(mp, dp)
        plant.read(joints, views, sig.q_true, sig.qd_true, sig.qacc_true)
        spring.sample(sp_p, sp_s, sig.q_true, sig.qd_true, sig.theta_k, sig.theta_dot_k)
        sensors.step(se_p, se_s, sig.q_true, sig.qd_true, sig.qacc_true, sig.q, sig.qd, sig.qdd)
        spring.deflect(sp_p, sp_s, sig.q, sig.qd, ct_s.d_load, sig.defl, sig.K, sig.spring)
        rate = 0.0  # the trajectory's rate this step (the path control's input; 0 under a program)
        if program.active:
            for i in range(sig.tau_m.shape[0]):
                sig.tau_m[i] = program.tau[k, i]
            controller.saturate(ct_p, sig.tau_m, sig.cmd_sat)
        else:
            t_i, rate = trajectory.desired(tr_p, tr_s, sig.t_i1, sig.t_i2, sig.t_interp, sig.q_d, sig.qd_d, sig.qdd_d)
            reacting = reactions.react(re_p, re_s, tr_s.latched[0], sig.q, es_s.tau_ext_last, sig.q_d, sig.qd_d,
                                       sig.qdd_d)
            if safety.desired(sa_p, sa_s, k, sig.q_d, sig.qd_d, sig.qdd_d):
                reacting = True
            dynamics.feedforward(ff_p, ff_s, mp_id, dp_id, sig.q_d, sig.qd_d, sig.qdd_d, t_i, rate, reacting,
                                 sig.tau_hat)
            controller.load_deflection(ct_p, ct_s, sig.tau_hat)
            if reacting and re_p.kind == Reaction.TORQUE_REFLEX:
                reactions.reflex_torque(re_p, sig.q, sig.tau_hat, es_s.tau_ext_last, sig.theta_d, sig.tau_m)
            else:
                controller.command(ct_p, ct_s, sig.q, sig.qd, sp_s.theta, sp_s.theta_dot, sig.q_d, sig.qd_d,
                                   sig.qdd_d, sig.tau_hat, sig.theta_d, sig.tau_m)
            controller.saturate(ct_p, sig.tau_m, sig.cmd_sat)
            detected = estimators.estimate(es_p, es_s, mp, dp, views.qfrc_bias, sig.qd, sig.tau_hat, sig.spring,
                                           sig.tau_m, sig.tau_meas, sig.tau_ext, sig.r_obs, sig.g)
            if safety.halted(sa_p, sa_s):  # a safety stop halts the program: no collision reaction after it
                detected = False
            sig.detected[0] = 1.0 if detected else 0.0
            trajectory.advance(tr_p, tr_s, detected)
        safety.monitor(sa_p, sa_s, k, mp, dp, sig.qd, sig.tau_ext, sig.q_d, sig.qd_d, rate, tr_s.override, sig.safety)
        spring.transmit(sp_p, sp_s, sig.tau_m, sig.cmd_sat, sig.spring, sig.jt, sig.sat)
        safety.actuate(sa_p, sa_s, k, sig.q_true, sig.qd_true, sig.jt, sig.sat, sp_s.theta, sp_s.theta_dot)
        plant.actuate(joints, views, sig.jt)
        estimators.remember(es_s, sig.jt)
        if wa_p.mode == Contact.EQ13:
            contact.eq13(wa_p, wa_s, mp, dp, views.qvel, views.geom_xpos, views.geom_xmat, views.qfrc_applied,
                      sig.force, sig.point, sig.normal, sig.jtf, sig.force_norm, sig.penetration, sig.n_contacts,
                      sig.contact_body, sig.parts)
        mj_step2(mp, dp)
        if wa_p.mode == Contact.NATIVE:
            contact.native(wa_p, views.sensordata, views.qfrc_constraint, views.geom_xpos, sig.force, sig.point,
                        sig.normal, sig.jtf, sig.force_norm, sig.penetration, sig.n_contacts, sig.contact_body,
                        sig.parts)
        recorder.record(rec[k], k * dt, sig.q_true, sig.qd_true, sig.theta_k, sig.theta_dot_k, sig.frame)
        if exploded(views.qpos, views.qvel, views.qacc, sp_s.theta, sp_s.theta_dot, sig.force_norm[0]):
            return k
    return -1


@jit
def exploded(qpos, qvel, qacc, theta, theta_dot, force_norm):
    """A non-finite or exploding state: link positions, speeds, accelerations, rotor, contact force."""
    for i in range(qpos.shape[0]):
        if not np.isfinite(qpos[i]):
            return True
    for i in range(qvel.shape[0]):
        if not (abs(qvel[i]) < MAX_SPEED and abs(qacc[i]) < MAX_QACC):  # also false for NaN
            return True
    for i in range(theta.shape[0]):
        if not (np.isfinite(theta[i]) and abs(theta_dot[i]) < MAX_SPEED):
            return True
    return not np.isfinite(force_norm)

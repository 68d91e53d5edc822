"""The step loop: the one place where plant, sensors, controller, virtual joint and wall meet.

Per physics step (no process-global mjcb_control; this explicit loop is the step hook):

    sensors.read(plant)                 measured q, qd, qdd (encoders, differences)
    joint.sense(q, qd)                  deflection, K and spring torque F at this step (Eq. 10-11)
    controller(t, sensors, joint)       tau_m (case B) or joint torque (case A), saturated
    joint.advance(tau_m, dt)            rotor update (Eq. 9); joint torque = F (B) or tau_m (A)
    saturate the joint torque           (the virtual spring's torque is made by the motor)
    wall.apply()                        Eq. 13 contact force -> J^T F in qfrc_applied (Eq. 12)
    record row k                        preallocated arrays: the state at t_k, the torques over [t_k, t_k + dt]
    mj_step                             the plant; fails loudly on instability
    wall.measure()                      native contact model only: MuJoCo's contact force
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .joint import VirtualJoint
from .plant import Plant
from .recording import Recording, Signal
from .sensors import JointSensors

#: controller(t, sensors, joint, out): writes the motor torque tau_m [Nm] into `out`.
MotorTorque = Callable[[float, JointSensors, VirtualJoint, np.ndarray], None]


def core_signals(n: int) -> list[Signal]:
    """The signals every run records, for n joints."""
    return [
        Signal("t", 1, "s"),
        Signal("q", n, "rad"),
        Signal("qd", n, "rad/s"),
        Signal("theta", n, "rad"),
        Signal("theta_dot", n, "rad/s"),
        Signal("deflection", n, "rad"),
        Signal("K", n, "Nm/rad"),
        Signal("tau_m", n, "Nm"),
        Signal("joint_torque", n, "Nm"),
        Signal("saturated", n, "1"),
    ]


def run(plant: Plant, joint: VirtualJoint, controller: MotorTorque, n_steps: int,
        sensors: JointSensors | None = None, wall=None, progress: Callable[[int], None] | None = None) -> Recording:
    """Run `n_steps` physics steps from the plant's and joint's current state; return the recording.

    `controller` may expose ``signals()`` and ``outputs()`` (like the wall) to have its internal
    signals recorded too. On a SimulationError the recording up to the failing step is attached
    to the exception as ``.recording``.
    """
    n, dt = plant.n, plant.dt
    if sensors is None:
        sensors = JointSensors(n, dt)
        sensors.reset(plant.q, plant.qd)
    signals = core_signals(n)
    sources: dict[str, np.ndarray] = {}
    for part in (controller, wall):
        if part is not None and hasattr(part, "outputs"):
            signals += part.signals()
            sources.update(part.outputs())
    rec = Recording(signals, n_steps, plant.joint_names)
    r = rec.data
    extra = [(r[name], src) for name, src in sources.items()]
    times = getattr(controller, "time", None)
    tau_m = np.zeros(n)
    limit = plant.torque_limit
    try:
        for k in range(n_steps):
            t = plant.time
            sensors.read(plant.q, plant.qd, plant.qacc)
            r["t"][k, 0] = t
            r["q"][k] = plant.q
            r["qd"][k] = plant.qd
            r["theta"][k] = joint.theta if joint.flexible else plant.q
            r["theta_dot"][k] = joint.theta_dot if joint.flexible else plant.qd
            joint.sense(sensors.q, sensors.qd)

            controller(t, sensors, joint, tau_m)
            sat = np.abs(tau_m) > limit
            np.clip(tau_m, -limit, limit, out=tau_m)
            joint.advance(tau_m, dt, plant.joint_torque)
            sat |= np.abs(plant.joint_torque) > limit
            np.clip(plant.joint_torque, -limit, limit, out=plant.joint_torque)
            if wall is not None:
                wall.apply()

            r["deflection"][k] = joint.deflection if joint.flexible else 0.0
            r["K"][k] = joint.stiffness
            r["tau_m"][k] = tau_m
            r["joint_torque"][k] = plant.joint_torque
            r["saturated"][k] = sat
            if times is not None:
                r["t_i1"][k, 0], r["t_i2"][k, 0], r["t_interp"][k, 0] = times
                r["detected"][k, 0] = controller.detected
            rec.length = k + 1
            plant.step()
            if wall is not None and wall.native:
                wall.measure()
            for dest, src in extra:
                dest[k] = src
            if progress is not None:
                progress(k)
    except Exception as exc:
        exc.recording = rec  # type: ignore[attr-defined]
        raise
    return rec

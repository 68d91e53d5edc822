"""The second torque estimator (paper Eq. 14-15, 17-18).

tau_hat = M(q_d) qdd_d + C(q_d, qd_d) qd_d + g(q_d)   (Eq. 14, the rigid model at the desired state)
tau_ext_est = tau - tau_hat                          (Eq. 15, tau the measured joint torque)
g = mapping of tau_ext_est onto [0, 1]               (Eq. 18, see docs/paper-notes.md)
detected = any(g >= threshold)                       (Eq. 17)

tau_hat is computed by MuJoCo's mj_inverse on a copy of the model with contacts disabled (so
the wall never enters it) and with the joint armature of the case.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from . import kernels as K


def geomless_model(path) -> mujoco.MjModel:
    """The model of an MJCF file without geoms, sites, cameras, lights and sensors: the same bodies,
    joints and inertias (vphri_mj's models give every body an explicit inertial), so the same
    dynamics at half the kinematics cost."""
    spec = mujoco.MjSpec.from_file(str(path))
    for group in (spec.geoms, spec.sites, spec.cameras, spec.lights, spec.sensors):
        for element in list(group):
            spec.delete(element)
    return spec.compile()


class InverseDynamics:
    """tau_hat at a desired state on a contact-free copy of the model.

    With `source` (the model's MJCF path) the copy is built without geoms and sites (faster, same
    dynamics for models whose bodies all have explicit inertials); otherwise it is a deep copy.
    """

    def __init__(self, model: mujoco.MjModel, qpos_idx: np.ndarray, dof_idx: np.ndarray, armature: np.ndarray,
                 source=None):
        self.model = copy.deepcopy(model)
        if source is not None:
            lean = geomless_model(source)
            moving = model.body_mocapid < 0  # mocap bodies (the wall) carry no dynamics
            same = lean.nv == model.nv and lean.nbody == model.nbody and np.allclose(
                lean.body_inertia[moving], model.body_inertia[moving]) and np.allclose(
                lean.body_mass[moving], model.body_mass[moving])
            if same:
                lean.opt.timestep, lean.opt.gravity[:] = model.opt.timestep, model.opt.gravity
                lean.dof_armature[:] = model.dof_armature
                self.model = lean
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        self.model.dof_armature[dof_idx] = armature
        self.data = mujoco.MjData(self.model)
        self.qpos_idx, self.dof_idx = qpos_idx, dof_idx

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, out: np.ndarray) -> np.ndarray:
        d = self.data
        d.qpos[self.qpos_idx] = q
        d.qvel[self.dof_idx] = qd
        d.qacc[self.dof_idx] = qdd
        mujoco.mj_inverse(self.model, d)
        out[:] = d.qfrc_inverse[self.dof_idx]
        return out


MAPPINGS = {"abs": 0, "paper": 1}


def map_torque(tau_ext: np.ndarray, tau_max: np.ndarray, mapping: str, out: np.ndarray) -> np.ndarray:
    """Eq. 18 (kernels.map_torque). "abs": |tau_ext| / tau_max. "paper": (tau_ext - tau_min) /
    (tau_max - tau_min) with tau_min = -tau_max."""
    K.map_torque(np.asarray(tau_ext, float), np.asarray(tau_max, float), MAPPINGS[mapping], out)
    return out

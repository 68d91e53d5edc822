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


class InverseDynamics:
    """tau_hat at a desired state on a contact-free copy of the model."""

    def __init__(self, model: mujoco.MjModel, qpos_idx: np.ndarray, dof_idx: np.ndarray, armature: np.ndarray):
        self.model = copy.deepcopy(model)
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

"""The plant: a MuJoCo model and its data, stepped with the joint torques the loop writes.

It owns the physics only: it does not know about the controller. MuJoCo's automatic reset on
instability is switched off (mjDSBL_AUTORESET) and any bad-qacc warning, or a non-finite
state, raises SimulationError instead.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from .errors import SimulationError
from .naming import JOINT_NAMES, actuator_ids, joint_dofs, joint_qpos

_FATAL_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)


class Plant:
    """Model, data and index arrays of the UR3's joints and actuators.

    ``joint_torque`` is the actuation the loop writes before each ``step`` [Nm];
    ``external_force`` (qfrc_applied) is where an environment model adds generalized forces.
    """

    def __init__(self, model: mujoco.MjModel, joint_names: Sequence[str] = JOINT_NAMES):
        self.model = model
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data = mujoco.MjData(model)
        self.joint_names = tuple(joint_names)
        self.qpos_idx = joint_qpos(model, joint_names)
        self.dof_idx = joint_dofs(model, joint_names)
        self.act_idx = actuator_ids(model, joint_names)
        self.n = len(self.joint_names)
        self.dt = float(model.opt.timestep)
        self.torque_limit = model.actuator_ctrlrange[self.act_idx, 1].copy()
        self.joint_torque = np.zeros(self.n)
        self.q = np.zeros(self.n)
        self.qd = np.zeros(self.n)
        self.qacc = np.zeros(self.n)

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.qpos_idx] = q
        if qd is not None:
            self.data.qvel[self.dof_idx] = qd
        mujoco.mj_forward(self.model, self.data)
        self._read_state()

    @property
    def time(self) -> float:
        return float(self.data.time)

    def _read_state(self) -> None:
        self.q[:] = self.data.qpos[self.qpos_idx]
        self.qd[:] = self.data.qvel[self.dof_idx]
        self.qacc[:] = self.data.qacc[self.dof_idx]

    def step(self) -> None:
        """Write joint_torque to the actuators, mj_step, and fail loudly on instability."""
        self.data.ctrl[self.act_idx] = self.joint_torque
        mujoco.mj_step(self.model, self.data)
        for w in _FATAL_WARNINGS:
            if self.data.warning[w].number:
                raise SimulationError(
                    f"MuJoCo warning {mujoco.mjtWarning(w).name} at t = {self.data.time:.4f} s "
                    f"(dof {self.data.warning[w].lastinfo}): the simulation went unstable; "
                    "try a smaller timestep or a softer spring/wall"
                )
        self._read_state()
        if not (np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.qd))):
            raise SimulationError(f"non-finite joint state at t = {self.data.time:.4f} s: q = {self.q}, "
                                  f"qd = {self.qd}; try a smaller timestep")

"""The plant: a MuJoCo model, its data and the robot's index arrays.

It owns the physics only: it does not know about the controller. MuJoCo's automatic reset on
instability is switched off (mjDSBL_AUTORESET): loop.py stops a run whose state turns non-finite
or explodes, and simulation.py raises SimulationError for it.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from .naming import JOINT_NAMES, actuator_ids, joint_dofs, joint_qpos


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

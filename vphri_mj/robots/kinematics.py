"""Forward kinematics of a robot's flange site (MuJoCo's own model, no second description).

``Kinematics`` holds a robot's model and the flange site's indices; ``kinematics(robot)`` builds it once
per robot; ``flange_positions`` evaluates the site along a joint path (the settling metrics, the
risk map's path and the IK's checks use it); ``orientation_error`` is the angle between two rotations.
"""

from __future__ import annotations

import functools
import threading

import mujoco
import numpy as np

from ..core.errors import ConfigError
from ..sim.mjc import address
from ..sim.speeds import site_positions
from .builtin import FLANGE_SITE


def quat_to_mat(quat) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(quat, float))
    return m.reshape(3, 3)


class Kinematics:
    """The robot's model for forward kinematics of the flange at given joint angles."""

    def __init__(self, r):
        if r.flange_site is None:
            raise ConfigError("task: the robot has no flange site; give robot.flange_site (the site the waypoints "
                              "are for; unset, it is the file's site named attachment_site, and this file has none)")
        self.model = mujoco.MjModel.from_xml_path(str(r.path))
        self._local = threading.local()
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, r.flange_site)
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in r.joints]
        self.joint_ids = np.array(ids)
        self.qpos_idx = self.model.jnt_qposadr[ids]
        self.dof_idx = self.model.jnt_dofadr[ids]
        self.robot = r

    @property
    def data(self) -> mujoco.MjData:
        """This thread's MjData of the model: one per thread, since the Kinematics of a robot is shared
        (``kinematics`` caches it per process) and `vphri assess` resolves scenarios (the IK and its check
        of task.joints) in several threads at once; one shared MjData let one thread's qpos into another's
        forward kinematics (seen: a task.joints check failing at random, "the flange there is 100 mm off")."""
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = mujoco.MjData(self.model)
        return data

    def flange(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(position [m], rotation matrix) of the flange site at joint angles q, by mj_kinematics."""
        data = self.data
        data.qpos[:] = self.model.qpos0
        data.qpos[self.qpos_idx] = q
        mujoco.mj_kinematics(self.model, data)
        return data.site_xpos[self.site].copy(), data.site_xmat[self.site].reshape(3, 3).copy()


@functools.lru_cache(maxsize=16)
def kinematics(r) -> Kinematics:
    """The robot's Kinematics, built once per robot and process (the model is read from its file)."""
    return Kinematics(r)


def orientation_error(rot, target) -> float:
    """The angle of rot^T target [rad]."""
    c = (np.trace(rot.T @ target) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))








def flange_positions(model: mujoco.MjModel, qpos_idx: np.ndarray, q: np.ndarray,
                     site_name: str = FLANGE_SITE) -> np.ndarray:
    """World positions [m] of the site `site_name` (the flange; the built-in robots'
    attachment_site by default) for each row of joint vectors q (rows, n)."""
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site_name)
    if site < 0:
        raise ValueError(f"flange_positions: the model has no site {site_name!r}")
    data = mujoco.MjData(model)
    idx = np.ascontiguousarray(qpos_idx, dtype=np.int64).reshape(-1)
    q = np.ascontiguousarray(q, dtype=float).reshape(-1, idx.size)
    out = np.empty((q.shape[0], 3))
    site_positions(address(model), address(data), data.qpos, idx, data.site_xpos, int(site), q, q.view(np.int64), out)
    return out


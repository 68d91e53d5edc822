"""The flange site's speed along a recorded run, compiled: |J_site(q_k) qd_k| row by row (MuJoCo's
kinematics and point Jacobian called from numba). analysis.pfl turns it into the TCP speeds in mm/s. And the
site's position along a joint path (``site_positions``: robots.kinematics.flange_positions, for the settling
metrics, the risk map's path and the IK's checks).
"""

from __future__ import annotations

import numpy as np

from .jit import jit
from .mjc import mj_comPos, mj_jac, mj_kinematics


@jit
def site_speeds(mp, dp, qpos, qpos_idx, dof_idx, body, site_xpos, site, q, qd, jac, point, out):
    """out[k] = |J(q_k) qd_k| of a site: MuJoCo's kinematics and the point Jacobian at the site (mj_jac on
    its body, as mj_jacSite), row by row."""
    n = qpos_idx.size
    for k in range(q.shape[0]):
        for j in range(n):
            qpos[qpos_idx[j]] = q[k, j]
        mj_kinematics(mp, dp)
        mj_comPos(mp, dp)
        for i in range(3):
            point[i] = site_xpos[site, i]
        mj_jac(mp, dp, jac.ctypes.data, 0, point.ctypes.data, body)
        s = 0.0
        for i in range(3):
            v = 0.0
            for j in range(n):
                v += jac[i, dof_idx[j]] * qd[k, j]
            s += v * v
        out[k] = np.sqrt(s)


@jit
def site_positions(mp, dp, qpos, qpos_idx, site_xpos, site, q, q_bits, out):
    """out[k] = a site's world position at the joint angles q[k] (MuJoCo's kinematics), row by row. A row equal
    to the one before to the bit (``q_bits``: q viewed as int64) takes that row's position: the same joint
    angles give the same pose, and a reference held still (the path's end, a stop) repeats for thousands of rows."""
    n = qpos_idx.size
    for k in range(q.shape[0]):
        same = k > 0
        j = 0
        while same and j < n:
            same = q_bits[k, j] == q_bits[k - 1, j]
            j += 1
        if same:
            for i in range(3):
                out[k, i] = out[k - 1, i]
            continue
        for j in range(n):
            qpos[qpos_idx[j]] = q[k, j]
        mj_kinematics(mp, dp)
        for i in range(3):
            out[k, i] = site_xpos[site, i]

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


#: The bound's margin over round-off (relative, and absolute [m/s]): the compiled speed of a row is |J qd| to
#: within about 1e-15 of its terms, far inside these.
BOUND_REL, BOUND_ABS = 1e-9, 1e-12


def reach_bounds(model, joint_ids, site: int) -> np.ndarray | None:
    """Per joint, an upper bound r_j [m] on the distance from its anchor to the site in every configuration, so
    that a row's site speed is at most sum_j r_j |qd_j| (a hinge's column of the point Jacobian is axis x (p -
    anchor), its length at most |p - anchor|). Along the chain from the joint's body down to the site's body the
    offsets are rigid in their parents' frames and a rotation keeps lengths: r_j = |jnt_pos_j| + each lower body's
    |body_pos| and 2 |jnt_pos| of its hinge + |site_pos|; 0 for a joint the site's body does not descend from.
    None (no bound) when a body on the chain has a joint that is not a hinge, or more than one."""
    site_body = int(model.site_bodyid[site])
    chain = [site_body]
    while chain[-1] != 0:
        chain.append(int(model.body_parentid[chain[-1]]))
    for b in chain:
        n = int(model.body_jntnum[b])
        if n > 1 or (n == 1 and int(model.jnt_type[model.body_jntadr[b]]) != 3):  # mjJNT_HINGE
            return None
    below = float(np.linalg.norm(model.site_pos[site]))  # from the site's body's origin to the site
    reach = {}
    for b in chain[:-1]:  # from the site's body up: `below` bounds |site - origin of b| (b's joint applied)
        if int(model.body_jntnum[b]):
            j = int(model.body_jntadr[b])
            jp = float(np.linalg.norm(model.jnt_pos[j]))
            reach[j] = jp + below  # anchor -> b's origin -> the site
            below += 2.0 * jp  # b's origin turns about the anchor: it moves at most 2 |jnt_pos| from its rest
        below += float(np.linalg.norm(model.body_pos[b]))
    return np.array([reach.get(int(j), 0.0) for j in joint_ids])


def peak_speed(speeds, q: np.ndarray, qd: np.ndarray, reach: np.ndarray | None) -> float:
    """max_k |J(q_k) qd_k| over the rows, with `speeds(rows)` the compiled site speeds of some rows: computed only
    for the rows whose bound sum_j reach_j |qd_kj| (reach_bounds) reaches the speed of the fastest-bounded rows
    (the others cannot hold the peak), so the same value as the maximum over every row, bit for bit (each row's
    speed is computed alone, from its own q and qd). Without a bound, or with a non-finite speed, every row."""
    n = q.shape[0]
    bound = np.abs(qd) @ reach if reach is not None else None
    if bound is None or n <= 64 or not (np.all(np.isfinite(bound)) and np.all(np.isfinite(q))):
        return float(speeds(np.arange(n)).max())
    bound = bound * (1.0 + BOUND_REL) + BOUND_ABS
    top = np.argpartition(bound, n - 64)[n - 64:]
    best = float(speeds(top).max())
    rest = np.flatnonzero(bound >= best)
    return max(best, float(speeds(rest).max())) if rest.size else best

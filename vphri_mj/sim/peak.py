"""A site's peak speed over a recorded run from the rows that can hold it, the same value as the maximum over every
row (analysis.pfl's TCP speeds: the compiled |J(q_k) qd_k| of sim/speeds.py costs 0.9 us a row, and a run's summary
needs the peak of tens of thousands of rows).

Two upper bounds on a row's speed tell which rows cannot hold the peak. The chain's: a hinge's column of the point
Jacobian is axis x (p - anchor), its length at most the distance r_j from the joint's anchor to the site, so
|J(q) qd| <= sum_j r_j |qd_j| (``reach_bounds``). And the neighbour's: with the exact speed v_m of a row m nearby,

    |J(q_k) qd_k| <= v_m + |J(q_k) (qd_k - qd_m)| + |(J(q_k) - J(q_m)) qd_m|
                  <= v_m + sum_j r_j |qd_kj - qd_mj| + 2 R sum_i |q_ki - q_mi| sum_j |qd_mj|,

R = max r_j, since turning any joint i moves a column J_j at most at 2R per radian (joint i upstream of j turns
both the axis and p - anchor, each at most r_j; downstream, it moves p at most at r_i). Every SAMPLE-th row's speed
is computed; a row whose smaller bound, with a margin for round-off, is below the fastest of those cannot hold the
peak; the others are computed. Each row's speed is computed alone from its own q and qd, so the peak is the one
every row's computation gives, bit for bit.
"""

from __future__ import annotations

import numpy as np

#: The bounds' margin over round-off (relative, and absolute [m/s]): a computed speed is |J qd| to within about
#: 1e-15 of its terms, far inside these.
BOUND_REL, BOUND_ABS = 1e-9, 1e-12
#: Every SAMPLE-th row's speed is computed for the neighbour's bound.
SAMPLE = 64


def reach_bounds(model, joint_ids, site: int) -> np.ndarray | None:
    """Per joint, an upper bound r_j [m] on the distance from its anchor to the site in every configuration: along
    the chain from the joint's body down to the site's body the offsets are rigid in their parents' frames and a
    rotation keeps lengths, so r_j = |jnt_pos_j| + each lower body's |body_pos| and 2 |jnt_pos| of its hinge +
    |site_pos|; 0 for a joint the site's body does not descend from. None (no bound) when a body on the chain has
    a joint that is not a hinge, or more than one."""
    site_body = int(model.site_bodyid[site])
    chain = [site_body]
    while chain[-1] != 0:
        chain.append(int(model.body_parentid[chain[-1]]))
    for b in chain:
        n = int(model.body_jntnum[b])
        if n > 1 or (n == 1 and int(model.jnt_type[model.body_jntadr[b]]) != 3):  # 3: mjJNT_HINGE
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


def peak_speed(speeds, q: np.ndarray, qd: np.ndarray, reach: np.ndarray | None, sample: int = SAMPLE) -> float:
    """max_k |J(q_k) qd_k| over the rows (q, qd: (rows, n)), `speeds(rows)` giving the compiled speeds of some rows,
    computed only where the module's bounds do not rule the peak out. Without a bound (reach None), with a non-finite
    row or few rows, every row."""
    n = q.shape[0]
    if reach is None or n <= 2 * sample or not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
        return float(speeds(np.arange(n)).max())
    rows = np.arange(0, n, sample)
    v = speeds(rows)
    best = float(v.max())
    bound = np.abs(qd) @ reach  # the chain's
    full = (n // sample) * sample  # rows in whole blocks (the last, partial one keeps the chain's bound)
    nb = full // sample
    blocks_q, blocks_qd = q[:full].reshape(nb, sample, -1), qd[:full].reshape(nb, sample, -1)
    near = (np.abs(blocks_qd - blocks_qd[:, :1]) @ reach + (2.0 * reach.max()) * np.abs(blocks_q - blocks_q[:, :1]).sum(
        axis=2) * np.abs(blocks_qd[:, 0]).sum(axis=1)[:, None] + v[:nb, None]).reshape(full)
    np.minimum(bound[:full], near, out=bound[:full])
    bound = bound * (1.0 + BOUND_REL) + BOUND_ABS
    bound[rows] = -1.0  # computed already
    rest = np.flatnonzero(bound >= best)
    return max(best, float(speeds(rest).max())) if rest.size else best

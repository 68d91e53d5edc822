"""The contact-free copy for tau_hat (Eq. 14) of a scene with body parts of its own: the robot's lean model.

sim.dynamics.InverseDynamics takes the geomless model of the scene's file (the same bodies, joints and inertias,
no geoms) only where it has the run's very bodies and dofs; a scene that adds body parts with their own joints
(a transient part on slide joints, as every run of the built-in risk map has) has more, and got a deep copy of
the whole scene instead, its Newton-Euler on every geom and the part's dofs at every step (measured on the risk
map's UR3 scene: 0.3 us a call more than the lean model). The robot's tau_hat does not depend on bodies outside
its own tree: MuJoCo's recursive Newton-Euler runs body by body from each body's parent (kinematics, centres of
mass, velocities, accelerations) and sums each body's force into its parent, so a robot joint's force reads only
the bodies of its tree, in their order, and the world's gravity. ``lean_inverse`` therefore takes the file's lean
model when its robot tree is the run's exactly: the same bodies in the same order under the same parents, each
with the same pose, inertial frame, mass, inertia and gravity compensation, and the same joints (type, axis,
anchor); then tau_hat is the same, bit for bit (tests/test_inverse_lean.py). Otherwise, as before.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..sim.dynamics import RNE_BODY, RNE_JOINT, InverseDynamics


def _name(model, kind, i) -> str | None:
    return mujoco.mj_id2name(model, kind, int(i))


def _tree(model, root: int) -> list[int]:
    """The bodies of the tree under `root` (root included), in body order."""
    return [b for b in range(model.nbody) if int(model.body_rootid[b]) == root]


def same_robot_tree(lean: mujoco.MjModel, model: mujoco.MjModel, joint_ids) -> dict[int, int] | None:
    """{joint id in `model`: joint id in `lean`} when the robot's tree (the bodies under the root of the robot
    joints' bodies) is the same in both, as the module docstring says; None otherwise."""
    B = mujoco.mjtObj.mjOBJ_BODY
    roots = {int(model.body_rootid[model.jnt_bodyid[j]]) for j in joint_ids}
    gravity_off = int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    if len(roots) != 1 or not np.array_equal(lean.opt.gravity, model.opt.gravity) or (
            lean.opt.disableflags & gravity_off) != (model.opt.disableflags & gravity_off):
        return None
    root = roots.pop()
    lean_root = mujoco.mj_name2id(lean, B, _name(model, B, root) or "")
    if lean_root < 0 or int(lean.body_rootid[lean_root]) != lean_root:
        return None
    ours, theirs = _tree(model, root), _tree(lean, lean_root)
    if [_name(model, B, b) for b in ours] != [_name(lean, B, b) for b in theirs] or None in (
            _name(model, B, b) for b in ours):
        return None
    joints: dict[int, int] = {}
    for a, b in zip(ours, theirs, strict=True):
        if _name(model, B, model.body_parentid[a]) != _name(lean, B, lean.body_parentid[b]):
            return None
        if not all(np.array_equal(getattr(model, f)[a], getattr(lean, f)[b]) for f in RNE_BODY):
            return None
        for k in range(int(model.body_jntnum[a])):
            ja, jb = int(model.body_jntadr[a]) + k, int(lean.body_jntadr[b]) + k
            if not all(np.array_equal(getattr(model, f)[ja], getattr(lean, f)[jb]) for f in RNE_JOINT):
                return None
            joints[ja] = jb
    return joints if all(int(j) in joints for j in joint_ids) else None


def lean_inverse(model: mujoco.MjModel, joint_ids, qpos_idx: np.ndarray, dof_idx: np.ndarray, armature: np.ndarray,
                 source, lean_model) -> InverseDynamics:
    """The run's InverseDynamics: sim.dynamics's (the file's lean model where it has the run's bodies and dofs, else
    a copy of the whole scene), or, where the scene's dofs or bodies are not the file's, one on the file's lean
    model if its robot tree is the run's (same_robot_tree), the robot's joints found there by the tree. The lean
    model is fetched once (lean_model: robots.models.geomless, a copy per call)."""
    try:
        lean = lean_model(source) if source is not None else None
    except ValueError:  # a body whose mass comes from its geoms: sim.dynamics keeps the copy
        lean = None
    if lean is not None and (lean.nv != model.nv or lean.nbody != model.nbody):
        joints = same_robot_tree(lean, model, joint_ids)
        if joints is not None:
            lean.opt.timestep = model.opt.timestep
            mapped = [joints[int(j)] for j in joint_ids]
            return InverseDynamics(lean, lean.jnt_qposadr[mapped], lean.jnt_dofadr[mapped], armature)
    return InverseDynamics(model, qpos_idx, dof_idx, armature, source=None if lean is None else source,
                           lean_model=lambda _path: lean)

"""tau_hat (paper Eq. 14): the rigid robot's inverse dynamics at a desired state, by MuJoCo's RNE.

    tau_hat = M(q_d) qdd_d + C(q_d, qd_d) qd_d + g(q_d)   (+ the case's armature x qdd_d)

computed on a copy of the model with contacts disabled (the wall never enters it) and, for
vphri_mj's own models, without geoms, sites, cameras and lights (the same bodies, joints and
inertias: the same dynamics at half the kinematics cost). The per-step code calls MuJoCo's
mj_kinematics, mj_comPos, mj_comVel and mj_rne directly: what mj_inverse gives on that copy,
without its mass-matrix and constraint stages (tests/test_estimator.py checks the two agree).
Python code (the static start, the reflex's gravity) calls the very same function.
"""

from __future__ import annotations

import copy
from typing import NamedTuple

import mujoco
import numpy as np

from .jit import jit
from .mjc import address, mj_comPos, mj_comVel, mj_kinematics, mj_rne


def geomless_model(path) -> mujoco.MjModel:
    """The model of an MJCF file without geoms, sites, cameras, lights and sensors: the same bodies,
    joints and inertias (vphri_mj's models give every body an explicit inertial); its pictures made
    small (``small_pictures``: it is never drawn)."""
    spec = mujoco.MjSpec.from_file(str(path))
    for group in (spec.geoms, spec.sites, spec.cameras, spec.lights, spec.sensors):
        for element in list(group):
            spec.delete(element)
    small_pictures(spec)
    return spec.compile()


def small_pictures(spec: mujoco.MjSpec) -> None:
    """Make every texture MuJoCo draws itself (a builtin: the scenes' sky gradient and floor checker) one
    pixel wide and high, in the spec: for a model that is simulated, never drawn. MuJoCo's physics never
    reads a texture (they are the renderer's), so a run on it is the run on the full model, bit for bit;
    and it compiles much faster: the bundled scenes' 512 x 3072 sky (4.7 MB of pixels) made most of a
    scene's compile time (measured on the UR3's with a body part: 90 ms, 14 ms without)."""
    for texture in spec.textures:
        if texture.builtin != mujoco.mjtBuiltin.mjBUILTIN_NONE:
            texture.width = texture.height = 1


class Params(NamedTuple):
    qpos_idx: np.ndarray  # the robot's qpos addresses in the copy
    dof_idx: np.ndarray  # its dof addresses
    armature: np.ndarray  # the case's joint armature [kg m^2] (tau_hat's armature term)
    qpos: np.ndarray  # views of the copy's MjData
    qvel: np.ndarray
    qacc: np.ndarray
    qfrc: np.ndarray  # mj_rne's result (nv)


class State(NamedTuple):
    last_t: np.ndarray  # the interpolation time of the last tau_hat (1 value; -1: none)
    last_rate: np.ndarray  # and its rate: while both are unchanged (frozen), tau_hat is reused


@jit
def rne(p, mp_id, dp_id, q, qd, qdd, out):
    """tau_hat at (q, qd, qdd) on the contact-free copy (Eq. 14)."""
    for i in range(q.shape[0]):
        p.qpos[p.qpos_idx[i]] = q[i]
        p.qvel[p.dof_idx[i]] = qd[i]
        p.qacc[p.dof_idx[i]] = qdd[i]
    mj_kinematics(mp_id, dp_id)
    mj_comPos(mp_id, dp_id)
    mj_comVel(mp_id, dp_id)
    mj_rne(mp_id, dp_id, 1, p.qfrc.ctypes.data)
    for i in range(q.shape[0]):
        out[i] = p.qfrc[p.dof_idx[i]] + p.armature[i] * qdd[i]


@jit(inline=True)
def feedforward(p, s, mp_id, dp_id, q_d, qd_d, qdd_d, t_i, rate, fresh, out):
    """tau_hat at the desired state, reused while the desired state stands still (frozen); `fresh`
    (a reaction's own desired state) always recomputes it."""
    if fresh:
        s.last_t[0] = -1.0
        rne(p, mp_id, dp_id, q_d, qd_d, qdd_d, out)
    elif t_i != s.last_t[0] or rate != s.last_rate[0]:
        s.last_t[0], s.last_rate[0] = t_i, rate
        rne(p, mp_id, dp_id, q_d, qd_d, qdd_d, out)


#: What MuJoCo's recursive Newton-Euler (mj_kinematics, mj_comPos, mj_comVel, mj_rne) reads of a body and of a
#: joint besides the state and the options: two models whose trees agree in these (and in the tree's shape and
#: addresses) give the same tau_hat, bit for bit (run.inverse compares a robot's tree by them too).
RNE_BODY = ("body_pos", "body_quat", "body_ipos", "body_iquat", "body_mass", "body_inertia", "body_gravcomp",
            "body_jntnum", "body_dofnum")
RNE_JOINT = ("jnt_type", "jnt_axis", "jnt_pos")
#: The tree's shape and addresses: every body's parent, joints and dofs, every joint's body and qpos and dof
#: addresses, every dof's body and parent dof.
_SHAPE_BODY = ("body_parentid", "body_mocapid", "body_jntadr", "body_dofadr")
_SHAPE_JOINT = ("jnt_bodyid", "jnt_qposadr", "jnt_dofadr")
_SHAPE_DOF = ("dof_bodyid", "dof_parentid", "dof_jntid")


def same_dynamics(lean: mujoco.MjModel, model: mujoco.MjModel) -> bool:
    """Whether `lean` is `model`'s tree exactly, as its Newton-Euler reads it: the same bodies, joints, dofs and
    qpos, every body under the same parent with the same joints and dofs at the same addresses and the same
    RNE_BODY values, every joint the same RNE_JOINT values. A mocap body's pose, mass and inertia are left out:
    it moves by mocap_pos, has no joint, hangs from the world, and its forces go there, to no dof. The options
    (timestep, gravity, flags) and the armature are not compared: InverseDynamics gives the copy the model's."""
    if (lean.nbody, lean.njnt, lean.nv, lean.nq) != (model.nbody, model.njnt, model.nv, model.nq):
        return False
    moving = model.body_mocapid < 0
    return (all(np.array_equal(getattr(lean, f), getattr(model, f)) for f in _SHAPE_BODY + _SHAPE_JOINT + _SHAPE_DOF)
            and all(np.array_equal(getattr(lean, f)[moving], getattr(model, f)[moving]) for f in RNE_BODY)
            and all(np.array_equal(getattr(lean, f), getattr(model, f)) for f in RNE_JOINT))


class InverseDynamics:
    """The contact-free copy of a model and tau_hat on it (``__call__``), for the loop and for Python.

    With `source` (the model's MJCF path) the copy is built without geoms and sites (faster, same
    dynamics for models whose bodies all have explicit inertials; `lean_model` builds it, a fresh model each
    call), where its tree is the model's exactly (``same_dynamics``); otherwise it is a deep copy."""

    def __init__(self, model: mujoco.MjModel, qpos_idx: np.ndarray, dof_idx: np.ndarray, armature: np.ndarray,
                 source=None, lean_model=geomless_model):
        self.model = copy.deepcopy(model)
        if source is not None:
            try:
                lean = lean_model(source)  # geomless_model, or a cache of its models (robots/models.py)
            except ValueError:  # a body whose mass comes from its geoms (a user's MJCF): keep the copy
                lean = None
            if lean is not None and same_dynamics(lean, model):
                lean.opt.timestep, lean.opt.gravity[:] = model.opt.timestep, model.opt.gravity
                lean.opt.disableflags, lean.opt.enableflags = model.opt.disableflags, model.opt.enableflags
                lean.dof_armature[:] = model.dof_armature
                self.model = lean
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        self.model.dof_armature[dof_idx] = armature
        self.data = mujoco.MjData(self.model)
        d = self.data
        self.params = Params(qpos_idx=np.asarray(qpos_idx, np.int64), dof_idx=np.asarray(dof_idx, np.int64),
                             armature=np.asarray(armature, float).copy(), qpos=d.qpos, qvel=d.qvel, qacc=d.qacc,
                             qfrc=np.zeros(self.model.nv))
        self.addresses = (address(self.model), address(self.data))

    def new_state(self) -> State:
        return State(last_t=np.full(1, -1.0), last_rate=np.full(1, -1.0))

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, out: np.ndarray) -> np.ndarray:
        rne(self.params, *self.addresses, np.asarray(q, float), np.asarray(qd, float), np.asarray(qdd, float), out)
        return out

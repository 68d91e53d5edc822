"""The wall and the first estimator (paper Eq. 12-13).

MuJoCo's collision engine (mj_geomDistance: the narrow phase) finds, for every arm collision geom,
its deepest point in the wall box and the penetration depth. The wall is one spring-damper, as in
the paper (one penetration X_pen of the end effector): the force acts at the deepest point of all
the arm's geoms (one spring per touching geom would multiply the wall's stiffness by the number
of geoms that touch). The default force law is the paper's linear spring-damper,

    F = Ks x_pen + D v_pen  along the wall's outward normal, F >= 0   (Eq. 13),

with Ks [N/m] and D [N s/m] literal values, applied at the contact point through the point
Jacobian (tau_ext = J^T F, Eq. 12) as a generalized force (qfrc_applied). These contacts never
enter MuJoCo's constraint solver (the wall's conaffinity is 0 then). ``contact_model = "native"``
instead lets MuJoCo's soft contact act (solref/solimp of the "wall" default class in scene.xml)
and only measures its force. docs/paper-notes.md explains why the two differ.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .config import WallConfig
from .naming import object_id
from .recording import Signal

#: How far from the wall (m) the distance query looks; only penetrations produce force.
_DISTMAX = 0.05


def _euler_to_quat(euler) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.asarray(euler, float), "xyz")
    return quat


def arm_collision_geoms(model: mujoco.MjModel, wall_geom: int) -> list[int]:
    """Geoms that can touch the wall: collision geoms (contype != 0) on moving bodies."""
    wall_body = model.geom_bodyid[wall_geom]
    return [g for g in range(model.ngeom)
            if model.geom_contype[g] and model.geom_bodyid[g] != wall_body and _moves(model, model.geom_bodyid[g])]


def _moves(model: mujoco.MjModel, body: int) -> bool:
    while body > 0:
        if model.body_jntnum[body] > 0:
            return True
        body = model.body_parentid[body]
    return False


def place_wall(model: mujoco.MjModel, data: mujoco.MjData, cfg: WallConfig) -> int:
    """Move and size the wall (a mocap body) as the config says; return the wall geom id."""
    body = object_id(model, "body", "wall")
    geom = object_id(model, "geom", "wall")
    mocap = model.body_mocapid[body]
    # The model's body pose too, so that mj_resetData (which resets mocap poses) keeps it.
    model.body_pos[body] = cfg.pos
    model.body_quat[body] = _euler_to_quat(cfg.euler)
    data.mocap_pos[mocap] = cfg.pos
    data.mocap_quat[mocap] = model.body_quat[body]
    model.geom_size[geom] = cfg.size
    model.geom_rbound[geom] = float(np.linalg.norm(cfg.size))
    native = cfg.enabled and cfg.contact_model == "native"
    model.geom_conaffinity[geom] = 1 if native else 0
    model.geom_contype[geom] = 0
    if not cfg.enabled:
        model.geom_rgba[geom, 3] = 0.0
    return geom


class Wall:
    """Contact force between the arm and the wall, its joint-space image and the penetration."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, cfg: WallConfig, dof_idx: np.ndarray):
        self.model, self.data, self.cfg = model, data, cfg
        self.geom = place_wall(model, data, cfg)
        self.arm_geoms = arm_collision_geoms(model, self.geom)
        self.dof_idx = dof_idx
        self.enabled = cfg.enabled
        self.native = cfg.contact_model == "native"
        self.ks, self.damping = cfg.stiffness, cfg.damping
        body = model.geom_bodyid[self.geom]
        self._center = lambda: data.xpos[body]
        self._rot = lambda: data.xmat[body].reshape(3, 3)
        self.half = np.asarray(cfg.size, float)
        self._jacp = np.zeros((3, model.nv))
        self._fromto = np.zeros(6)
        self._qfrc = np.zeros(model.nv)
        n = len(dof_idx)
        # Outputs, recorded by the loop.
        self.force = np.zeros(3)  # total force on the arm [N], world frame
        self.force_norm = np.zeros(1)
        self.jtf = np.zeros(n)  # J^T F on the robot joints [Nm]
        self.penetration = np.zeros(1)  # deepest penetration [m]
        self.contact_point = np.full(3, np.nan)  # contact point of the largest force [m]
        self.normal = np.zeros(3)  # outward wall normal at that point
        self.n_contacts = np.zeros(1)
        self.contact_body = np.full(1, -1.0)  # body id of the arm at that point

    def signals(self) -> list[Signal]:
        n = len(self.dof_idx)
        return [Signal("contact_force", 3, "N"), Signal("contact_force_norm", 1, "N"), Signal("jtf", n, "Nm"),
                Signal("penetration", 1, "m"), Signal("contact_point", 3, "m"), Signal("contact_normal", 3, "1"),
                Signal("n_contacts", 1, "1"), Signal("contact_body", 1, "id")]

    def outputs(self) -> dict[str, np.ndarray]:
        return {"contact_force": self.force, "contact_force_norm": self.force_norm, "jtf": self.jtf,
                "penetration": self.penetration, "contact_point": self.contact_point,
                "contact_normal": self.normal, "n_contacts": self.n_contacts, "contact_body": self.contact_body}

    def _box_sdf(self, p: np.ndarray) -> tuple[float, np.ndarray]:
        """Signed distance of p to the wall box and its outward gradient (world frame)."""
        rot = self._rot()
        local = rot.T @ (p - self._center())
        q = np.abs(local) - self.half
        if np.all(q <= 0):  # inside: the nearest face
            axis = int(np.argmax(q))
            grad = np.zeros(3)
            grad[axis] = np.sign(local[axis]) or 1.0
            return float(q[axis]), rot @ grad
        outside = np.maximum(q, 0.0)
        dist = float(np.linalg.norm(outside))
        grad = np.sign(local) * outside / dist
        return dist, rot @ grad

    def apply(self) -> None:
        """Before mj_step: compute the Eq. 13 force and write it to qfrc_applied (penalty model)."""
        self._reset_outputs()
        if not self.enabled or self.native:
            return
        m, d = self.model, self.data
        d.qfrc_applied[:] = 0.0
        deepest, best = 0.0, None
        for g in self.arm_geoms:
            dist = mujoco.mj_geomDistance(m, d, g, self.geom, _DISTMAX, self._fromto)
            if dist >= 0.0:
                continue
            self.n_contacts[0] += 1
            if -dist > deepest:
                deepest, best = -dist, (g, self._fromto.copy())
        if best is None:
            return
        g, fromto = best
        a, b = fromto[:3], fromto[3:]
        # The point on the wall's surface has zero box distance; the other is the arm's deepest point.
        arm_point = b if abs(self._box_sdf(a)[0]) < abs(self._box_sdf(b)[0]) else a
        _, normal = self._box_sdf(arm_point)
        point = arm_point + 0.5 * deepest * normal  # midway between the deepest point and the surface
        body = m.geom_bodyid[g]
        mujoco.mj_jac(m, d, self._jacp, None, point, body)
        v_pen = -float(normal @ (self._jacp @ d.qvel))
        f = max(self.ks * deepest + self.damping * v_pen, 0.0)
        self.force[:] = f * normal
        np.dot(self._jacp.T, self.force, out=self._qfrc)
        d.qfrc_applied[:] = self._qfrc
        self.penetration[0] = deepest
        self.contact_point[:] = point
        self.normal[:] = normal
        self.contact_body[0] = body
        self.force_norm[0] = f
        self.jtf[:] = self._qfrc[self.dof_idx]

    def measure(self) -> None:
        """After mj_step, native model only: read MuJoCo's wall contact forces."""
        if not (self.enabled and self.native):
            return
        m, d = self.model, self.data
        qfrc = self._qfrc
        qfrc[:] = 0.0
        self.force[:] = 0.0
        frame_force = np.zeros(6)
        best = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if self.geom not in (c.geom1, c.geom2):
                continue
            mujoco.mj_contactForce(m, d, i, frame_force)
            frame = c.frame.reshape(3, 3)
            f_world = frame.T @ frame_force[:3]  # force on geom2, world frame
            arm_geom, sign = (c.geom1, -1.0) if c.geom2 == self.geom else (c.geom2, 1.0)
            fvec = sign * f_world
            mujoco.mj_jac(m, d, self._jacp, None, c.pos, m.geom_bodyid[arm_geom])
            qfrc += self._jacp.T @ fvec
            self.force += fvec
            self.penetration[0] = max(self.penetration[0], -c.dist)
            self.n_contacts[0] += 1
            if np.linalg.norm(fvec) >= best:
                best = float(np.linalg.norm(fvec))
                self.contact_point[:] = c.pos
                self.normal[:] = -sign * frame[0]
                self.contact_body[0] = m.geom_bodyid[arm_geom]
        self.force_norm[0] = float(np.linalg.norm(self.force))
        self.jtf[:] = qfrc[self.dof_idx]

    def _reset_outputs(self) -> None:
        self.force[:] = 0.0
        self.force_norm[0] = 0.0
        self.jtf[:] = 0.0
        self.penetration[0] = 0.0
        self.contact_point[:] = np.nan
        self.normal[:] = 0.0
        self.n_contacts[0] = 0.0
        self.contact_body[0] = -1.0

    def effective_mass(self, point: np.ndarray, normal: np.ndarray, body: int) -> float:
        """m_eff = 1 / (n^T J M^-1 J^T n) at a point of `body` along `normal` [kg], current state."""
        m, d = self.model, self.data
        mujoco.mj_jac(m, d, self._jacp, None, point, body)
        jn = normal @ self._jacp  # (nv,)
        x = np.zeros(m.nv)
        mujoco.mj_solveM(m, d, x.reshape(1, -1), jn.reshape(1, -1))
        return 1.0 / float(jn @ x)

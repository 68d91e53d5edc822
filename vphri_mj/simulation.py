"""Build a scenario's plant, joint, controller and wall from its config, and run it."""

from __future__ import annotations

import logging
from collections.abc import Callable

import mujoco
import numpy as np

from .assets import load_model
from .config import ScenarioConfig
from .controller import PaperController
from .estimator import InverseDynamics
from .joint import VirtualJoint, case_armature
from .loop import run
from .plant import Plant
from .result import Result
from .sensors import JointSensors
from .wall import Wall

log = logging.getLogger(__name__)


class Scenario:
    """All the objects of one run, wired as the config says; ``run()`` returns a Result."""

    def __init__(self, cfg: ScenarioConfig):
        self.cfg = cfg
        model = load_model(cfg.model)
        model.opt.timestep = cfg.timestep
        self.plant = Plant(model)
        armature = case_armature(cfg.robot.armature, cfg.flexible, cfg.robot.link_armature)
        model.dof_armature[self.plant.dof_idx] = armature
        self.wall = Wall(model, self.plant.data, cfg.wall, self.plant.dof_idx)
        self.joint = VirtualJoint(cfg.stiffness_law(), cfg.rotor_inertia())
        inv = InverseDynamics(model, self.plant.qpos_idx, self.plant.dof_idx, armature)
        self.controller = PaperController(cfg, inv, self.joint, self.plant.torque_limit, self.plant.dt)
        self.sensors = JointSensors(self.plant.n, self.plant.dt, cfg.sensors.resolution or None)
        q0 = np.asarray(cfg.trajectory.q0)
        self.plant.reset(q0)
        self.joint.reset(q0, deflection=self.controller.initial_deflection(q0))
        self.sensors.reset(q0, np.zeros_like(q0))
        # Contacts disabled in the Eq. 13 model: MuJoCo's solver never sees the wall. (The floor
        # stays a native contact.)

    def run(self, progress: Callable[[int], None] | None = None) -> Result:
        rec = run(self.plant, self.joint, self.controller, self.cfg.n_steps, self.sensors, self.wall, progress)
        return Result(self.cfg, rec, spring_capacity=self.joint.law.torque_capacity(self.plant.n),
                      torque_limit=self.plant.torque_limit.copy(), impact=self.impact_estimate(rec))

    def impact_estimate(self, rec) -> dict:
        """The closed-form impact peak v_n sqrt(Ks m_eff) at the first contact of a recording.

        v_n: the contact point's approach speed along the wall normal; m_eff = 1 / (n^T J M^-1 J^T n)
        of this case's link model (joint armature of the case; case B's rotor is behind the spring).
        """
        touching = np.flatnonzero(rec["n_contacts"] > 0)
        if touching.size == 0:
            return {}
        k = int(touching[0])
        m = self.plant.model
        d = mujoco.MjData(m)
        d.qpos[self.plant.qpos_idx] = rec["q"][k]
        d.qvel[self.plant.dof_idx] = rec["qd"][k]
        mujoco.mj_forward(m, d)
        point, normal = rec["contact_point"][k], rec["contact_normal"][k]
        body = int(rec["contact_body"][k])
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jacp, None, point, body)
        jn = normal @ jacp
        x = np.zeros(m.nv)
        mujoco.mj_solveM(m, d, x.reshape(1, -1), jn.reshape(1, -1))
        m_eff = 1.0 / float(jn @ x)
        v_n = -float(jn @ d.qvel)
        return {"impact_normal_speed_m_s": v_n, "impact_effective_mass_kg": m_eff,
                "impact_body": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body),
                "impact_closed_form_peak_N": v_n * float(np.sqrt(self.cfg.wall.stiffness * m_eff))}


def simulate(cfg: ScenarioConfig, progress: Callable[[int], None] | None = None) -> Result:
    """Run one scenario and return its Result."""
    return Scenario(cfg).run(progress)


def effective_mass_at(cfg: ScenarioConfig, q: np.ndarray, point: np.ndarray, normal: np.ndarray,
                      body: int) -> float:
    """m_eff = 1 / (n^T J M^-1 J^T n) of the case's link model at configuration q [kg]."""
    sc = Scenario(cfg)
    d = sc.plant.data
    d.qpos[sc.plant.qpos_idx] = q
    mujoco.mj_forward(sc.plant.model, d)
    return sc.wall.effective_mass(point, normal, body)

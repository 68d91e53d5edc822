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
                      torque_limit=self.plant.torque_limit.copy())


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

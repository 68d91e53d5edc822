"""run.inverse: a scene with a body part on its own joints (the risk map's transient part) takes the robot's lean
model for tau_hat, and tau_hat is the whole scene's, bit for bit."""

import copy
import dataclasses
import functools

import mujoco
import numpy as np

from vphri_mj.run.inverse import same_robot_tree


@functools.cache
def _risk_map_run():
    """The risk map's first run: its first grid position with a hand on its own slide joints (transient), case A,
    the slowest speed scale. Only the position grid is expanded (36 runs; the other axes keep their first value):
    validating all 1728 runs of the map took about 4 s of CPU per call, and its first run is this same scenario
    (equal field by field and with the same params, checked when this was written); once per process."""
    from vphri_mj.studies.sweep import shared
    from vphri_mj.studies.sweep.expand import validate
    from vphri_mj.studies.sweep.spec import load_sweep

    sweep = load_sweep("risk-map")
    first = tuple(ax if ax.grid else dataclasses.replace(ax, values=ax.values[:1]) for ax in sweep.axes)
    return shared.groups(validate(dataclasses.replace(sweep, axes=first)))[0][0][2]


def test_a_transient_part_scene_gets_the_lean_copy_with_the_same_tau_hat_to_the_bit():
    from vphri_mj.run.simulate import Scenario
    from vphri_mj.sim.dynamics import InverseDynamics

    sc = Scenario(_risk_map_run())
    model, plant = sc.plant.model, sc.plant
    assert model.nv > plant.n  # the part's own slide joints
    assert sc.inverse.model.ngeom == 0 and sc.inverse.model.nv == plant.n  # the robot's lean model
    whole = InverseDynamics(model, plant.qpos_idx, plant.dof_idx, sc.armature)  # a copy of the whole scene
    assert whole.model.ngeom > 0
    rng = np.random.default_rng(1)
    a, b = np.zeros(plant.n), np.zeros(plant.n)
    for _ in range(2000):
        q, qd, qdd = rng.uniform(-3, 3, plant.n), rng.normal(0, 1, plant.n), rng.normal(0, 5, plant.n)
        whole(q, qd, qdd, a)
        sc.inverse(q, qd, qdd, b)
        assert np.array_equal(a.view(np.int64), b.view(np.int64))


def test_a_robot_tree_that_differs_keeps_the_copy():
    from vphri_mj.robots import models
    from vphri_mj.robots.assets import model_path
    from vphri_mj.run.simulate import Scenario

    cfg = _risk_map_run()
    sc = Scenario(cfg)
    model = sc.plant.model
    joints = model.dof_jntid[sc.plant.dof_idx]
    lean = models.geomless(model_path(cfg.model))
    assert same_robot_tree(lean, model, joints) is not None
    for field, body in (("body_mass", 3), ("body_pos", 4), ("body_ipos", 2)):
        other = copy.deepcopy(lean)
        getattr(other, field)[body] += 1e-12  # any difference, however small
        assert same_robot_tree(other, model, joints) is None, field
    other = copy.deepcopy(lean)
    other.jnt_axis[2] = other.jnt_axis[2][::-1].copy()
    assert same_robot_tree(other, model, joints) is None
    other = copy.deepcopy(lean)
    other.opt.gravity[2] = -9.8
    assert same_robot_tree(other, model, joints) is None
    other = copy.deepcopy(lean)
    other.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY
    assert same_robot_tree(other, model, joints) is None

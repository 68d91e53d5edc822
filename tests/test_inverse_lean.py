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


def test_a_lean_model_with_the_runs_masses_but_another_tree_is_refused():
    """sim.dynamics takes a file's lean model for a run with the same bodies and dofs only where its tree is the
    run's exactly (same_dynamics): the same masses and inertias with a body under another parent, a joint of
    another type or axis, a dof at another address, or a body moved (1e-12 m) are another robot's tau_hat, and the
    run keeps the copy of its own model."""
    import vphri_mj
    from vphri_mj.robots import models
    from vphri_mj.robots.assets import model_path
    from vphri_mj.run.simulate import Scenario
    from vphri_mj.scenario.resolve import resolve
    from vphri_mj.sim.dynamics import InverseDynamics, same_dynamics

    res = resolve(vphri_mj.preset("paper-A"))
    sc = Scenario(res)
    model, plant = sc.plant.model, sc.plant
    path = model_path(res.config.model)

    def taken(lean) -> bool:
        inv = InverseDynamics(model, plant.qpos_idx, plant.dof_idx, sc.armature, source=path,
                              lean_model=lambda _path: lean)
        return inv.model is lean

    lean = models.geomless(path)
    assert lean.nbody == model.nbody and lean.nv == model.nv and same_dynamics(lean, model) and taken(lean)
    j = [int(i) for i in model.dof_jntid[plant.dof_idx]]  # the robot's joints
    b = int(model.jnt_bodyid[j[2]])  # the elbow's body, under the upper arm
    changes = {"parent": lambda m: m.body_parentid.__setitem__(b, m.body_parentid[m.body_parentid[b]]),
               "joint type": lambda m: m.jnt_type.__setitem__(j[2], mujoco.mjtJoint.mjJNT_SLIDE),
               "joint axis": lambda m: m.jnt_axis.__setitem__(j[2], m.jnt_axis[j[2]][::-1].copy()),
               "dof address": lambda m: m.jnt_dofadr.__setitem__(j[2], m.jnt_dofadr[j[1]]),
               "dof's body": lambda m: m.dof_bodyid.__setitem__(plant.dof_idx[2], m.dof_bodyid[plant.dof_idx[1]]),
               "body pose": lambda m: m.body_pos.__setitem__((b, 0), m.body_pos[b, 0] + 1e-12)}
    for what, change in changes.items():
        other = models.geomless(path)
        change(other)
        moving = model.body_mocapid < 0  # what the check was: the counts, the masses and inertias, all the same
        assert np.allclose(other.body_mass[moving], model.body_mass[moving]) and np.allclose(
            other.body_inertia[moving], model.body_inertia[moving]) and other.nv == model.nv, what
        assert not same_dynamics(other, model) and not taken(other), what

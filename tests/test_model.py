"""models/ur3/ur3.xml and scene.xml against independent references: Table 1, UR's DH and datasheet."""

import mujoco
import numpy as np
import pytest
from transforms import rx, rz, tr

import vphri_mj
from vphri_mj import JOINT_NAMES
from vphri_mj.core.errors import NameLookupError
from vphri_mj.robots import assets
from vphri_mj.sim import naming
from vphri_mj.sim.naming import joint_qpos, object_id

# The paper's Table 1 (modified DH, Khalil): alpha_{i-1} [rad], a_{i-1} [m], r_i [m].
TABLE1 = [(0, 0, -0.2481), (-np.pi / 2, 0, 0), (0, 0.24365, 0), (0, 0.21325, 0.11235),
          (-np.pi / 2, 0, 0.08535), (np.pi / 2, 0, 0.0819)]
# The single fixed base transform of models/ur3/README.md: world = Rz(pi) * Tz(0.4) * Table-1 frame.
BASE = rz(np.pi) @ tr(0, 0, 0.4)


def fk_table1(q):
    t = BASE.copy()
    for (alpha, a, r), th in zip(TABLE1, q, strict=False):
        t = t @ rx(alpha) @ tr(a, 0, 0) @ rz(th) @ tr(0, 0, r)
    return t


# UR's standard DH (d, a, alpha), for the centres of mass given in its link frames.
UR_DH = [(0.1519, 0, np.pi / 2), (0, -0.24365, 0), (0, -0.21325, 0), (0.11235, 0, np.pi / 2),
         (0.08535, 0, -np.pi / 2), (0.0819, 0, 0)]
UR_COM = [(0, -0.02, 0), (0.13, 0, 0.1157), (0.05, 0, 0.0238), (0, 0, 0.01), (0, 0, 0.01), (0, 0, -0.02)]
UR_MASS = [2.0, 3.42, 1.26, 0.8, 0.8, 0.35]
LINKS = ["shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]


@pytest.fixture(scope="module")
def ur3():
    return vphri_mj.load_model("ur3/ur3")


def random_poses(model, data, seed: int, count: int):
    """`count` joint angle vectors drawn uniformly in [-pi, pi] [rad] (seeded), each set in `data` with its
    kinematics computed before it is yielded."""
    qadr = joint_qpos(model)
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, 6)
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)
        yield q


def test_flange_matches_table1_forward_kinematics(ur3):
    data = mujoco.MjData(ur3)
    site = object_id(ur3, "site", "attachment_site")
    for q in random_poses(ur3, data, seed=7, count=25):
        expected = fk_table1(q)
        np.testing.assert_allclose(data.site_xpos[site], expected[:3, 3], atol=1e-6)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), expected[:3, :3], atol=1e-6)


def test_zero_configuration_is_stretched_out_horizontally(ur3):
    data = mujoco.MjData(ur3)
    mujoco.mj_kinematics(ur3, data)
    flange = data.site_xpos[object_id(ur3, "site", "attachment_site")]
    # UR's DH at q = 0: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
    np.testing.assert_allclose(flange, [-0.24365 - 0.21325, -(0.11235 + 0.0819), 0.1519 - 0.08535], atol=1e-9)


def test_centres_of_mass_match_ur_datasheet(ur3):
    data = mujoco.MjData(ur3)
    for q in random_poses(ur3, data, seed=3, count=10):
        t = np.eye(4)
        for i, ((d, a, alpha), th) in enumerate(zip(UR_DH, q, strict=False)):
            t = t @ rz(th) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha)
            com = (t @ np.array([*UR_COM[i], 1.0]))[:3]
            np.testing.assert_allclose(data.xipos[object_id(ur3, "body", LINKS[i])], com, atol=1e-6)


def test_masses_torque_limits_and_names(ur3):
    moving = [ur3.body_mass[object_id(ur3, "body", n)] for n in LINKS]
    np.testing.assert_allclose(moving, UR_MASS)
    assert sum(moving) == pytest.approx(8.63)
    limits = [ur3.actuator_ctrlrange[object_id(ur3, "actuator", n)] for n in JOINT_NAMES]
    np.testing.assert_allclose(limits, [[-56, 56], [-56, 56], [-28, 28], [-12, 12], [-12, 12], [-12, 12]])
    for name in JOINT_NAMES:
        act = object_id(ur3, "actuator", name)
        assert ur3.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT
        assert ur3.actuator_trnid[act, 0] == object_id(ur3, "joint", name)
        assert ur3.actuator_gainprm[act, 0] == 1.0 and ur3.actuator_biastype[act] == 0
    assert ur3.body_parentid[object_id(ur3, "body", "base")] == 0
    assert np.all(ur3.dof_armature > 0)
    assert object_id(ur3, "key", "home") == 0


def test_every_moving_link_has_collision_geometry(ur3):
    for name in LINKS:
        body = object_id(ur3, "body", name)
        colliding = [g for g in range(ur3.ngeom) if ur3.geom_bodyid[g] == body and ur3.geom_contype[g]]
        assert colliding, f"{name} has no collision geom"


def test_unknown_names_list_the_valid_ones(ur3):
    with pytest.raises(NameLookupError, match="Did you mean 'elbow_joint'.*shoulder_pan_joint"):
        object_id(ur3, "joint", "elbow")
    with pytest.raises(NameLookupError, match="Valid models: .*scene"):
        vphri_mj.load_model("scen")


@pytest.mark.parametrize("name", assets.model_names())
def test_every_scene_file_steps_one_second_without_warnings(name):
    model = vphri_mj.load_model(name)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    # Hold the home pose against gravity with its exact gravity torque (no contacts there).
    mujoco.mj_forward(model, data)
    data.ctrl[:] = data.qfrc_bias[: model.nu]
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [mujoco.mjtWarning(i).name for i, w in enumerate(data.warning)
                                                      if w.number]
    assert data.time == pytest.approx(1.0)


def test_scene_has_wall_cameras_and_buffer():
    scene = vphri_mj.load_model("scene")
    wall = object_id(scene, "body", "wall")
    assert scene.body_mocapid[wall] >= 0  # static, not fused, movable from Python
    assert scene.vis.global_.offwidth >= 1280 and scene.vis.global_.offheight >= 720
    assert {"overview", "contact"} <= set(naming.names(scene, "camera"))
    assert scene.geom_type[object_id(scene, "geom", "wall")] == mujoco.mjtGeom.mjGEOM_BOX

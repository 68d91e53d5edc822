"""models/ur3e, ur5e, ur10e and panda against their published tables, with formulas written here.

Kinematics: UR's standard DH ("DH parameters for calculations of kinematics and dynamics") and
Franka's modified DH ("Robot and interface specifications", flange 0.107 m beyond joint 7).
Dynamics: UR's link masses and centres of mass (standard-DH link frames); Gaz et al., IEEE RA-L 4(4)
2019, supplementary Tables VIII and IX (modified-DH link frames). Limits: UR's rated torques and
speeds as listed in Universal_Robots_ROS2_Description config/<robot>/joint_limits.yaml, UR's 5 rad/s^2
acceleration limits of Universal_Robots_ROS2_Driver's ur_moveit_config joint_limits.yaml; Franka's
joint position, speed, acceleration and torque limits. None of the model files' numbers is read back to build an
expected value: every expectation comes from the tables below and the DH formulas in this file (their
elementary transforms in tests/transforms.py, written for the tests too).
"""

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest
from transforms import rx, rz, tr

import vphri_mj

PI = np.pi
G = 9.81  # [m/s^2], MuJoCo's default gravity, which the models keep (checked below)


def standard_dh(table, q):
    """Frames 0..n of a standard-DH chain (d, a, alpha): T_i = T_{i-1} Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)."""
    frames = [np.eye(4)]
    for (d, a, alpha), th in zip(table, q, strict=True):
        frames.append(frames[-1] @ rz(th) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha))
    return frames


def modified_dh(table, q):
    """Frames 0..n of a modified-DH chain (a_{i-1}, d_i, alpha_{i-1}):
    T_i = T_{i-1} Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i)."""
    frames = [np.eye(4)]
    for (a, d, alpha), th in zip(table, q, strict=True):
        frames.append(frames[-1] @ rx(alpha) @ tr(a, 0, 0) @ rz(th) @ tr(0, 0, d))
    return frames


@dataclass(frozen=True)
class Robot:
    name: str
    convention: str  # "standard" (UR) or "modified" (Franka)
    dh: tuple
    mass: tuple  # [kg] per moving link
    com: tuple  # [m] per link, in its DH link frame
    torque: tuple  # [Nm] rated torque per joint
    speed: tuple  # [rad/s] rated speed per joint
    accel: tuple  # [rad/s^2] acceleration limit per joint
    ranges: tuple  # [rad] (lo, hi) per joint, None = unlimited
    joints: tuple
    links: tuple
    home: tuple  # [rad]
    cylinder_radius: float = 0.0  # [m] UR inertia approximation
    inertia: tuple = ()  # Panda: published barycentric tensors (Ixx, Ixy, Ixz, Iyy, Iyz, Izz) [kg m^2]
    flange_d: float = 0.0  # [m] flange offset along the last z (Franka)

    def frames(self, q):
        if self.convention == "standard":
            return standard_dh(self.dh, q)
        return modified_dh(self.dh, q)

    def flange(self, q):
        return self.frames(q)[-1] @ tr(0, 0, self.flange_d)

    def link_frame(self, frames, i):
        """The frame in which link i's (0-based) centre of mass and inertia are published."""
        return frames[i + 1]

    def joint_axis(self, frames, i):
        """Point on and direction of joint i's (0-based) axis, in the world."""
        f = frames[i] if self.convention == "standard" else frames[i + 1]
        return f[:3, 3], f[:3, 2]


UR_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
             "wrist_3_joint")
UR_LINKS = ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link")
UR_HOME = (0, -PI / 2, PI / 2, -PI / 2, -PI / 2, 0)
TWO_PI = (-2 * PI, 2 * PI)
DEG = PI / 180

ROBOTS = {
    "ur3e": Robot(
        "ur3e", "standard",
        dh=((0.15185, 0, PI / 2), (0, -0.24355, 0), (0, -0.2132, 0), (0.13105, 0, PI / 2), (0.08535, 0, -PI / 2),
            (0.0921, 0, 0)),
        mass=(1.98, 3.4445, 1.437, 0.871, 0.805, 0.261),
        com=((0, -0.02, 0), (0.13, 0, 0.1157), (0.05, 0, 0.0238), (0, 0, 0.01), (0, 0, 0.01), (0, 0, -0.02)),
        torque=(54, 54, 28, 9, 9, 9), speed=tuple(v * DEG for v in (180, 180, 180, 360, 360, 360)),
        accel=(5.0,) * 6,
        ranges=(TWO_PI,) * 5 + (None,),  # UR3e: wrist 3 turns without limit
        joints=UR_JOINTS, links=UR_LINKS, home=UR_HOME, cylinder_radius=0.075),
    "ur5e": Robot(
        "ur5e", "standard",
        dh=((0.1625, 0, PI / 2), (0, -0.425, 0), (0, -0.3922, 0), (0.1333, 0, PI / 2), (0.0997, 0, -PI / 2),
            (0.0996, 0, 0)),
        mass=(3.761, 8.058, 2.846, 1.37, 1.3, 0.365),
        com=((0, -0.02561, 0.00193), (0.2125, 0, 0.11336), (0.15, 0, 0.0265), (0, -0.0018, 0.01634),
             (0, 0.0018, 0.01634), (0, 0, -0.001159)),
        torque=(150, 150, 150, 28, 28, 28), speed=(180 * DEG,) * 6,
        accel=(5.0,) * 6,
        ranges=(TWO_PI,) * 6, joints=UR_JOINTS, links=UR_LINKS, home=UR_HOME, cylinder_radius=0.06),
    "ur10e": Robot(
        "ur10e", "standard",
        dh=((0.1807, 0, PI / 2), (0, -0.6127, 0), (0, -0.57155, 0), (0.17415, 0, PI / 2), (0.11985, 0, -PI / 2),
            (0.11655, 0, 0)),
        mass=(7.369, 13.051, 3.989, 2.1, 1.98, 0.615),
        com=((0.021, 0, 0.027), (0.38, 0, 0.158), (0.24, 0, 0.068), (0, 0.007, 0.018), (0, 0.007, 0.018),
             (0, 0, -0.026)),
        torque=(330, 330, 150, 54, 54, 54), speed=tuple(v * DEG for v in (120, 120, 180, 180, 180, 180)),
        accel=(5.0,) * 6,
        ranges=(TWO_PI,) * 6, joints=UR_JOINTS, links=UR_LINKS, home=UR_HOME, cylinder_radius=0.075),
    "panda": Robot(
        "panda", "modified",
        dh=((0, 0.333, 0), (0, 0, -PI / 2), (0, 0.316, PI / 2), (0.0825, 0, PI / 2), (-0.0825, 0.384, -PI / 2),
            (0, 0, PI / 2), (0.088, 0, PI / 2)),
        mass=(4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522),
        # Table VIII; c1z is "don't care" there (no effect on the dynamics), 0 as in the authors' V-REP model.
        com=((3.875e-03, 2.081e-03, 0), (-3.141e-03, -2.872e-02, 3.495e-03), (2.7518e-02, 3.9252e-02, -6.6502e-02),
             (-5.317e-02, 1.04419e-01, 2.7454e-02), (-1.1953e-02, 4.1065e-02, -3.8437e-02),
             (6.0149e-02, -1.4117e-02, -1.0517e-02), (1.0517e-02, -4.252e-03, 6.1597e-02)),
        inertia=((7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03),
                 (7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02),
                 (3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02),
                 (2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02),
                 (3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03),
                 (1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03),
                 (1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03)),
        torque=(87, 87, 87, 87, 12, 12, 12), speed=(2.175,) * 4 + (2.61,) * 3,
        accel=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
        ranges=((-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698), (-2.8973, 2.8973),
                (-0.0175, 3.7525), (-2.8973, 2.8973)),
        joints=tuple(f"joint{i}" for i in range(1, 8)), links=tuple(f"link{i}" for i in range(1, 8)),
        home=(0, -PI / 4, 0, -3 * PI / 4, 0, PI / 2, PI / 4), flange_d=0.107),
}
NAMES = sorted(ROBOTS)

# The UR3's cylinder convention (models/ur3/README.md): axis in the standard-DH link frame, length = DH length.
UR_CYLINDER_AXES = ((0, 1, 0), (1, 0, 0), (1, 0, 0), (0, 0, 1), (0, 0, 1), (0, 0, 1))


def ur_link_lengths(dh):
    return (dh[0][0], abs(dh[1][1]), abs(dh[2][1]), dh[3][0], dh[4][0], dh[5][0])


def robot_path(name, file):
    return vphri_mj.models_dir() / name / file


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    spec = ROBOTS[request.param]
    model = mujoco.MjModel.from_xml_path(str(robot_path(spec.name, f"{spec.name}.xml")))
    return spec, model


def oid(model, kind, name):
    i = mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name)
    assert i >= 0, f"no {kind} named {name!r}"
    return i


def qadr(spec, model):
    return np.array([model.jnt_qposadr[oid(model, "joint", n)] for n in spec.joints])


def random_configurations(spec, n, seed):
    rng = np.random.default_rng(seed)
    lo = np.array([r[0] if r else -PI for r in spec.ranges])
    hi = np.array([r[1] if r else PI for r in spec.ranges])
    return rng.uniform(lo, hi, size=(n, len(spec.joints)))


def posed(spec, model, q):
    data = mujoco.MjData(model)
    data.qpos[qadr(spec, model)] = q
    mujoco.mj_forward(model, data)
    return data


# Tolerances: the MJCF writes every DH length exactly and its quaternions to 16 digits, so MuJoCo's
# double-precision chain agrees with the one here to rounding, ~1e-15 over a metre-long arm. 1e-9 m
# (and 1e-9 in rotation-matrix entries) leaves six orders of margin and still fails on any typo.
ATOL_POS = 1e-9


def test_flange_matches_published_dh_at_random_configurations(robot):
    spec, model = robot
    site = oid(model, "site", "attachment_site")
    assert model.site_bodyid[site] == oid(model, "body", spec.links[-1])
    for q in random_configurations(spec, 25, seed=11):
        data = posed(spec, model, q)
        expected = spec.flange(q)
        np.testing.assert_allclose(data.site_xpos[site], expected[:3, 3], atol=ATOL_POS)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), expected[:3, :3], atol=ATOL_POS)


def test_zero_configuration_matches_closed_form(robot):
    spec, model = robot
    data = posed(spec, model, np.zeros(len(spec.joints)))
    flange = data.site_xpos[oid(model, "site", "attachment_site")]
    if spec.convention == "standard":
        (d1, _, _), (_, a2, _), (_, a3, _), (d4, _, _), (d5, _, _), (d6, _, _) = spec.dh
        # UR at q = 0: arm straight out along x, x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
        expected = [a2 + a3, -(d4 + d6), d1 - d5]
    else:
        # Panda at q = 0: upright, flange pointing down: x = a3 + a4 + a6, z = d1 + d3 + d5 - d_flange.
        expected = [0.0825 - 0.0825 + 0.088, 0, 0.333 + 0.316 + 0.384 - 0.107]
    np.testing.assert_allclose(flange, expected, atol=ATOL_POS)


def test_masses_and_centres_of_mass_match_published_tables(robot):
    spec, model = robot
    bodies = [oid(model, "body", n) for n in spec.links]
    # Masses are typed from the tables: equal to the last digit.
    np.testing.assert_allclose(model.body_mass[bodies], spec.mass, rtol=1e-12)
    for q in random_configurations(spec, 10, seed=5):
        data = posed(spec, model, q)
        frames = spec.frames(q)
        for i, body in enumerate(bodies):
            com = spec.link_frame(frames, i) @ np.array([*spec.com[i], 1.0])
            np.testing.assert_allclose(data.xipos[body], com[:3], atol=ATOL_POS, err_msg=spec.links[i])


def world_inertia(model, data, body):
    r = data.ximat[body].reshape(3, 3)
    return r @ np.diag(model.body_inertia[body]) @ r.T


def test_inertia_tensors_are_the_stated_ones(robot):
    """UR: a solid cylinder of the link's mass along the link (as for the UR3); Panda: Gaz et al.'s tensors."""
    spec, model = robot
    q = random_configurations(spec, 1, seed=2)[0]
    data = posed(spec, model, q)
    frames = spec.frames(q)
    for i, name in enumerate(spec.links):
        rot = spec.link_frame(frames, i)[:3, :3]
        if spec.convention == "standard":
            m, r, length = spec.mass[i], spec.cylinder_radius, ur_link_lengths(spec.dh)[i]
            u = np.array(UR_CYLINDER_AXES[i], float)
            local = m * (3 * r**2 + length**2) / 12 * (np.eye(3) - np.outer(u, u)) + m * r**2 / 2 * np.outer(u, u)
        else:
            ixx, ixy, ixz, iyy, iyz, izz = spec.inertia[i]
            local = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        # MuJoCo diagonalises the tensor (principal axes in float64): agreement to ~1e-15 of its size.
        np.testing.assert_allclose(world_inertia(model, data, oid(model, "body", name)), rot @ local @ rot.T,
                                   atol=1e-10, err_msg=name)


def gravity_torques_by_hand(spec, q):
    """tau_j = sum over links i >= j of z_j . ((r_com_i - p_j) x m_i g): the torque gravity exerts on joint j."""
    frames = spec.frames(q)
    coms = [(spec.link_frame(frames, i) @ np.array([*spec.com[i], 1.0]))[:3] for i in range(len(spec.mass))]
    weight = np.array([0, 0, -G])
    tau = np.zeros(len(spec.joints))
    for j in range(len(spec.joints)):
        p, z = spec.joint_axis(frames, j)
        tau[j] = sum(z @ np.cross(coms[i] - p, spec.mass[i] * weight) for i in range(j, len(spec.mass)))
    return tau


def test_gravity_torques_match_hand_computation(robot):
    spec, model = robot
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -G])
    configurations = [np.zeros(len(spec.joints)), np.array(spec.home), *random_configurations(spec, 4, seed=9)]
    for q in configurations:
        data = posed(spec, model, q)  # zero velocity: qfrc_bias is gravity alone, -tau_gravity
        expected = -gravity_torques_by_hand(spec, q)
        # Double-precision sums of a few terms of at most ~100 Nm: agreement to ~1e-13 Nm.
        np.testing.assert_allclose(data.qfrc_bias[qadr(spec, model)], expected, atol=1e-9, err_msg=str(q))


def test_joint_torque_and_speed_limits_are_published_ones(robot):
    spec, model = robot
    for j, name in enumerate(spec.joints):
        joint = oid(model, "joint", name)
        assert model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_HINGE
        if spec.ranges[j] is None:
            assert not model.jnt_limited[joint], name
        else:
            assert model.jnt_limited[joint], name
            # Ranges are written in the MJCF to the 5 decimals of the sources (2 pi as 6.28319).
            np.testing.assert_allclose(model.jnt_range[joint], spec.ranges[j], atol=5e-6, err_msg=name)
        act = oid(model, "actuator", name)
        assert model.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT
        assert model.actuator_trnid[act, 0] == joint
        assert model.actuator_gear[act, 0] == 1.0 and model.actuator_gainprm[act, 0] == 1.0
        assert model.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_NONE
        assert model.actuator_dyntype[act] == mujoco.mjtDyn.mjDYN_NONE
        tau = spec.torque[j]
        assert model.actuator_ctrllimited[act] and model.actuator_forcelimited[act]
        np.testing.assert_array_equal(model.actuator_ctrlrange[act], [-tau, tau])
        np.testing.assert_array_equal(model.actuator_forcerange[act], [-tau, tau])
    speed = model.numeric("max_joint_speed").data
    # Speeds in rad/s to 17 significant digits in the MJCF: the doubles of the ratings.
    np.testing.assert_allclose(speed, spec.speed, rtol=1e-15)
    np.testing.assert_array_equal(model.numeric("max_joint_acceleration").data, spec.accel)
    assert model.nu == len(spec.joints) == model.njnt


def test_armature_is_positive_and_grows_with_the_torque_class(robot):
    """Reflected rotor inertia is an estimate, but a bigger drive never has a smaller rotor (README.md)."""
    spec, model = robot
    armature = np.array([model.dof_armature[model.jnt_dofadr[oid(model, "joint", n)]] for n in spec.joints])
    assert np.all(armature > 0)
    order = np.argsort(spec.torque, kind="stable")
    assert np.all(np.diff(armature[order]) >= 0), (armature, spec.torque)
    for j in range(len(spec.joints)):  # one size class, one armature
        same = np.array(spec.torque) == spec.torque[j]
        assert np.all(armature[same] == armature[j])


def test_structure_names_and_geometry_groups(robot):
    spec, model = robot
    base = oid(model, "body", "base")
    assert model.body_parentid[base] == 0 and model.body_jntnum[base] == 0  # fixed base
    assert oid(model, "key", "home") == 0
    # The keyframe is written to 8 significant digits: within 1e-7 rad of the exact angles.
    np.testing.assert_allclose(model.key_qpos[0][qadr(spec, model)], spec.home, atol=1e-7)
    assert np.all(model.dof_damping == 0) and np.all(model.dof_frictionloss == 0)
    for g in range(model.ngeom):
        if model.geom_group[g] == 2:  # visual: no contacts
            assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
        else:  # collision: group 3, collides with the world only
            assert model.geom_group[g] == 3
            assert model.geom_contype[g] == 1 and model.geom_conaffinity[g] == 0
    for name in spec.links:
        body = oid(model, "body", name)
        assert any(model.geom_bodyid[g] == body and model.geom_group[g] == 3 for g in range(model.ngeom)), name


def test_home_pose_is_inside_the_limits_and_holdable(robot):
    spec, model = robot
    for j, r in enumerate(spec.ranges):
        if r is not None:
            assert r[0] < spec.home[j] < r[1], spec.joints[j]
    holding = -gravity_torques_by_hand(spec, np.array(spec.home))
    assert np.all(np.abs(holding) < np.array(spec.torque)), holding


@pytest.fixture(scope="module", params=NAMES)
def scene(request):
    spec = ROBOTS[request.param]
    return spec, mujoco.MjModel.from_xml_path(str(robot_path(spec.name, "scene.xml")))


def test_scene_has_the_simulators_names(scene):
    spec, model = scene
    wall = oid(model, "body", "wall")
    assert model.body_mocapid[wall] >= 0
    geom = oid(model, "geom", "wall")
    assert model.geom_bodyid[geom] == wall and model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX
    assert model.geom_conaffinity[geom] == 1 and model.geom_contype[geom] == 0
    sensor = oid(model, "sensor", "wall_contact")
    assert model.sensor_type[sensor] == mujoco.mjtSensor.mjSENS_CONTACT
    # The whole arm (the subtree of its root body "base") against the wall body.
    assert model.sensor_objtype[sensor] == mujoco.mjtObj.mjOBJ_XBODY
    assert model.sensor_objid[sensor] == oid(model, "body", "base")
    assert model.sensor_reftype[sensor] == mujoco.mjtObj.mjOBJ_BODY and model.sensor_refid[sensor] == wall
    for cam in ("overview", "contact", "side", "top"):
        oid(model, "camera", cam)
    oid(model, "geom", "floor")
    assert model.vis.global_.offwidth >= 1280 and model.vis.global_.offheight >= 720


def warnings(data):
    return [mujoco.mjtWarning(i).name for i, w in enumerate(data.warning) if w.number]


@pytest.mark.parametrize("holding", [False, True], ids=["zero_torque", "holding_torque"])
def test_scene_steps_one_second_without_warnings(scene, holding):
    spec, model = scene
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, oid(model, "key", "home"))
    mujoco.mj_forward(model, data)
    assert data.ncon == 0, "the home pose touches the floor or the default wall"
    if holding:
        data.ctrl[:] = data.qfrc_bias[: model.nu]
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert not warnings(data), warnings(data)
    assert data.time == pytest.approx(1.0)
    assert np.all(np.isfinite(data.qpos))
    if holding:
        # The exact gravity torque makes home an equilibrium: qacc is 0 to rounding (1e-16) and even
        # the fastest unstable mode (rate sqrt(g / 0.1 m) ~ 10/s) grows it to ~1e-12 rad in 1 s.
        np.testing.assert_allclose(data.qpos, model.key_qpos[0], atol=1e-8)
    else:
        assert np.abs(data.qpos - model.key_qpos[0]).max() > 0.1  # it did fall: gravity is on

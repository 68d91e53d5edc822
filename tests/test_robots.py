"""Any arm: the robots' folders, the registry, the robot of a scenario, the checks of a user's MJCF."""

from __future__ import annotations

import dataclasses
import json
import math
import re
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest

import vphri_mj
from vphri_mj import cli, resolve
from vphri_mj.core.errors import ConfigError, NameLookupError
from vphri_mj.robots import assets
from vphri_mj.scenario.presets import starter
from vphri_mj.scenario.toml import load_scenario, scenario_from_dict
from vphri_mj.scenario.write import scenario_to_toml
from vphri_mj.sim.trajectory import PolynomialTrajectory

ROOT = Path(__file__).resolve().parent.parent


def test_each_robot_has_its_folder_and_the_old_scene_name_is_the_ur3s():
    assert set(assets.robot_names()) == {"ur3", "ur3e", "ur5e", "ur10e", "panda"}
    for robot in assets.robot_names():
        assert assets.model_path(robot) == assets.models_dir() / robot / "scene.xml"
        assert assets.model_path(f"{robot}/{robot}") == assets.models_dir() / robot / f"{robot}.xml"
    assert assets.model_path("scene") == assets.model_path("ur3")  # old scenario files say "scene"
    path = assets.model_path("ur5e")
    assert assets.model_path(str(path)) == path  # a path to an .xml file


def test_unknown_model_names_and_missing_files_are_refused():
    with pytest.raises(NameLookupError, match="Did you mean 'ur5e'"):
        assets.model_path("ur5")
    with pytest.raises(ConfigError, match="does not exist"):
        assets.model_path("nowhere/arm.xml")
    assert vphri_mj.load_model("panda").nu == 7


def test_the_wheel_carries_every_robot_folder():
    include = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["hatch"]["build"]["targets"]["wheel"][
        "force-include"]
    # models_dir looks for vphri_mj/models/ur3/scene.xml first: the whole models/ tree travels there.
    assert include["models"] == "vphri_mj/models"
    assert assets.models_dir().resolve() == (ROOT / "models").resolve()


# --- the registry ---------------------------------------------------------------------------

def _numeric(model, name):
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    return model.numeric_data[model.numeric_adr[i]:model.numeric_adr[i] + model.numeric_size[i]]


def test_the_registry_agrees_with_the_model_files_and_their_readmes():
    counts = {"ur3": 6, "ur3e": 6, "ur5e": 6, "ur10e": 6, "panda": 7}
    assert [r.name for r in vphri_mj.robots()] == list(counts)
    for r in vphri_mj.robots():
        assert r.n == counts[r.name] and r.flange_site == "attachment_site"
        model = mujoco.MjModel.from_xml_path(str(r.path))
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, r.flange_site) >= 0
        # The torque limits are the numbers the model's README quotes (its source's table).
        quoted = re.search(r"([\d.]+(?:, [\d.]+)+) Nm", dict(r.sources)["torque_limit"]).group(1)
        assert r.torque_limit == tuple(float(v) for v in quoted.split(", "))
        assert r.reach_m > 0.4 and r.payload_kg >= 3.0 and 0 < r.moving_mass_kg < r.weight_kg
        # The speed and acceleration tables are the file's <numeric>s, read as they are (no code holds them).
        assert r.speed_limit == tuple(_numeric(model, "max_joint_speed"))
        assert r.accel_limit == tuple(_numeric(model, "max_joint_acceleration"))
    # The UR3 (CB3) datasheet: 180 deg/s on base, shoulder and elbow, 360 deg/s on the wrists.
    assert vphri_mj.robot("ur3").speed_limit == pytest.approx((math.pi,) * 3 + (2 * math.pi,) * 3)
    # Moving masses against the READMEs' sums of link masses: UR3 2.0 + 3.42 + 1.26 + 0.8 + 0.8 + 0.35 kg;
    # the Panda's identified links (Gaz et al.) 16.06 kg. Rounded there to 10 g.
    assert vphri_mj.robot("ur3").moving_mass_kg == pytest.approx(8.63, abs=0.005)
    assert vphri_mj.robot("panda").moving_mass_kg == pytest.approx(16.06, abs=0.005)


def test_vphri_robots_lists_every_robot_with_its_joint_count(capsys):
    assert cli.main(["robots"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split()[1:5] for line in out.splitlines()[1:6]}
    assert rows["panda"] == ["7", "0.855", "3.0", "16.06"] and rows["ur3"] == ["6", "0.500", "3.0", "8.63"]
    assert set(rows) == {"ur3", "ur3e", "ur5e", "ur10e", "panda"}


# --- the robot of a scenario ----------------------------------------------------------------

PANDA_Q0 = [0.0, -0.4, 0.0, -2.2, 0.0, 1.9, 0.8]


def _panda(**sections):
    doc = {"robot": {"model": "panda"}, "trajectory": {"q0": PANDA_Q0, "qf": PANDA_Q0}}
    for key, table in sections.items():
        doc.setdefault(key, {}).update(table)
    return doc


def test_the_default_robot_is_the_ur3_and_the_old_model_key_still_names_it():
    base = {"trajectory": {"q0": [0.0] * 6, "qf": [0.0] * 6}}
    default = resolve(scenario_from_dict(base)).config
    legacy = resolve(scenario_from_dict({**base, "model": "scene"})).config
    assert default == legacy and default.robot.model == "ur3" and default.model == "ur3"
    assert default.robot.joints == vphri_mj.JOINT_NAMES
    old_key = resolve(scenario_from_dict({**base, "model": "ur5e"})).config
    assert old_key.robot.model == "ur5e"  # the old key names a robot too
    with pytest.raises(ConfigError, match="name different robots"):
        resolve(scenario_from_dict({**base, "model": "ur5e", "robot": {"model": "ur10e"}}))


def test_per_joint_vectors_are_checked_against_the_robots_joint_count():
    cfg = resolve(scenario_from_dict(_panda())).config
    assert cfg.robot.joints == tuple(f"joint{i}" for i in range(1, 8)) and len(cfg.controller.kp) == 7
    for section, key in (("joint", "kmax"), ("controller", "kp"), ("robot", "armature"), ("joint", "kmin")):
        with pytest.raises(ConfigError, match=rf"{section}.{key}: the panda has 7 joints; expected 7 numbers, got 6"):
            resolve(scenario_from_dict(_panda(**{section: {key: [1.0] * 6}})))
    with pytest.raises(ConfigError, match="trajectory.q0: the panda has 7 joints; expected 7 numbers, got 6"):
        resolve(scenario_from_dict({"robot": {"model": "panda"}, "trajectory": {"q0": [0.0] * 6, "qf": PANDA_Q0}}))
    # The robot's own joint ranges: the Panda's joint 4 lies in [-3.0718, -0.0698] rad.
    with pytest.raises(ConfigError, match=r"trajectory.qf: joint 4 \(joint4\) value 0.0 is outside the panda's"):
        resolve(scenario_from_dict({"robot": {"model": "panda"}, "trajectory": {"q0": PANDA_Q0, "qf": [0.0] * 7}}))


def test_a_panda_scenario_writes_and_reads_back_equal(tmp_path):
    cfg = resolve(scenario_from_dict(_panda())).config
    path = tmp_path / "panda.toml"
    path.write_text(scenario_to_toml(cfg))
    assert resolve(load_scenario(path)).config == cfg


def test_robot_model_paths_are_read_relative_to_the_scenario_file(tmp_path):
    (tmp_path / "cell").mkdir()
    scene = tmp_path / "cell" / "arm.xml"
    arm = vphri_mj.model_path("ur3/ur3")
    scene.write_text(vphri_mj.model_path("ur3").read_text().replace('file="ur3.xml"', f'file="{arm}"'))
    path = tmp_path / "cell" / "s.toml"
    path.write_text('[robot]\nmodel = "arm.xml"\n[trajectory]\nq0 = [0, 0, 0, 0, 0, 0]\nqf = [0, 0, 0, 0, 0, 0]\n')
    cfg = resolve(load_scenario(path)).config
    assert cfg.robot.model == str(scene.resolve()) == cfg.model
    assert cfg.robot.joints == vphri_mj.JOINT_NAMES  # a file's hinge joints, in order
    path.write_text(path.read_text().replace("arm.xml", "other.xml"))
    with pytest.raises(ConfigError, match="robot.model: the MJCF file 'other.xml' does not exist"):
        resolve(load_scenario(path))


# --- a user's MJCF that cannot be used: ConfigError, exit 2 ---------------------------------

#: A two-link arm: the smallest file the checks below need (each test breaks one thing).
TWO_LINKS = """<mujoco model="two">
  <compiler angle="radian"/>
  <worldbody>
    <body name="base">
      <body name="l1">
        <joint name="j1" type="hinge" axis="0 0 1" range="-3 3"/>
        <geom type="capsule" size="0.03" fromto="0 0 0 0.3 0 0" mass="1"/>
        <body name="l2" pos="0.3 0 0">
          <joint name="j2" type="hinge" axis="0 1 0" range="-3 3"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0.2 0 0" mass="0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" ctrlrange="-20 20"/>
    <motor name="m2" joint="j2" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
"""


def _file(tmp_path, xml, name="arm.xml"):
    path = tmp_path / name
    path.write_text(xml)
    return str(path)


def test_a_good_small_arm_is_described_by_its_file(tmp_path):
    r = vphri_mj.robot(_file(tmp_path, TWO_LINKS))
    assert r.joints == ("j1", "j2") and r.torque_limit == (20.0, 10.0) and r.flange_site is None
    assert r.moving_mass_kg == pytest.approx(1.5, abs=1e-12)  # the two capsules' masses, as written
    assert r.joint_range == ((-3.0, 3.0), (-3.0, 3.0)) and not r.builtin


@pytest.mark.parametrize(
    ("edit", "joints", "match"),
    [
        (None, ("j1", "jj2"), r"has no joint 'jj2'; did you mean 'j2'\?"),
        (('type="hinge" axis="0 1 0"', 'type="slide" axis="0 1 0"'), None, None),  # not a hinge: not a default joint
        (('type="hinge" axis="0 1 0"', 'type="slide" axis="0 1 0"'), ("j1", "j2"),
         "joint 'j2' of the robot of arm.xml is a slide joint; the simulator drives hinge joints only"),
        (('<motor name="m2" joint="j2" ctrlrange="-10 10"/>', ""), None,
         "joint 'j2' of the robot of arm.xml has no actuator"),
        (('<motor name="m2" joint="j2" ctrlrange="-10 10"/>', '<motor name="m2" joint="j2"/>'), None,
         "the actuator of joint 'j2' .* has no torque limit; give it forcerange or ctrlrange"),
        (('<motor name="m2" joint="j2" ctrlrange="-10 10"/>',
          '<position name="m2" joint="j2" kp="10" ctrlrange="-1 1"/>'), None,
         "the actuator 'm2' of joint 'j2' .* is not a torque motor"),
        (('<geom type="capsule" size="0.02" fromto="0 0 0 0.2 0 0" mass="0.5"/>', ""), None,
         "has a moving link without mass \\(body 'l2'"),
    ],
)
def test_unusable_mjcf_files_are_refused_with_what_is_wrong(tmp_path, edit, joints, match):
    xml = TWO_LINKS if edit is None else TWO_LINKS.replace(*edit)
    assert edit is None or xml != TWO_LINKS
    path = _file(tmp_path, xml)
    if match is None:  # the default joints are the file's hinges: the slide is left out, and undriven
        assert vphri_mj.robot(path).joints == ("j1",)
        return
    with pytest.raises(ConfigError, match=match):
        vphri_mj.robot(path, joints)


def test_an_unusable_file_in_a_scenario_exits_2_naming_the_key(tmp_path, capsys):
    _file(tmp_path, TWO_LINKS)
    scenario = tmp_path / "arm.toml"
    scenario.write_text('[robot]\nmodel = "arm.xml"\njoints = ["j1", "j3"]\n'
                        "[trajectory]\nq0 = [0.0, 0.0]\nqf = [0.5, 0.0]\n")
    assert cli.main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "robot.joints: the robot of arm.xml has no joint 'j3'; did you mean 'j2'?" in err and str(scenario) in err
    scenario.write_text(scenario.read_text().replace('"j3"', '"j2"').replace("[robot]", '[robot]\nflange_site = "tip"'))
    assert cli.main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 2
    assert "robot.flange_site: the robot of arm.xml has no site 'tip'" in capsys.readouterr().err


# --- derived parameters (docs/paper-notes.md, "Other robots: derived parameters") -----------

def test_the_kmax_rule_of_the_library_gives_the_paper_presets_kmax():
    # paper-B's Kmax was derived by scripts/derive_paper_kmax.py's rule; the library function is that rule.
    from vphri_mj.robots.derive import paper_kmax, peak_load

    cfg = vphri_mj.preset("paper-B")
    r = vphri_mj.robot("ur3")
    peak = peak_load(r, cfg.trajectory, cfg.robot.link_armature)
    rule = paper_kmax(peak, r.torque_limit, cfg.detection.threshold, cfg.joint.d_low)
    assert tuple(rule["kmax"]) == cfg.joint.kmax  # exact: both rounded to 0.5 Nm/rad


def test_the_pd_rule_is_a_40_rad_s_critically_damped_mode_and_near_the_ur3s_gains():
    from vphri_mj.robots.derive import pd_gains

    cfg = vphri_mj.preset("paper-A")
    r = vphri_mj.robot("ur3")
    kp, kd = pd_gains(r, cfg.trajectory.q0, cfg.robot.armature)
    inertia = kp / 40.0 ** 2
    np.testing.assert_allclose(kd, 2 * 40.0 * inertia, rtol=1e-12)  # zeta = 1: kd = 2 sqrt(kp I)
    # "Roughly the UR3's gains": the proximal joints within 35 % of 800, 800, 400 Nm/rad (measured 16-33 %),
    # the wrists, whose UR3 gains are tuned stiffer than their inertia asks, within a factor 3.5 of 150.
    ratio = kp / np.array(cfg.controller.kp)
    assert np.all(np.abs(ratio[:3] - 1) < 0.35) and np.all((ratio[3:] > 1 / 3.5) & (ratio[3:] < 1))


def test_unset_values_are_derived_per_robot_and_the_ur3_keeps_its_defaults():
    ur3 = resolve(scenario_from_dict({"trajectory": {"q0": [0.0] * 6, "qf": [0.0] * 6}})).config
    assert ur3.joint.kmax == (100.0,) * 6 and ur3.controller.kp == (800.0, 800.0, 400.0, 150.0, 150.0, 150.0)
    assert ur3.robot.armature == (0.15, 0.15, 0.10, 0.03, 0.03, 0.03)  # the model's armature
    panda = resolve(scenario_from_dict(_panda())).config
    assert panda.robot.armature == vphri_mj.robot("panda").armature == (0.23,) * 4 + (0.03,) * 3
    assert panda.joint.k == panda.joint.kmax and all(k >= 0.5 for k in panda.joint.kmax)
    # The detection torque follows from the torque limits: 0.2 tau_max, so a yielding joint's spring
    # capacity (0.187 Kmax) stays below it, a gravity-loaded one's need not.
    given = resolve(scenario_from_dict(_panda(joint={"kmax": [50.0] * 7}, controller={"kp": [100.0] * 7}))).config
    assert given.joint.kmax == (50.0,) * 7 and given.controller.kp == (100.0,) * 7
    assert given.controller.kd == panda.controller.kd  # kd alone still derived


def test_vphri_preset_robot_prints_a_runnable_scenario_with_the_derived_values(tmp_path, capsys):
    assert cli.main(["preset", "panda"]) == 0
    text = capsys.readouterr().out
    assert "derived" in text.splitlines()[1] and 'model = "panda"' in text
    path = tmp_path / "p.toml"
    path.write_text(text)
    cfg = resolve(load_scenario(path)).config
    assert len(cfg.joint.kmax) == 7 and cfg == resolve(starter("panda")).config


# --- any arm runs: a user's 3-joint MJCF through the CLI, the Panda in A and B ---------------

#: A 3-joint arm with what the simulator needs of a scene (models/ur3/scene.xml): hinges with limits,
#: torque motors with limits, collision capsules (contype 1, conaffinity 0), a mocap `wall` body with a
#: `wall` geom of class `wall` (contype 0, conaffinity 1) and the `wall_contact` sensor on the subtree of
#: `base`. Link masses come from the geoms (no <inertial>), as in many hand-written files.
THREE_JOINTS = """<mujoco model="three">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <default>
    <default class="wall">
      <geom type="box" contype="0" conaffinity="1" condim="1" solref="-75000 -50" solimp="0.95 0.95 0.001 0.5 2"/>
    </default>
    <default class="link"><geom type="capsule" contype="1" conaffinity="0"/></default>
  </default>
  <worldbody>
    <camera name="overview" pos="-0.6 -1.2 0.8" xyaxes="0.819 -0.573 0 0.253 0.361 0.897"/>
    <body name="base">
      <geom type="cylinder" size="0.05 0.05" pos="0 0 0.05" contype="0" conaffinity="0" mass="2"/>
      <body name="link1" pos="0 0 0.1">
        <joint name="j1" axis="0 0 1" range="-3 3" armature="0.1"/>
        <geom class="link" size="0.04" fromto="0 0 0 0 0 0.1" mass="2"/>
        <body name="link2" pos="0 0 0.1">
          <joint name="j2" axis="0 1 0" range="-2 2" armature="0.1"/>
          <geom class="link" size="0.03" fromto="0 0 0 0.3 0 0" mass="1.5"/>
          <body name="link3" pos="0.3 0 0">
            <joint name="j3" axis="0 1 0" range="-2.5 2.5" armature="0.03"/>
            <geom class="link" size="0.025" fromto="0 0 0 0.25 0 0" mass="0.8"/>
            <site name="tip" pos="0.25 0 0"/>
          </body>
        </body>
      </body>
    </body>
    <body name="wall" mocap="true" pos="0.4 0.4 0.2">
      <geom name="wall" class="wall" size="0.2 0.02 0.2"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" ctrlrange="-40 40"/>
    <motor name="m2" joint="j2" ctrlrange="-40 40"/>
    <motor name="m3" joint="j3" ctrlrange="-15 15"/>
  </actuator>
  <sensor>
    <contact name="wall_contact" subtree1="base" body2="wall" data="found force torque dist pos normal"
             reduce="netforce" num="1"/>
  </sensor>
</mujoco>
"""
#: Case B, every per-joint parameter derived; joint 1 turns 1 rad towards a wall whose face lies along
#: the ray at 45 degrees, from 0.35 to 0.75 m out, 20 mm thick.
THREE_TOML = """name = "three"
case = "B"
duration = 2.0
[robot]
model = "arm.xml"
flange_site = "tip"
[trajectory]
q0 = [0.0, 0.0, 0.3]
qf = [1.0, 0.0, 0.3]
[wall]
pos = [0.38891, 0.38891, 0.2]
euler = [0.0, 0.0, 0.785398]
size = [0.2, 0.02, 0.2]
"""


def test_a_users_three_joint_arm_runs_case_b_through_the_cli_with_derived_parameters(tmp_path, capsys):
    (tmp_path / "arm.xml").write_text(THREE_JOINTS)
    (tmp_path / "arm.toml").write_text(THREE_TOML)
    out = tmp_path / "out"
    assert cli.main(["run", str(tmp_path / "arm.toml"), "--out", str(out)]) == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    written = resolve(load_scenario(out / "scenario.toml")).config
    assert written.robot.joints == ("j1", "j2", "j3") and len(written.joint.kmax) == 3
    # First contact, by hand: the arm sweeps radially; the wall's nearest part is its inner vertical edge,
    # at 0.35 m along the 45 degree ray and 0.02 m off it towards the arm, which the forearm capsule
    # (radius 0.025 m) meets when joint 1 reaches pi/4 - atan(0.02/0.35) - asin(0.025/|edge|) = 0.6569 rad.
    edge = math.hypot(0.35, 0.02)
    angle = math.pi / 4 - math.atan(0.02 / 0.35) - math.asin(0.025 / edge)
    traj = PolynomialTrajectory((0.0, 0.0, 0.3), (1.0, 0.0, 0.3), 2.0, 6)
    q, qd, qdd = np.zeros(3), np.zeros(3), np.zeros(3)
    t_hit = next(t for t in np.arange(0.0, 2.0, 1e-5) if traj.evaluate(t, q, qd, qdd) is None and q[0] >= angle)
    # 3 ms: the row's time convention (one 1 ms step) plus joint 1 lagging its desired angle by up to
    # 2e-3 rad at 1.0 rad/s (case B's spring deflection under the arm's inertia).
    assert summary["first_contact_time_s"] == pytest.approx(t_hit, abs=3e-3)
    assert summary["peak_contact_force_N"] > 0 and math.isfinite(summary["peak_contact_force_N"])
    # At the edge the force acts along the contact normal (from the edge to the capsule's axis), so the impact is
    # the closed form v_n sqrt(Ks m_eff) at the first touch's normal (measured: 121.2 N against 121.7 N; before,
    # along the nearest face, 560.7 N against a closed form of 36.1 N at that face's 20 mm/s).
    assert summary["impact_peak_force_N"] == pytest.approx(summary["impact_closed_form_peak_N"], rel=0.02)


@pytest.mark.parametrize("case", ["A", "B"])
def test_the_panda_runs_free_motion_finite_and_on_its_trajectory(case):
    cfg = dataclasses.replace(starter("panda"), case=case, duration=1.0)  # no wall, derived parameters
    rec = vphri_mj.simulate(cfg).recording
    assert rec.length == cfg.n_steps
    q, q_d = rec["q"][:rec.length], rec["q_d"][:rec.length]
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(rec["qd"][:rec.length]))
    # On its trajectory: within 1 % of the 0.5 rad motion on every joint (measured: A 2e-5 rad, the
    # exact feedforward; B 1.1e-3 rad, the virtual spring's deflection under the arm's inertia).
    assert np.abs(q - q_d).max() < 5e-3
    assert np.all(np.abs(rec["qd"][:rec.length]).max(axis=0) < vphri_mj.robot("panda").speed_limit)


def test_torque_limits_can_be_given_where_the_file_has_none(tmp_path):
    """robot.torque_limit replaces the actuators' ranges: a motor without one is then accepted, and the
    given limits saturate the motor (in the model too) and set the detection's tau_max."""
    xml = TWO_LINKS.replace('<motor name="m2" joint="j2" ctrlrange="-10 10"/>', '<motor name="m2" joint="j2"/>')
    path = _file(tmp_path, xml)
    with pytest.raises(ConfigError, match="has no torque limit"):
        vphri_mj.robot(path)
    assert vphri_mj.robot(path, torque_limit=(10.0, 7.5)).torque_limit == (10.0, 7.5)
    with pytest.raises(ConfigError, match=r"robot.torque_limit: the robot of arm.xml has 2 joints; expected 2"):
        vphri_mj.robot(path, torque_limit=(10.0, 7.5, 3.0))
    cfg = vphri_mj.preset("paper-B")
    given = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, torque_limit=(30.0, 56, 28, 12, 12, 12)))
    sc = vphri_mj.Scenario(given)
    np.testing.assert_array_equal(sc.plant.torque_limit, [30, 56, 28, 12, 12, 12])
    a = sc.plant.act_idx[0]
    assert tuple(sc.plant.model.actuator_ctrlrange[a]) == (-30.0, 30.0)
    # q1's detection torque falls from 0.2 x 56 to 0.2 x 30 = 6 Nm: B now detects (paper-B never does).
    assert vphri_mj.simulate(cfg).summary()["detection_time_s"] is None
    assert vphri_mj.simulate(given).summary()["detection_time_s"] is not None

"""Tasks through Cartesian waypoints (vphri_mj.robots.task): the IK by an independent forward kinematics,
the segments' timing against the scaled limits, continuity, the freeze on the task's time, errors,
the TOML round trip, and every pick-and-place preset."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import tomllib

import mujoco
import numpy as np
import pytest

import vphri_mj
from vphri_mj import cli, resolve
from vphri_mj.core.errors import ConfigError
from vphri_mj.robots import ik, kinematics, motion, task
from vphri_mj.robots.motion import path, reference, segments
from vphri_mj.robots.registry import robot
from vphri_mj.scenario import config, fields, parts, write
from vphri_mj.scenario import config as C
from vphri_mj.scenario import toml as scenario_io
from vphri_mj.sim.trajectory import PolynomialTrajectory

ROBOTS = ("ur3", "ur3e", "ur5e", "ur10e", "panda")
PICK_PLACE = [f"{r}-pick-place-{c}" for r in ROBOTS for c in ("A", "B")]


@pytest.fixture(scope="module")
def ur3():
    return vphri_mj.preset("ur3-pick-place-A")


@functools.cache
def _model(name: str) -> mujoco.MjModel:
    """The scenario's own model, compiled once per process (read only here: each call gets its own MjData)."""
    return vphri_mj.load_model(name)


def _flange_fk(cfg, q):
    """The flange site's position and rotation at joint angles q: mj_kinematics on the scenario's own
    model, written here without vphri_mj.robots.task (an independent check of the IK)."""
    model = _model(cfg.model)
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, cfg.robot.flange_site)
    for name, v in zip(cfg.robot.joints, q, strict=True):
        data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]] = v
    mujoco.mj_kinematics(model, data)
    return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()


@pytest.mark.parametrize("name", ["ur3-pick-place-A", "panda-pick-place-A"])
def test_the_flange_reaches_each_waypoint_with_home_orientation(name):
    cfg = vphri_mj.preset(name)
    _, rot_home = _flange_fk(cfg, cfg.task.home)
    assert rot_home[2, 2] < -0.9999  # the presets' home: the tool points down
    for q, p in zip(cfg.task.joints, cfg.task.waypoints, strict=True):
        pos, rot = _flange_fk(cfg, q)
        # The IK stops below 1/100 of its refusal tolerances (0.1 mm, 1 mrad): 1 um and 10 urad.
        assert np.linalg.norm(pos - np.array(p)) < ik.POSITION_TOL / 100
        angle = math.acos(min(1.0, (np.trace(rot.T @ rot_home) - 1) / 2))
        assert angle < ik.ORIENTATION_TOL / 100
        r = robot(cfg.robot.model)
        for v, rng in zip(q, r.joint_range, strict=True):  # within the joint limits
            assert rng is None or rng[0] <= v <= rng[1]


def test_ik_stays_on_one_branch(ur3):
    """Seeded from the previous solution: the way back up to 'above pick' returns to the joint solution
    of the first 'above pick' (the same branch), not merely to the same flange pose."""
    j = np.array(ur3.task.joints)
    assert np.allclose(j[0], j[2], atol=1e-4)  # 1e-4 rad: the IK's 1 um, 10 urad convergence in joint space
    assert np.allclose(j[3], j[5], atol=1e-4)


@pytest.mark.parametrize("name", ["ur3-pick-place-A", "panda-pick-place-A"])
def test_each_segment_peaks_at_the_scaled_limits(name):
    """Closed-form durations against a dense numerical maximum: no joint over its scaled speed or
    acceleration limit, and the binding joint of each segment at one of them."""
    cfg = vphri_mj.preset(name)
    r = robot(cfg.robot.model)
    a = cfg.task.speed_scale
    v_lim, a_lim = a * np.array(r.speed_limit), a * np.array(r.accel_limit)
    seg = segments(cfg)
    traj = path(cfg)
    n = seg.q0.shape[1]
    q, qd, qdd = np.zeros(n), np.zeros(n), np.zeros(n)
    for start, dur in zip(seg.starts, seg.durations, strict=True):
        v_peak, a_peak = np.zeros(n), np.zeros(n)
        for t in np.linspace(start, start + dur, 20001):
            traj.evaluate(t, q, qd, qdd)
            v_peak, a_peak = np.maximum(v_peak, np.abs(qd)), np.maximum(a_peak, np.abs(qdd))
        # Sampling 20001 points finds a smooth peak to a relative (h/T)^2 ~ 1e-8 below it; 1e-6 covers it.
        usage = np.maximum(v_peak / v_lim, a_peak / a_lim)
        assert usage.max() <= 1 + 1e-9
        assert usage.max() == pytest.approx(1.0, rel=1e-6)


def test_segments_join_at_rest():
    """q_d, qd_d and qdd_d continuous at every join (rest to rest): just before and after each join the
    speed and acceleration are near zero and the positions agree."""
    cfg = vphri_mj.preset("ur3-pick-place-A")
    seg = segments(cfg)
    traj = path(cfg)
    n = seg.q0.shape[1]
    eps = 1e-6  # [s]: s' ~ (t/T)^2 and s'' ~ t/T near the ends, so qd ~ 1e-12, qdd ~ 1e-5 rad/s^2 there
    for i in range(len(seg.starts) - 1):
        end, nxt = seg.starts[i] + seg.durations[i], seg.starts[i + 1]
        before = [np.zeros(n) for _ in range(3)]
        after = [np.zeros(n) for _ in range(3)]
        traj.evaluate(end - eps, *before)
        traj.evaluate(nxt + eps, *after)
        assert np.allclose(before[0], after[0], atol=1e-9)  # the same joint waypoint (a dwell in between)
        for b, c in zip(before[1:], after[1:], strict=True):
            assert np.abs(b).max() < 1e-4 and np.abs(c).max() < 1e-4
        q, qd, qdd = (np.zeros(n) for _ in range(3))
        traj.evaluate(0.5 * (end + nxt), q, qd, qdd)  # the dwell: at rest on the waypoint
        assert np.array_equal(qd, np.zeros(n)) and np.array_equal(qdd, np.zeros(n))
        assert np.allclose(q, seg.q0[i + 1], atol=1e-12)


def test_one_segment_is_the_joint_space_polynomial():
    """A joint-space scenario's segments give exactly (bit for bit) the polynomial of before."""
    cfg = vphri_mj.preset("paper-B")
    tr = cfg.trajectory
    old = PolynomialTrajectory(tr.q0, tr.qf, tr.t_final, tr.order)
    new = path(cfg)
    a, b = [np.zeros(6) for _ in range(3)], [np.zeros(6) for _ in range(3)]
    for t in np.linspace(-0.1, 2.1, 301):
        old.evaluate(t, *a, rate=0.7)
        new.evaluate(t, *b, rate=0.7)
        for x, y in zip(a, b, strict=True):
            assert np.array_equal(x, y)


def test_duration_defaults_to_the_task_end_plus_settling(ur3):
    assert ur3.duration == pytest.approx(ur3.task.end + config.SETTLE_S, abs=1e-6)
    assert ur3.trajectory.q0 == ur3.task.home and ur3.trajectory.t_final == ur3.task.end
    seg = segments(ur3)
    assert seg.t_final == pytest.approx(ur3.task.end, abs=1e-12)
    assert len(seg.starts) == len(ur3.task.waypoints) + 1  # return_home: one more segment


def test_flange_path_passes_every_waypoint(ur3):
    times, pos = motion.flange_path(ur3, n=50)
    assert times.shape == (50,) and pos.shape == (50, 3)
    seg = segments(ur3)
    ends = seg.starts + seg.durations
    q = reference(ur3, ends[:-1])
    for qi, p in zip(q, ur3.task.waypoints, strict=True):
        assert np.linalg.norm(_flange_fk(ur3, qi)[0] - np.array(p)) < ik.POSITION_TOL / 100
    assert np.allclose(pos[0], _flange_fk(ur3, ur3.task.home)[0], atol=1e-12)
    assert np.allclose(pos[-1], pos[0], atol=1e-9)  # back home
    with pytest.raises(ConfigError, match="n must be"):
        motion.flange_path(ur3, n=1)


def test_flange_positions_are_mj_kinematics_row_by_row_to_the_bit(ur3):
    """The compiled flange_positions (sim.speeds.site_positions) against mj_kinematics row by row in Python, bit for
    bit, on a path with rows held still (taken from the row before), a -0.0 beside a 0.0 (equal, but not to the bit:
    posed afresh) and a NaN row repeated (equal to the bit: the same pose)."""
    model = vphri_mj.load_model(ur3.model)
    qpos_idx = np.array([model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
                         for j in ur3.robot.joints])
    q = reference(ur3, np.linspace(0.0, ur3.trajectory.t_final, 40))
    q = np.concatenate([q, np.repeat(q[-1:], 5, axis=0), np.zeros((1, 6)), -np.zeros((1, 6)), np.full((2, 6), np.nan)])
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ur3.robot.flange_site)
    expected = np.empty((q.shape[0], 3))
    for k, row in enumerate(q):
        data.qpos[qpos_idx] = row
        mujoco.mj_kinematics(model, data)
        expected[k] = data.site_xpos[site]
    got = kinematics.flange_positions(model, qpos_idx, q, ur3.robot.flange_site)
    assert got.tobytes() == expected.tobytes()
    with pytest.raises(ValueError, match="no site 'nowhere'"):
        kinematics.flange_positions(model, qpos_idx, q, "nowhere")


def test_the_freeze_stops_the_task_time():
    """After the detection the interpolation time, the task's time, and the desired state stay constant."""
    cfg = vphri_mj.preset("ur3-pick-place-A")
    cfg = dataclasses.replace(cfg, duration=cfg.task.end - 4.0)  # the contact is at about 5 s of 11.4
    rec = vphri_mj.simulate(cfg).recording
    det = np.flatnonzero(rec["detected"] > 0)
    assert det.size, "the hand must be hit and detected"
    k = det[0]
    t_i = rec["t_interp"]
    assert t_i[k] < cfg.task.end - 1.0  # frozen in the middle of the task
    assert np.all(t_i[k + 1:] == t_i[k + 1])
    q_d = rec["q_d"]
    assert np.array_equal(q_d[k + 1:], np.broadcast_to(q_d[k + 1], q_d[k + 1:].shape))


@pytest.mark.slow
def test_an_unreachable_waypoint_is_refused_by_name(ur3):
    wps = list(ur3.task.waypoints)
    wps[3] = (1.5, 0.2, 0.3)  # 1.5 m from the base: three times the UR3's reach
    with pytest.raises(ConfigError, match=r"task\.waypoints\[3\]: the flange cannot reach \(1\.5000, 0\.2000, "
                                          r"0\.3000\) m .*IK residual \d"):
        resolve(dataclasses.replace(ur3, task=dataclasses.replace(ur3.task, waypoints=tuple(wps), joints=None,
                                                                  durations=None)))


@pytest.mark.parametrize(("change", "message"), [
    (dict(speed_scale=0.0), "task.speed_scale: must be > 0.0"),
    (dict(speed_scale=1.5), "task.speed_scale: must be <= 1.0"),
    (dict(waypoints=((0.1, 0.2),)), r"task.waypoints\[0\]: expected 3 numbers"),
    (dict(waypoints=()), "task.waypoints: expected a list"),
    (dict(orientation=(1.0, 0.0, 0.0, 0.5)), "task.orientation: a unit quaternion"),
    (dict(dwell=-1.0), "task.dwell: must be >= 0"),
    (dict(order=4), "task.order: must be one of"),
    (dict(home=(0.0,) * 5), "task.home: the ur3 has 6 joints"),
    (dict(durations=(1.0,) * 7), r"task.durations\[0\]: 1.0 s is not the segment's duration"),
    (dict(joints=((0.0,) * 6,) * 6), r"task.joints\[0\]: the flange there is .* off task.waypoints\[0\]"),
])
def test_bad_task_values_are_named(ur3, change, message):
    with pytest.raises(ConfigError, match=message):
        resolve(dataclasses.replace(ur3, task=dataclasses.replace(ur3.task, **change)))


def test_a_file_gives_trajectory_or_task(tmp_path, ur3):
    text = write.scenario_to_toml(ur3)
    assert "[trajectory]" not in text and "[task]" in text
    both = tmp_path / "both.toml"
    both.write_text(text + "\n[trajectory]\nq0 = [0, 0, 0, 0, 0, 0]\nqf = [0, 0, 0, 0, 0, 0]\n")
    with pytest.raises(ConfigError, match=r"\[trajectory\] and \[task\] both given"):
        resolve(vphri_mj.load_scenario(both))
    missing = tmp_path / "missing.toml"
    missing.write_text('[task]\nhome = [1.2, -1.2, 1.4, -1.77, -1.5708, 0.0]\n')
    with pytest.raises(ConfigError, match=r"task.waypoints: missing"):
        resolve(vphri_mj.load_scenario(missing))


def test_the_task_round_trips_through_toml(tmp_path, ur3):
    path_ = tmp_path / "s.toml"
    path_.write_text(write.scenario_to_toml(ur3))
    doc = tomllib.loads(path_.read_text())
    assert doc["task"]["joints"] and doc["task"]["durations"]  # the IK's result and the times are recorded
    assert resolve(vphri_mj.load_scenario(path_)).config == ur3


def test_a_speed_override_derives_the_times_again(ur3):
    """flatten leaves out what the task derives, so a sweep's task.speed_scale retimes the task
    (the IK's joints are kept: speed does not move the path)."""
    flat = write.flatten(ur3)
    assert "task.durations" not in flat and "duration" not in flat and "trajectory.q0" not in flat
    slow = resolve(scenario_io.scenario_from_dict(write.unflatten({**flat, "task.speed_scale": 0.25}))).config
    assert slow.task.joints == ur3.task.joints
    # Every segment is speed- or acceleration-bound: T ~ 1/a or 1/sqrt(a), so halving a lengthens it by 2 or sqrt 2.
    ratio = np.array(slow.task.durations) / np.array(ur3.task.durations)
    assert np.all((np.isclose(ratio, 2.0, rtol=1e-9)) | (np.isclose(ratio, math.sqrt(2.0), rtol=1e-9)) |
                  ((ratio > math.sqrt(2.0)) & (ratio < 2.0)))
    assert slow.duration == pytest.approx(slow.task.end + config.SETTLE_S, abs=1e-6)


def test_closed_form_peaks_of_the_time_scalings():
    """max |s'| and max |s''| against a dense sampling (the 6th order's max s' = 2.0736 at 0.6 by hand)."""
    from vphri_mj.sim.trajectory import time_scaling

    for order in fields.ORDERS:
        s1, s2 = task.peaks(order)
        _, c1, c2 = time_scaling(order)
        x = np.linspace(0, 1, 200001)
        assert s1 == pytest.approx(np.abs(np.polynomial.polynomial.polyval(x, c1)).max(), rel=1e-9)
        assert s2 == pytest.approx(np.abs(np.polynomial.polynomial.polyval(x, c2)).max(), rel=1e-9)
    assert task.peaks(6)[0] == pytest.approx(60 * 0.6 ** 3 - 120 * 0.6 ** 4 + 60 * 0.6 ** 5, rel=1e-12)


def test_scenario_toml_of_a_task_run_reproduces_it(tmp_path):
    first, again = tmp_path / "first", tmp_path / "again"
    # duration 7.5 s: past the first contact, on the descent to place at 7.09 s.
    assert cli.main(["run", "ur3-pick-place-B", "--out", str(first), "--set", "duration=7.5"]) == 0
    assert cli.main(["run", str(first / "scenario.toml"), "--out", str(again)]) == 0
    a = json.loads((first / "summary.json").read_text())
    b = json.loads((again / "summary.json").read_text())
    assert a == b and a["first_contact_time_s"] is not None


@pytest.mark.slow
@pytest.mark.parametrize("name", PICK_PLACE)
def test_every_pick_place_preset_runs_detects_and_freezes(name):
    """Every pick-and-place preset meets the hand and is a valid run; case A detects the pinch and
    freezes within the task. Case B need not: on the place spot its springs yield under the press
    (the final force 0 N) and the estimate stays below the threshold on most robots
    (docs/design-notes.md, "Valid runs only: drive limits and the presets"); where it detects, it
    freezes within the task."""
    cfg = vphri_mj.preset(name)
    s = vphri_mj.simulate(cfg).summary()
    assert s["first_contact_time_s"] is not None and s["valid"], s["invalid_reasons"]
    if cfg.case == "A":
        assert s["detection_time_s"] is not None
    if s["detection_time_s"] is not None:
        assert s["frozen_at_s"] is not None and s["frozen_at_s"] < cfg.task.end  # frozen within the task
    else:
        assert s["final_contact_force_N"] == 0.0  # not detected: the arm has left the hand by the end


def test_a_users_mjcf_with_other_joints_and_its_own_limits(tmp_path):
    """A file's robot: its <numeric> speed and acceleration limits time the task, and a joint of the
    scene that is not the robot's (a slider) is held by the IK, not used to reach the waypoints."""
    from vphri_mj.robots.assets import model_path
    from vphri_mj.robots.builtin import UR_JOINTS

    # The arm's own speed and acceleration tables are left out: the scene below gives its own.
    arm = (model_path("ur3").parent / "ur3.xml").read_text()
    (tmp_path / "ur3.xml").write_text(arm[:arm.index("  <custom>")] + arm[arm.index("</custom>\n") + 10:])
    (tmp_path / "scene.xml").write_text("""<mujoco model="ur3 and a slider">
  <include file="ur3.xml"/>
  <custom>
    <numeric name="max_joint_speed" data="3 3 3 6 6 6"/>
    <numeric name="max_joint_acceleration" data="4 4 4 4 4 4"/>
  </custom>
  <worldbody>
    <body name="cart" pos="1 0 0"><joint name="slider" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.05 0.05 0.05" mass="1"/></body>
  </worldbody>
</mujoco>""")
    home = (1.2, -1.2, 1.4, -1.7708, -1.5708, 0.0)
    wps = ((0.085, -0.3896, 0.2547), (0.3939, -0.062, 0.2547))
    cfg = resolve(C.ScenarioConfig(task=C.TaskConfig(home=home, waypoints=wps, return_home=False),
                                   robot=C.RobotConfig(model=str(tmp_path / "scene.xml"), joints=UR_JOINTS,
                                                       flange_site="attachment_site"),
                                   wall=parts.WallConfig(enabled=False))).config
    r = robot(cfg.robot.model, UR_JOINTS, "attachment_site")
    assert r.accel_limit == (4.0,) * 6
    for q, p in zip(cfg.task.joints, wps, strict=True):
        assert np.linalg.norm(kinematics.Kinematics(r).flange(q)[0] - np.array(p)) < ik.POSITION_TOL / 100
    rows = np.array([home, *cfg.task.joints])
    expected = task.min_durations(rows, np.array([3, 3, 3, 6, 6, 6.0]), np.full(6, 4.0), 0.5, 6)
    assert np.allclose(cfg.task.durations, expected, rtol=1e-15, atol=0)
    # robot.flange_site unset: the file's site named attachment_site is the flange.
    unset = resolve(dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, flange_site=None))).config
    assert unset.robot.flange_site == "attachment_site" and unset.task.joints == cfg.task.joints

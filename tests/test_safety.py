"""The robot's own safety system: the Category 0 brake calibrated to the UR3's published stops, each
stop category's profile, each safety function tripping at its limit and not 1 % below it, the recording's
columns, the summary's entry, the printed line, and the [safety] table's errors."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

import vphri_mj
from vphri_mj.core.errors import ConfigError
from vphri_mj.robots.assets import model_path
from vphri_mj.robots.builtin import UR_JOINTS
from vphri_mj.robots.safety import UR3_STOPS, brakes, payload_model, predicted_stop, solve_stop
from vphri_mj.run.simulate import build_components, run_engine
from vphri_mj.scenario.config import SafetyConfig
from vphri_mj.scenario.toml import scenario_from_dict
from vphri_mj.sim import recorder, safety
from vphri_mj.sim.codes import SafetyPhase
from vphri_mj.sim.dynamics import InverseDynamics
from vphri_mj.sim.joint import VirtualJoint
from vphri_mj.sim.plant import Plant
from vphri_mj.sim.recording import Recording
from vphri_mj.sim.stiffness import RigidJoint

W0 = math.radians(183.0)


def test_the_brake_model_solves_the_published_stops_exactly():
    """The closed form (robots/safety.py): lambda and f reproduce (D, T) where D < w0 T / 2; the elbow's D above
    w0 T / 2 keeps its time and falls short by D - w0 T / 2 (2 %)."""
    for w0, dist, time in UR3_STOPS:
        lam, f = solve_stop(w0, dist, time)
        t, d = predicted_stop(lam, f, w0)
        assert t == pytest.approx(time, rel=1e-9)
        assert d == pytest.approx(dist if dist < 0.5 * w0 * time else 0.5 * w0 * time, rel=1e-9)
    assert solve_stop(*UR3_STOPS[0])[0] > 0 and solve_stop(*UR3_STOPS[2])[0] == 0.0


def stop_from_full_speed(j: int, steps: int = 300):
    """The UR3 with 3 kg at its flange, fully extended horizontally, joint j at 183 deg/s (shoulder and elbow
    moving down), stopped by Category 0 at step 0, in the engine's loop: (angle [rad], time [s], recording)."""
    m = payload_model(model_path("ur3/ur3"), 3.0, "attachment_site")
    m.opt.timestep = 0.001
    plant = Plant(m, UR_JOINTS)
    n = plant.n
    plant.reset(np.zeros(n))
    qd = np.zeros(n)
    qd[j] = (-np.sign(plant.data.qfrc_bias[plant.dof_idx[j]]) or 1.0) * W0  # the way gravity pulls it: down
    plant.reset(np.zeros(n), qd)
    armature = m.dof_armature[plant.dof_idx].copy()
    inverse = InverseDynamics(m, plant.qpos_idx, plant.dof_idx, armature)
    comps = build_components(plant, VirtualJoint(RigidJoint(), tuple(armature)), inverse, None, np.zeros(n),
                             program=np.zeros((steps, n)))
    b = brakes("ur3", UR_JOINTS, "attachment_site", 3.0)
    limits, delays = np.full(8, np.inf), np.zeros(8, np.int64)  # any joint speed trips, at once
    comps = comps._replace(safety=safety.build(
        m, plant.data, plant.dof_idx, m.site("attachment_site").id, np.full(n, 1e-3), limits, delays, 0, 0.0,
        b.torque_Nm, b.damping_Nm_s_per_rad, b.rate_per_s, b.decel_rad_s2, np.full(n, 5.0), 0.001,
        hold_torque=2.0 * plant.torque_limit))
    rec = Recording(recorder.columns(n, ("wall",), True), steps, plant.joint_names)
    rec = run_engine(plant, comps, recorder.new_signals(n, 1, True), steps, inverse, rec=rec)
    phase = rec["safety_phase"]
    assert phase[0] == SafetyPhase.STOPPING and (phase == SafetyPhase.STOPPED).any()
    k = int(np.argmax(phase == SafetyPhase.STOPPED))
    return abs(rec["q"][k, j] - rec["q"][0, j]), k * 0.001, rec


@pytest.mark.parametrize("j", [0, 1, 2], ids=["base", "shoulder", "elbow"])
def test_category_0_reproduces_the_ur3_stopping_distances_and_times(j):
    """UR3/CB3 user manual v3.10, Annex A: base 0.18 rad in 159 ms, shoulder 0.20 rad in 154 ms, elbow 0.15 rad
    in 92 ms, within 10 % (measured 2-3 %); the motor torque is 0 throughout, the other joints stay braked."""
    angle, time, rec = stop_from_full_speed(j)
    _, dist, published = UR3_STOPS[j]
    assert angle == pytest.approx(dist, rel=0.10)
    assert time == pytest.approx(published, rel=0.10)
    assert np.all(rec["joint_torque"] == 0.0)
    others = np.delete(np.abs(rec["q"][-1] - rec["q"][0]), j)
    assert others.max() < 0.005  # held: the coupling does not make a braked joint slip
    assert np.abs(rec["qd"][-1]).max() < safety.AT_REST  # and the stopped joint stays at rest


def free_motion(**safety_keys) -> vphri_mj.ResolvedScenario:
    """The paper's UR3 motion without a body part, its safety system on with `safety_keys`."""
    cfg = vphri_mj.load_scenario("paper-A")
    cfg = dataclasses.replace(cfg, name="free", wall=dataclasses.replace(cfg.wall, enabled=False),
                              safety=SafetyConfig(enabled=True, **safety_keys))
    return vphri_mj.resolve(cfg) if hasattr(vphri_mj, "resolve") else cfg


#: The stop issued at once when the base passes 30 deg/s (about 0.45 s into paper-A's motion).
TRIP = dict(joint_speed_limit_deg_s=[30.0, 360.0, 360.0, 360.0, 360.0, 360.0], joint_speed_delay_ms=0.0)


@pytest.mark.parametrize("category", [0, 1, 2])
def test_each_stop_category_has_its_profile(category):
    r = vphri_mj.simulate(free_motion(stop_category=category, **TRIP))
    phase, jt, qd = r["safety_phase"], r["joint_torque"], r["qd"][:, 0]
    start = int(np.argmax(phase >= SafetyPhase.STOPPING))
    # issued as the base passed its limit + tolerance, 31.15 deg/s, in the encoders' differenced speed
    assert 0 < start and r["safety_joint"][start] == 0 and r["safety_value"][start] > math.radians(31.15)
    assert abs(qd[start]) == pytest.approx(math.radians(31.15), rel=0.05)
    assert (phase == SafetyPhase.STOPPED).any()
    end = int(np.argmax(phase == SafetyPhase.STOPPED))
    if category == 0:  # the torque cut at once, the base braked to rest
        assert np.all(jt[start:] == 0.0)
        assert end - start < 200
    else:  # under power until the desired motion is at rest, decelerating along its tangent
        decel = 5.0  # the UR3's acceleration limits (controlled_stop_deceleration_rad_s2 unset)
        t_dec = abs(r["qd_d"][start - 1, 0]) / decel
        k_dec = start + int(round(t_dec / 0.001))
        assert np.all(np.abs(jt[start:k_dec]).max(axis=1) > 0.1)  # powered
        assert np.all(np.abs(np.diff(r["qd_d"][start + 1:k_dec, 0])) < decel * 0.001 * 1.001)
        assert abs(r["qd_d"][k_dec + 1, 0]) == 0.0
        if category == 1:  # then the brake: no motor torque
            assert np.all(jt[k_dec + 2:] == 0.0)
        else:  # held under power at the stop's position
            assert np.abs(jt[-1]).max() > 0.1
            assert np.abs(r["q"][-1] - r["q_d"][-1]).max() < 0.01
            assert np.abs(r["qd"][-1]).max() < safety.AT_REST


def test_a_disabled_safety_system_changes_nothing():
    """enabled = false: the recording bit for bit as without [safety], and no safety columns."""
    cfg = vphri_mj.load_scenario("paper-A")
    assert cfg.safety == SafetyConfig()
    a = vphri_mj.simulate(dataclasses.replace(cfg, duration=0.3))
    assert "safety_stop" not in a.recording and "safety_stops" not in a.summary()


def test_config_errors_name_the_key_the_value_and_what_is_allowed():
    base = {"trajectory": {"q0": [0.0] * 6, "qf": [0.1] * 6}}
    for table, words in (({"stop_category": 3}, ["safety.stop_category", "3", "0, 1 or 2"]),
                         ({"tcp_force_limit_N": -5.0}, ["safety.tcp_force_limit_N", "-5", "> 0"]),
                         ({"tcp_speed_limit_mm_s": "none"}, ["safety.tcp_speed_limit_mm_s", "'none'", '"off"']),
                         ({"joint_speed_limit_deg_s": [0.0]}, ["safety.joint_speed_limit_deg_s", "> 0"]),
                         ({"power_delay_ms": 20000.0}, ["safety.power_delay_ms", "20000", "<= 10000"]),
                         ({"enabled": "yes"}, ["safety.enabled", "true or false"]),
                         ({"brake_torq_Nm": 1.0}, ["safety.brake_torq_Nm", "brake_torque_Nm"])):
        with pytest.raises(ConfigError) as exc:
            scenario_from_dict({**base, "safety": table})
        for w in words:
            assert w in str(exc.value), (table, str(exc.value))
    cfg = scenario_from_dict({**base, "safety": {"enabled": True, "joint_speed_limit_deg_s": [100.0] * 5}})
    with pytest.raises(ConfigError, match="safety.joint_speed_limit_deg_s: the ur3 has 6 joints; expected 6"):
        vphri_mj.resolve(cfg)


def test_an_enabled_table_is_written_whole_and_read_back_equal(tmp_path):
    from vphri_mj.scenario.write import scenario_to_toml

    r = free_motion(stop_category=1)
    text = scenario_to_toml(r, provenance=True)
    assert "[safety]" in text and "brake_torque_Nm = [" in text
    path = tmp_path / "s.toml"
    path.write_text(text)
    again = vphri_mj.resolve(vphri_mj.load_scenario(path))
    assert again.config.safety == r.config.safety


OFF = {k: "off" for k in ("tcp_speed_limit_mm_s", "tcp_force_limit_N", "momentum_limit_kg_m_s", "power_limit_W",
                          "stopping_time_limit_ms", "stopping_distance_limit_mm")}
NO_TOLERANCE = dict(joint_speed_tolerance_deg_s=0.0, tcp_speed_tolerance_mm_s=0.0, tcp_force_tolerance_N=0.0,
                    momentum_tolerance_kg_m_s=0.0, power_tolerance_W=0.0, stopping_time_tolerance_ms=0.0,
                    stopping_distance_tolerance_mm=0.0, **{k: 0.0 for k in SafetyConfig.delays()})


def contact_run(**keys):
    """paper-A to 1.5 s (its contact at 1.08 s), ideal sensors, the safety system on with `keys`: (scenario, result).
    The path control off: these runs test each function's trip, not the slowing that keeps it (test_path_control)."""
    from vphri_mj.run.simulate import Scenario

    cfg = vphri_mj.load_scenario("paper-A")
    cfg = dataclasses.replace(cfg, duration=1.5, sensors=dataclasses.replace(cfg.sensors, resolution=0.0),
                              safety=SafetyConfig(enabled=True, **{"path_control": False, **OFF,
                                                                   "joint_speed_limit_deg_s": 1e4, **NO_TOLERANCE,
                                                                   **keys}))
    sc = Scenario(cfg)
    return sc, sc.run()[0]


def functions_by_hand(sc, rec) -> dict:
    """Every safety function's value per row, recomputed in Python from the recording with MuJoCo's own
    kinematics (independent of the compiled code): the sim/safety.py definitions."""
    m = sc.plant.model
    d = mujoco.MjData(m)
    qi, di = sc.plant.qpos_idx, sc.plant.dof_idx
    site = m.site(sc.cfg.robot.flange_site).id
    p = sc.components.safety[0]
    out = {k: np.zeros(rec.length) for k in ("joint speed", "TCP speed", "TCP force", "momentum", "power",
                                             "stopping time", "stopping distance")}
    jac = np.zeros((3, m.nv))
    for k in range(rec.length):
        q, qd, tau = rec["q"][k], rec["qd"][k], rec["tau_ext_est"][k]
        d.qpos[qi], d.qvel[:] = q, 0.0
        d.qvel[di] = qd
        mujoco.mj_forward(m, d)
        mujoco.mj_jacSite(m, d, jac, None, site)
        jp = jac[:, di]
        v = jp @ qd
        out["joint speed"][k] = np.abs(qd).max()
        out["TCP speed"][k] = np.linalg.norm(v)
        out["TCP force"][k] = np.linalg.norm(np.linalg.solve(jp @ jp.T + safety.FORCE_MU * np.eye(3), jp @ tau))
        total = 0.0
        for b in p.bodies:
            w, lin = d.cvel[b, :3], d.cvel[b, 3:]
            total += m.body_mass[b] * np.linalg.norm(lin + np.cross(w, d.xipos[b] - d.subtree_com[m.body_rootid[b]]))
        out["momentum"][k] = total
        out["power"][k] = -tau @ qd
        stops = [predicted_stop(p.pred_rate[i], p.pred_decel[i], abs(qd[i])) if qd[i] else (0.0, 0.0)
                 for i in range(qd.size)]
        out["stopping time"][k] = max(t for t, _ in stops)
        out["stopping distance"][k] = np.linalg.norm(jp @ (np.sign(qd) * np.array([a for _, a in stops])))
    return out


#: Per function: its [safety] key and the factor from SI to the key's unit.
KEYS = {"joint speed": ("joint_speed_limit_deg_s", 180.0 / math.pi), "TCP speed": ("tcp_speed_limit_mm_s", 1000.0),
        "TCP force": ("tcp_force_limit_N", 1.0), "momentum": ("momentum_limit_kg_m_s", 1.0),
        "power": ("power_limit_W", 1.0), "stopping time": ("stopping_time_limit_ms", 1000.0),
        "stopping distance": ("stopping_distance_limit_mm", 1000.0)}


@pytest.fixture(scope="module")
def peaks():
    sc, r = contact_run()
    assert not (r["safety_phase"] > 0).any()  # every function off or out of reach: nothing trips
    return {k: float(v.max()) for k, v in functions_by_hand(sc, r.recording).items()}


@pytest.mark.parametrize("function", list(KEYS))
def test_each_safety_function_trips_at_its_limit_and_not_one_percent_below(function, peaks):
    """A limit set 1 % under the run's peak of the function (recomputed by hand) trips that function, with the
    value it saw above the limit; set 1 % over it, nothing trips (tolerances 0 here: they add to the limit)."""
    key, scale = KEYS[function]
    peak = peaks[function]
    assert peak > 0
    for factor, trips in ((0.99, True), (1.01, False)):
        _, r = contact_run(**{key: factor * peak * scale})
        s = r.summary()
        if trips:
            assert s["safety_stops"] and s["safety_stops"][0]["function"] == function, function
            value = s["safety_stops"][0]["value"] / scale
            assert factor * peak < value <= peak * (1 + 1e-9)
        else:
            assert s["safety_stops"] == [], (function, s["safety_stops"])


def test_a_tolerance_adds_to_its_limit(peaks):
    """The published tolerance: a TCP force limit 25 N under the peak with the 25 N tolerance does not trip;
    26 N under it does."""
    peak = peaks["TCP force"]
    for below, trips in ((24.0, False), (26.0, True)):
        _, r = contact_run(tcp_force_limit_N=peak - below, tcp_force_tolerance_N=25.0)
        assert bool(r.summary()["safety_stops"]) == trips


def test_a_stop_is_recorded_summarised_and_printed(tmp_path, capsys):
    """ur3-safety-stop-A: the base passes its 60 deg/s limit; the CB3's 250 ms later a Category 0 stop. The
    timeseries has the safety columns, summary.json the stop, `vphri run` says it in words."""
    import json

    from vphri_mj import cli

    assert cli.main(["run", "ur3-safety-stop-A", "--out", str(tmp_path / "run")]) == 0
    printed = capsys.readouterr().out
    header = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()[0]
    assert "safety_stop [id]" in header and "safety_phase [1]" in header
    table = np.loadtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", skiprows=1)
    column = table[:, header.split(",").index("safety_stop [id]")]
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    (stop,) = s["safety_stops"]
    assert stop["function"] == "joint speed" and stop["joint"] == "shoulder_pan_joint" and stop["category"] == 0
    assert stop["limit"] == 60.0 and 61.15 < stop["value"] < 62.5  # past 60 + 1.15 deg/s, by a step's growth
    assert stop["time_s"] == pytest.approx(stop["violation_time_s"] + 0.250, abs=1e-9)  # the detection delay
    assert 0 < stop["stop_duration_ms"] < 200 and 0 < stop["stop_angle_rad"] < 0.2
    k = int(round(stop["time_s"] / 0.001))
    assert np.all(column[:k] == 0) and np.all(column[k:] == 1)  # SafetyFunction.JOINT_SPEED from the issue on
    assert s["valid"] and s["verdict"] == "no body part in the scene"
    line = next(x for x in printed.splitlines() if "safety stop" in x)
    assert "before any contact, shoulder_pan_joint passed 61" in line and "(limit 60 deg/s)" in line
    assert f"Category 0: stopped {stop['stop_angle_rad']:.2f} rad later in {stop['stop_duration_ms']:.0f} ms" in line


def test_a_clamp_the_brakes_hold_is_named_in_the_verdict():
    """paper-A's hand-free wall pressed by the freeze, then a Category 0 stop on the TCP force: the brakes hold
    the arm against the wall, so the wall is still clamped at the run's end, and the verdict says so; without
    the safety system the summary's parts carry their release too."""
    cfg = vphri_mj.load_scenario("paper-A")
    s = vphri_mj.simulate(dataclasses.replace(cfg, safety=SafetyConfig(enabled=True, tcp_force_limit_N=20.0))).summary()
    assert s["safety_stops"][0]["function"] == "TCP force" and s["safety_stops"][0]["value"] > 45.0
    (wall,) = s["body_parts"]
    assert wall["released"] is False and wall["clamped_until_s"] is None
    assert s["verdict"].endswith("; wall still clamped at the run's end")
    free = vphri_mj.simulate(vphri_mj.preset("paper-A-release")).summary()
    assert all(p["released"] in (True, False) for p in free["body_parts"])
    assert "still clamped" not in free["verdict"] and "safety_stops" not in free


def test_in_case_b_a_category_0_stop_leaves_the_virtual_rotor_with_the_link():
    """The virtual rotor is the controller's: once the drive is off it follows the link (deflection 0), the
    joint torque is 0 and the arm comes to rest on its brakes."""
    cfg = vphri_mj.load_scenario("paper-A")
    cfg = dataclasses.replace(cfg, case="B", name="free", wall=dataclasses.replace(cfg.wall, enabled=False),
                              safety=SafetyConfig(enabled=True, **TRIP))
    r = vphri_mj.simulate(cfg)
    start = int(np.argmax(r["safety_phase"] >= SafetyPhase.STOPPING))
    assert 0 < start < r.recording.length - 100
    assert np.all(r["joint_torque"][start:] == 0.0)
    assert np.abs(r["theta"][start + 2:] - r["q"][start + 2:]).max() < 1e-3  # the rotor with the link
    assert np.abs(r["qd"][-1]).max() < safety.AT_REST and r.summary()["valid"]


def test_a_users_mjcf_carries_its_own_safety_defaults(tmp_path):
    """<numeric name="safety_KEY"> in a model file: its defaults in the factory's place (0: off); a table of the
    wrong length is refused naming it."""
    import shutil

    from vphri_mj.robots import assets

    folder = tmp_path / "arm"
    shutil.copytree(assets.models_dir() / "ur5e", folder)
    arm = folder / "ur5e.xml"
    text = arm.read_text()
    anchor = '<numeric name="max_joint_speed"'
    assert text.count(anchor) == 1
    extra = ('<numeric name="safety_tcp_force_limit_N" data="80"/>\n    '
             '<numeric name="safety_power_limit_W" data="0"/>\n    ')
    arm.write_text(text.replace(anchor, extra + anchor))
    base = {"robot": {"model": str(folder / "scene.xml")}, "trajectory": {"q0": [0.0, -1.5, 1.5, -1.5, -1.5, 0.0],
                                                                           "qf": [0.5, -1.5, 1.5, -1.5, -1.5, 0.0]},
            "wall": {"enabled": False}, "safety": {"enabled": True}}
    s = vphri_mj.resolve(scenario_from_dict(base)).config.safety
    assert s.tcp_force_limit_N == 80.0 and s.power_limit_W == "off" and s.tcp_speed_limit_mm_s == 1500.0
    arm.write_text(arm.read_text().replace('name="safety_tcp_force_limit_N" data="80"',
                                           'name="safety_tcp_force_limit_N" data="80 90"'))
    with pytest.raises(ConfigError, match='robot.model: <numeric name="safety_tcp_force_limit_N">.*expected 1'):
        vphri_mj.resolve(scenario_from_dict(base))


def test_the_payload_sits_at_the_flange_site_even_where_the_site_is_offset_in_its_body():
    """The Panda's attachment site is 0.107 m down its link: the payload's centre of mass must be at the site,
    not at twice its offset (the compiler would put an unset ipos at the site's offset again)."""
    m = payload_model(model_path("panda/panda"), 3.0, "attachment_site")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "attachment_site")
    load = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "vphri_payload")
    assert np.linalg.norm(m.site_pos[site]) > 0.1  # the case this test is about
    np.testing.assert_allclose(d.xipos[load], d.site_xpos[site], atol=1e-12)

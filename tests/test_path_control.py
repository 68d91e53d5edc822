"""The controller's path control (sim/pathcontrol.py): a task commanded above the TCP speed limit runs at the limit,
on its own path, without a stop; the same task without path control is stopped; a stopping distance limit is kept
by slowing too; a hit that passes the force limit still stops the arm; the [safety] keys' errors."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from test_safety import contact_run, functions_by_hand

import vphri_mj
from vphri_mj.core.errors import ConfigError
from vphri_mj.robots.motion import reference
from vphri_mj.run.simulate import Scenario
from vphri_mj.scenario.config import SafetyConfig

#: A TCP speed limit well under the UR3 task's own peak (561 mm/s at its scale 0.5: the place move).
TCP_LIMIT = 300.0


def task_run(**keys):
    """The UR3 pick-and-place task without its hand, case A, its safety system on (factory defaults) with `keys`:
    (scenario, result, the flange speed per row by hand [mm/s])."""
    cfg = vphri_mj.load_scenario("ur3-pick-place-B-safety")
    cfg = dataclasses.replace(cfg, case="A", wall=dataclasses.replace(cfg.wall, enabled=False),
                              safety=dataclasses.replace(cfg.safety, **keys))
    sc = Scenario(cfg)
    r = sc.run()[0]
    m = sc.plant.model
    d = mujoco.MjData(m)
    site, jac = m.site(sc.cfg.robot.flange_site).id, np.zeros((3, m.nv))
    speed = np.zeros(r.recording.length)
    for k in range(speed.size):
        d.qpos[sc.plant.qpos_idx] = r["q"][k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, jac, None, site)
        speed[k] = 1000.0 * np.linalg.norm(jac[:, sc.plant.dof_idx] @ r["qd"][k])
    return sc, r, speed


@pytest.fixture(scope="module")
def unslowed():
    return task_run(tcp_speed_limit_mm_s="off")


def test_paper_a_s_approach_runs_at_a_tcp_speed_limit_under_its_peak():
    """The fast tier's check: paper-A's motion to its hit, a TCP speed limit at 0.7 x its peak with the published
    50 mm/s tolerance: the flange runs at the limit (within 2 %), no stop; without path control it stops."""
    sc, free = contact_run()
    peak = functions_by_hand(sc, free.recording)["TCP speed"].max()
    keys = dict(tcp_speed_limit_mm_s=1000 * 0.7 * peak, tcp_speed_tolerance_mm_s=50.0)
    sc, r = contact_run(path_control=True, **keys)
    assert r.summary()["safety_stops"] == []
    seen = functions_by_hand(sc, r.recording)["TCP speed"].max()
    assert abs(seen - 0.7 * peak) < 0.02 * 0.7 * peak
    _, stopped = contact_run(**keys)
    assert stopped.summary()["safety_stops"][0]["function"] == "TCP speed"


@pytest.mark.slow
def test_a_task_commanded_above_the_tcp_speed_limit_runs_at_the_limit_on_its_path(unslowed):
    """Commanded at up to 1.8x the limit, the task runs with its flange at the limit within the function's 50 mm/s
    tolerance (measured: 301 mm/s), without a stop; its desired state at each interpolation time is the path's own
    (only the speed dropped: the interpolation time advances slower, down to 0.53 s per s); the run is as much
    longer as the slowing takes, and the task ends in it. Without path control the same limit stops it (TCP speed,
    Category 0)."""
    _, free, free_speed = unslowed
    assert free_speed.max() > 1.8 * TCP_LIMIT and not free.summary()["safety_stops"]
    sc, r, speed = task_run(tcp_speed_limit_mm_s=TCP_LIMIT)
    s = r.summary()
    assert s["safety_stops"] == [] and s["valid"]
    tol = sc.cfg.safety.tcp_speed_tolerance_mm_s
    assert TCP_LIMIT - tol < speed.max() < TCP_LIMIT + tol
    assert abs(speed.max() - TCP_LIMIT) < 0.02 * TCP_LIMIT  # at the limit, not merely under its threshold
    t_i = r["t_interp"].ravel()
    rate = np.diff(t_i) / sc.cfg.timestep
    assert rate.min() < 0.6 and rate.max() <= 1.0 + 1e-9 and np.all(rate >= 0.0)
    # the run is longer by the slowing (scenario.safety.slowed_end), and the task ends within it, settled
    assert sc.cfg.duration > free.config.duration + 0.5
    assert t_i[-1] == pytest.approx(free["t_interp"].ravel()[-1], abs=1e-9)
    done = r.t[np.argmax(t_i >= t_i[-1] - 1e-9)]
    assert sc.cfg.duration - 0.6 < done < sc.cfg.duration - 0.3
    np.testing.assert_allclose(r["q_d"], reference(sc.cfg, t_i), atol=1e-9)  # the path kept
    _, stopped, _ = task_run(tcp_speed_limit_mm_s=TCP_LIMIT, path_control=False)
    stops = stopped.summary()["safety_stops"]
    assert stops and stops[0]["function"] == "TCP speed" and stops[0]["category"] == 0


@pytest.mark.slow
def test_a_fraction_of_the_limit_keeps_the_flange_there(unslowed):
    """path_control_fraction = 0.8: the flange runs at 0.8 x the limit (240 mm/s), no stop."""
    _, r, speed = task_run(tcp_speed_limit_mm_s=TCP_LIMIT, path_control_fraction=0.8)
    assert r.summary()["safety_stops"] == []
    assert abs(speed.max() - 0.8 * TCP_LIMIT) < 0.02 * TCP_LIMIT


def test_the_path_control_keeps_a_stopping_distance_limit_by_slowing():
    """paper-A's motion to its hit, every other function off: a stopping distance limit at half the run's peak
    predicted stop (recomputed by hand) is kept by slowing (the predicted distance at the limit within the
    function's 40 mm tolerance, no stop); without path control the limit stops the arm."""
    sc, free = contact_run()
    peak = functions_by_hand(sc, free.recording)["stopping distance"]
    contact = int(np.argmax(free["contact_force_norm"].ravel() > 0))
    limit = 0.5 * peak[:contact].max()
    keys = dict(stopping_distance_limit_mm=1000 * limit, stopping_distance_tolerance_mm=40.0)
    sc, r = contact_run(path_control=True, **keys)
    assert r.summary()["safety_stops"] == []
    seen = functions_by_hand(sc, r.recording)["stopping distance"]
    assert abs(seen.max() - limit) < 0.040 and seen.max() < limit * 1.05
    assert np.diff(r["t_interp"].ravel()).min() < 0.9 * sc.cfg.timestep  # it slowed
    _, stopped = contact_run(**{**keys, "stopping_distance_tolerance_mm": 0.0})
    assert stopped.summary()["safety_stops"][0]["function"] == "stopping distance"


def test_a_hit_that_passes_the_force_limit_still_stops_the_arm():
    """Path control on every function it governs, the TCP speed limit slowing paper-A's approach: the hit still
    passes a 20 N force limit (its estimate peaks near 66 N at the flange), and the force function stops the arm."""
    sc, free = contact_run()
    speed = functions_by_hand(sc, free.recording)["TCP speed"].max()
    sc, r = contact_run(path_control=True, path_control_functions=("joint_speed", "tcp_speed", "stopping_time",
                                                                     "stopping_distance"),
                        tcp_speed_limit_mm_s=1000 * 0.8 * speed, tcp_speed_tolerance_mm_s=50.0,
                        tcp_force_limit_N=20.0)
    assert np.diff(r["t_interp"].ravel()).min() < 0.9 * sc.cfg.timestep  # slowed before the hit
    stops = r.summary()["safety_stops"]
    assert stops and stops[0]["function"] == "TCP force" and stops[0]["value"] > 20.0
    assert r["contact_force_norm"].max() > 0  # the hit happened


@pytest.mark.parametrize(("keys", "message"), [
    (dict(path_control="yes"), r"safety.path_control: expected true or false, got 'yes'"),
    (dict(path_control_functions=("tcp_speed", "power")), r"safety.path_control_functions: 'power' is no function "
     r"the path control keeps \(allowed: joint_speed, tcp_speed, stopping_time, stopping_distance\)"),
    (dict(path_control_functions=("tcp_speed", "tcp_speed")), r"expected a list of distinct names"),
    (dict(path_control_fraction=0.0), r"safety.path_control_fraction: must be > 0.0, got 0.0"),
    (dict(path_control_fraction=1.5), r"safety.path_control_fraction: must be <= 1.0, got 1.5"),
])
def test_bad_path_control_keys_name_the_key_the_value_and_what_is_allowed(keys, message):
    with pytest.raises(ConfigError, match=message):
        SafetyConfig(enabled=True, **keys)


def test_the_paper_presets_say_they_run_without_a_safety_system():
    """The paper's presets, and the paper's collision on the other robots, are the idealised arm: no safety system,
    and their descriptions say so."""
    papers = [n for n in vphri_mj.preset_names() if n.startswith("paper-") or
              vphri_mj.preset(n).description.startswith("Paper scenario on the")]
    assert len(papers) == 33
    for name in papers:
        cfg = vphri_mj.preset(name)
        assert not cfg.safety.enabled and "no robot safety system" in cfg.description, name


def test_the_override_is_the_largest_speed_within_every_target():
    """sim/pathcontrol.override on numbers worked by hand: a flange moving at |J u| = 0.5 m/s against a 0.3 m/s
    target gives 0.6; a joint target of 0.25 rad/s on u = 0.5 rad/s gives 0.5; a Category 1 stop predicted in
    max |s u_i| / decel_i against a 50 ms target (u = 0.5 rad/s, 5 rad/s^2: 100 ms at full speed) gives 0.5 by
    bisection; the Category 1 stopping distance (|J phi|, phi = s u t / 2 with t itself proportional to s) against a
    quarter of its full-speed value gives 0.5; no target, or one within the 1e-6 deadband, gives exactly 1."""
    from vphri_mj.sim import pathcontrol as P

    n, inf = 2, np.inf
    jac = np.zeros((3, n))
    jac[0, 0] = 1.0  # the flange moves 1 m per rad of joint 0
    dof, phi = np.arange(n), np.zeros(n)
    u = np.array([0.5, 0.0])
    free = np.full(n, inf)
    zeros, decel = np.zeros(n), np.full(n, 5.0)

    def s(joint=free, tcp=inf, time=inf, distance=inf, category=1):
        return P.override(joint, tcp, time, distance, category, zeros, decel, decel, u, jac, dof, phi)

    assert s() == 1.0
    assert s(tcp=0.3) == pytest.approx(0.6, rel=1e-12)
    assert s(joint=np.array([0.25, inf])) == pytest.approx(0.5, rel=1e-12)
    assert s(time=0.05) == pytest.approx(0.5, abs=1e-9)
    full = P.extent(1, zeros, decel, decel, u, 1.0, jac, dof, phi)[1]  # 0.5 * 0.5 * 0.1 = 0.025 m
    assert full == pytest.approx(0.025, rel=1e-12)
    assert s(distance=full / 4) == pytest.approx(0.5, abs=1e-9)
    assert s(tcp=0.5 * (1 - 1e-7)) == 1.0  # within the deadband
    assert s(tcp=0.3, joint=np.array([0.25, inf]), time=0.05) == pytest.approx(0.5, abs=1e-9)  # the lowest wins


def test_an_unreachable_stopping_target_slows_the_task_but_never_stalls_it():
    """A stopping distance target no motion meets (1e-30 m) gives the bisection's floor, 2^-40 of full speed, not
    0: an override of 0 would freeze the task for good (the path control skips a step of rate 0)."""
    from vphri_mj.sim import pathcontrol as P

    jac = np.zeros((3, 1))
    jac[0, 0] = 1.0
    s = P.override(np.full(1, np.inf), np.inf, np.inf, 1e-30, 1, np.zeros(1), np.full(1, 5.0), np.full(1, 5.0),
                   np.array([0.5]), jac, np.arange(1), np.zeros(1))
    assert 0.0 < s <= 2.0 ** -P.BISECTIONS


def test_a_slowed_task_s_run_is_longer_by_the_slowing_and_an_unslowed_one_is_not():
    """resolve's duration: the task's end + 0.5 s, the end the slowed one (scenario.safety.slowed_end) where the
    path control slows the task (measured: 0.93 s more at a 300 mm/s TCP speed limit, 2.76 s at 30 deg/s on every
    joint), exactly the task's own where nothing is slowed (the factory limits here, or the path control off)."""
    cfg = vphri_mj.load_scenario("ur3-pick-place-B-safety")
    factory = vphri_mj.resolve(cfg).config
    assert factory.duration == pytest.approx(11.377608 + 0.5, abs=1e-6)
    for keys, longer in ((dict(tcp_speed_limit_mm_s=300.0), 0.934),
                         (dict(path_control_functions=("joint_speed",), joint_speed_limit_deg_s=30.0), 2.758),
                         (dict(tcp_speed_limit_mm_s=300.0, path_control=False), 0.0)):
        slowed = vphri_mj.resolve(dataclasses.replace(cfg, safety=dataclasses.replace(cfg.safety, **keys))).config
        assert slowed.duration == pytest.approx(factory.duration + longer, abs=0.01), keys

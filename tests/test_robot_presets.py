"""The paper's collision on every other bundled robot: <robot>-A, -B, -B-physical (scripts/design_robot_wall.py).

Each preset must load with its robot's joint count, pass the pre-run checks (placement and stability:
warnings of coarse integration are allowed, a refusal is not), and meet its wall head-on near
0.54 T_f, the fraction of the motion at which paper-B's arm meets its wall (1.08 s of 2 s). A 7-DoF
run (the Panda), A and B, with and without the wall: without it nothing touches and nothing is
detected; with it, B's impact peak is the damped one-mass model's (tests/test_wall.py).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from scripts_module import load_script

import vphri_mj
from vphri_mj.report import palette
from vphri_mj.robots.registry import robot
from vphri_mj.sim.trajectory import PolynomialTrajectory

ROBOTS = ("ur3e", "ur5e", "ur10e", "panda")
CASES = ("A", "B", "B-physical")
PRESETS = [f"{r}-{c}" for r in ROBOTS for c in CASES]
FRACTION = 0.54  # paper-B's first contact, 1.08 s of T_f = 2 s


def test_every_robot_has_its_three_presets_and_they_are_the_cases():
    names = set(vphri_mj.preset_names())
    assert set(PRESETS) <= names
    assert set(palette.ROBOT_PRESETS) == set(PRESETS)
    for name in PRESETS:
        assert palette.CASE_PRESETS[name] == vphri_mj.preset(name).case


@pytest.mark.parametrize("name", PRESETS)
def test_robot_preset_loads_and_passes_the_checks(name):
    cfg = vphri_mj.preset(name)
    r = robot(name.split("-", 1)[0])
    assert cfg.robot.model == r.model and len(cfg.trajectory.q0) == r.n
    # Per-joint values have one entry per joint of this robot (7 on the Panda).
    for vec in (cfg.joint.kmax, cfg.controller.kp, cfg.controller.kd, cfg.robot.armature):
        assert len(vec) == r.n and all(math.isfinite(v) and v > 0 for v in vec)
    modes = vphri_mj.Scenario(cfg).check()  # a refusal raises ConfigError; coarse modes only warn
    assert modes and all(m["omega_dt"] < 2.0 for m in modes)


@pytest.mark.parametrize("name", [f"{r}-B" for r in ROBOTS])
def test_the_desired_motion_touches_the_wall_at_the_design_time(name):
    """The design rule itself: along the desired trajectory (perfect tracking) the first touch is at
    0.54 T_f. The script bisects the wall's angle to 30 halvings and samples the touch every 0.5 ms,
    and the preset rounds the wall to 0.1 mm and 1e-4 rad; at the contact the flange moves 0.3-0.8 m/s,
    so the rounding moves the touch by at most 0.2 ms: the touch is within one 0.5 ms sample plus that."""
    cfg = vphri_mj.preset(name)
    touch = load_script("design_robot_wall").first_touch(cfg, cfg.wall, dt=1e-4)
    assert abs(touch - FRACTION * cfg.trajectory.t_final) <= 0.7e-3


def _flange_speed(cfg, t: float) -> float:
    """The flange's speed [m/s] along the desired trajectory at t (finite difference over 1 ms)."""
    design = load_script("design_robot_wall")
    kin = design.Kinematics(cfg)
    pos = []
    for s in (t - 5e-4, t + 5e-4):
        kin.pose(s)
        pos.append(kin.data.site_xpos[kin.site].copy())
    return float(np.linalg.norm(pos[1] - pos[0]) / 1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("name", PRESETS)
def test_robot_preset_meets_its_wall_head_on_near_the_design_time(preset_run, name):
    """The closed-loop arm touches within 0.01 T_f (20 ms) of 0.54 T_f: it lags or leads its desired
    trajectory by its tracking error (case B's link leads: its rotor runs ahead by the deflection),
    measured 0-9 ms at these contact speeds. Head-on: the approach speed normal to the wall is more
    than half the flange's speed (measured 0.76-0.90 of it; a grazing first touch of the wall's edge,
    what the UR e-Series' home poses gave, has about zero normal speed). Forces finite and below
    ten times ISO/TS 15066's transient abdomen limit (220 N): plausible, not a runaway."""
    cfg = vphri_mj.preset(name)
    s = preset_run(name).summary()
    t_c = FRACTION * cfg.trajectory.t_final
    assert abs(s["first_contact_time_s"] - t_c) <= 0.01 * cfg.trajectory.t_final
    assert s["impact_normal_speed_m_s"] > 0.5 * _flange_speed(cfg, t_c)
    for key in ("peak_contact_force_N", "final_contact_force_N", "impact_peak_force_N"):
        assert math.isfinite(s[key]) and 0.0 <= s[key] < 2200.0, (key, s[key])
    assert s["peak_contact_force_N"] > 0.0


def _inertial_deflection(cfg) -> np.ndarray:
    """Per joint, I_j1 max_t |qdd_1(t)| / Kmax_j: the spring deflection that carries the link inertia's
    reaction to the base turn (the joint-space inertia at q0, link side, no armature)."""
    model = vphri_mj.load_model(cfg.model)
    model.dof_armature[:] = 0.0
    data = mujoco.MjData(model)
    data.qpos[:7] = cfg.trajectory.q0
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    traj = PolynomialTrajectory(cfg.trajectory.q0, cfg.trajectory.qf, cfg.trajectory.t_final, 6)
    q, qd, qdd = np.zeros(7), np.zeros(7), np.zeros(7)
    peak = 0.0
    for t in np.arange(0.0, cfg.trajectory.t_final, 1e-3):
        traj.evaluate(t, q, qd, qdd)
        peak = max(peak, abs(qdd[0]))
    return np.abs(inertia[:7, 0]) * peak / np.asarray(cfg.joint.kmax)


def _free(cfg):
    return dataclasses.replace(cfg, name=cfg.name + "-free", wall=dataclasses.replace(cfg.wall, enabled=False))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["A", "B"])
def test_panda_7_dof_collision_with_and_without_the_wall(preset_run, case):
    from test_wall import impact_window_peak

    cfg = vphri_mj.preset(f"panda-{case}")
    free = vphri_mj.simulate(_free(cfg))
    fs = free.summary()
    # Without the wall: nothing touches and nothing is detected; the 7 joints follow their trajectory to
    # its end (the freeze never takes hold). A's stiff PD: within 1e-3 rad of qf (its largest tracking
    # error is 1e-4 rad). B's undamped virtual spring (joint.damping 0) is left ringing after the motion:
    # at most by the deflection that carries the links' inertia torque of the turn,
    # I_j1 max|qdd_1| / Kmax_j on joints 1 and 3 (0.035 and 0.033 rad; measured 0.010 rad at T_f).
    assert not np.any(free["n_contacts"] > 0) and fs["first_contact_time_s"] is None
    assert fs["detection_time_s"] is None
    assert free["q"].shape[1] == 7
    error = np.abs(free["q"][-1] - np.asarray(cfg.trajectory.qf))
    if case == "A":
        assert error.max() < 1e-3
    else:
        assert np.all(error < _inertial_deflection(cfg) + 1e-3)
    hit = preset_run(f"panda-{case}")
    s = hit.summary()
    assert s["first_contact_time_s"] is not None and np.all(np.isfinite(hit["contact_force_norm"]))
    if case == "B":
        # B does not detect before its peak (as paper-B): the impact is one mass on the Eq. 13 wall,
        # and the damped one-mass model is a lower bound within 4 % (tests/test_wall.py's tolerance,
        # measured there 0.65-3.05 % below on the UR3; here 1.8 %).
        peak, _ = impact_window_peak(hit)
        model = s["impact_damped_model_peak_N"]
        assert model <= peak <= 1.04 * model
    else:
        # A detects (its freeze takes hold at the peak, tests/test_scenario.py): after contact, and
        # within the 30 ms impact.
        assert s["first_contact_time_s"] < s["detection_time_s"] < s["first_contact_time_s"] + 0.03


@pytest.mark.slow
def test_the_rule_reproduces_paper_b_wall_on_the_ur3():
    """design_robot_wall.py is design_paper_wall.py with lengths in units of the reach: on the UR3
    (reach 0.5 m) and paper-B's motion it places paper-B's wall, to the preset's 4 printed decimals
    (rounding: 5e-5 m and 5e-5 rad, and the bisection's 2^-30 of its bracket is far below that)."""
    design = load_script("design_robot_wall")
    cfg = vphri_mj.preset("paper-B")
    wall = design.design_wall(cfg, robot("ur3").reach_m)
    assert np.allclose(wall.pos, cfg.wall.pos, atol=6e-5) and np.allclose(wall.size, cfg.wall.size, atol=6e-5)
    assert wall.euler[2] == pytest.approx(cfg.wall.euler[2], abs=6e-5)


@pytest.mark.slow
def test_figures_draw_a_7_dof_pair(preset_run, tmp_path):
    """Every reproduce figure on the Panda's A and B (7 joints): fig6 and fig8 assumed 6 joints before."""
    from vphri_mj.report import figures

    results = {"A": preset_run("panda-A"), "B": preset_run("panda-B")}
    for filename, make in figures.ALL.items():
        assert make(results, tmp_path / filename).stat().st_size > 0


@pytest.mark.slow
def test_fig9_draws_the_papers_ur3_forces_only_for_the_ur3(preset_run, tmp_path, monkeypatch):
    from vphri_mj.report import figures

    figs = []
    monkeypatch.setattr(figures, "save", lambda fig, path: figs.append(fig) or path)
    figures.fig9_force({"A": preset_run("panda-A"), "B": preset_run("panda-B")}, tmp_path / "9.png")
    figures.fig9_force({"A": preset_run("paper-A"), "B": preset_run("paper-B")}, tmp_path / "9u.png")
    paper = {figures.PAPER_FORCE_ZERO, *(v for case in figures.PAPER.values() for v in case.values())}

    def drawn(fig):  # x of vertical and y of horizontal lines on the whole-run axes
        values = set()
        for line in fig.axes[0].get_lines():
            for data in (line.get_xdata(), line.get_ydata()):
                data = np.atleast_1d(data)
                if data.size and len(set(data)) == 1:
                    values.add(float(data[0]))
        return values

    assert not paper & drawn(figs[0])
    assert paper <= drawn(figs[1])

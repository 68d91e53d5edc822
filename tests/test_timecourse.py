"""Case B's time course against the paper's stated times (docs/paper-notes.md, "The paper's time
courses against ours"): the start option joint.start, the extraction of scripts/timecourse.py and
the paper's marks on Fig. 8 and 9."""

import dataclasses

import mujoco
import numpy as np
import pytest
from scripts_module import load_script

import vphri_mj
from vphri_mj.core.errors import ConfigError
from vphri_mj.report import figures
from vphri_mj.run.simulate import Scenario


def _start(name: str, start: str, reaction: str | None = None):
    cfg = vphri_mj.preset(name)
    cfg = dataclasses.replace(cfg, joint=dataclasses.replace(cfg.joint, start=start))
    if reaction is not None:
        cfg = dataclasses.replace(cfg, detection=dataclasses.replace(cfg.detection, reaction=reaction))
    return cfg


def _gravity(cfg) -> np.ndarray:
    """g(q0) per joint [Nm], from MuJoCo's bias force at rest (independent of the loop's RNE copy)."""
    sc = Scenario(cfg)
    m = sc.plant.model
    d = mujoco.MjData(m)
    d.qpos[sc.plant.qpos_idx] = cfg.trajectory.q0
    mujoco.mj_forward(m, d)
    return d.qfrc_bias[sc.plant.dof_idx].copy()


@pytest.fixture(scope="module")
def paper_b():
    return vphri_mj.simulate(vphri_mj.preset("paper-B"))


def test_the_default_start_is_the_static_equilibrium():
    # The presets do not set joint.start; their numbers are pinned by tests/test_golden.py.
    assert vphri_mj.preset("paper-B").joint.start == "equilibrium"
    assert vphri_mj.JointConfig().start == "equilibrium"


def test_an_unknown_start_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"joint\.start.*'equilibrium'.*'q0'.*got 'rest'"):
        vphri_mj.JointConfig(start="rest")


def test_q0_start_has_zero_deflection_and_the_estimator_sees_the_whole_weight():
    cfg = _start("paper-B", "q0", reaction="none")
    r = vphri_mj.simulate(cfg)
    kmax = np.array(cfg.joint.kmax)
    assert np.all(r["theta"][0] == r["q"][0])  # rotor and link both at q0: zero deflection
    assert np.all(r["q"][0] == np.array(cfg.trajectory.q0))
    # Zero deflection is inside Eq. 11's first branch: K starts at Kmax, so the paper's first zone
    # (K rising to Kmax) cannot appear from this start.
    assert np.all(r["K"][0] == kmax)
    # The spring carries nothing yet, so Eq. 15's estimate is tau_hat = g(q0) (q_d = q0, zero speed
    # and acceleration at t = 0). The sensed q is quantised: up to one encoder count of deflection,
    # Kmax x resolution of spring torque.
    g0 = _gravity(cfg)
    tol = kmax * cfg.sensors.resolution + 1e-9
    assert np.all(np.abs(r["tau_ext_est"][0] - g0) <= tol)
    # With the paper's freeze that weight alone trips the detection at t = 0 wherever
    # |g(q0)| >= 0.2 tau_max (here q3: 7.1 Nm against 5.6 Nm): a false alarm, the arm never moves.
    assert np.any(np.abs(g0) / r.torque_limit >= cfg.detection.threshold + 0.01)
    frozen = vphri_mj.simulate(_start("paper-B", "q0"))
    assert frozen.summary()["detection_time_s"] == 0.0
    assert frozen.summary()["first_contact_time_s"] is None


def test_q0_start_the_link_sags_onto_its_spring():
    """From zero deflection the deflection grows (the link sags under gravity), the opposite of the
    paper's first zone where it decreases."""
    cfg = _start("paper-B", "q0", reaction="none")
    r = vphri_mj.simulate(cfg)
    g0 = _gravity(cfg)
    static = np.abs(vphri_mj.VirtualJoint(cfg.stiffness_law(), cfg.rotor_inertia()).static_deflection(g0))
    early = np.abs(r["theta"] - r["q"])[r.t < 0.5]
    for j in (1, 2):  # q2 and q3 carry the arm's weight
        # A load applied at once to a spring overshoots to at most twice the static deflection
        # (undamped); it cannot stay below the static one. The rotor's PD adds damping, so in between.
        assert static[j] < early[:, j].max() < 2 * static[j]
        assert early[0, j] == 0.0 and early[50, j] > 0.5 * static[j]  # growing from zero within 50 ms


def test_rotor_zero_start_shows_the_first_zone_on_q1():
    """With every rotor at 0 rad (a simulation integrator's default state) and the link at q0, the
    deflection starts at -q0 and decreases as the rotor's PD takes it to its reference: K1 rises
    from Kmin to Kmax within the paper's first zone (0-0.2 s)."""
    cfg = _start("paper-B", "rotor-zero", reaction="none")
    r = vphri_mj.simulate(cfg)
    d1 = np.abs(r["theta"][:, 0] - r["q"][:, 0])
    k1 = r["K"][:, 0]
    assert d1[0] == pytest.approx(abs(cfg.trajectory.q0[0]), abs=1e-12)
    assert k1[0] == cfg.joint.kmin[0]  # 1.2 rad is beyond Eq. 11's 0.5236 rad: Kmin
    rise = int(np.flatnonzero(k1 >= 0.9 * cfg.joint.kmax[0])[0])
    # The rotor must cover 1.2 rad minus the deflection at 0.9 Kmax (0.151 rad) against the nearly
    # free link; accelerating all the way at the motor's 56 Nm on B = 0.15 kg m^2 takes
    # sqrt(2 x 1.05 / 373) = 0.075 s, a lower bound. The paper's zone ends at 0.2 s.
    assert 0.075 <= r.t[rise] <= 0.2
    assert d1[rise] < 0.2 * d1[0]


def test_extraction_marks_where_k1_leaves_0_9_kmax_and_reaches_kmin(paper_b):
    tc = load_script("timecourse")
    out = tc.times(paper_b)
    cfg = paper_b.config
    # The deflection at which Eq. 11's middle branch, Kmin sin 4d + Kmax cos 3d, gives 0.9 Kmax on q1,
    # solved here on a 1e-6 rad grid (the loop's law is not used).
    kmin, kmax = cfg.joint.kmin[0], cfg.joint.kmax[0]
    d = np.arange(cfg.joint.d_low, cfg.joint.d_high, 1e-6)
    d09 = d[np.flatnonzero(kmin * np.sin(4 * d) + kmax * np.cos(3 * d) < 0.9 * kmax)[0]]
    i = int(round(out["k_leaves_0.9kmax_s"] / cfg.timestep))
    defl = np.abs(paper_b["deflection"][:, 0])
    # K is evaluated on the sensed deflection, the recorded one on the true q: one encoder count apart.
    tol = cfg.sensors.resolution + 1e-6
    assert defl[i] >= d09 - tol and defl[i - 1] <= d09 + tol
    j = int(round(out["k_reaches_kmin_s"] / cfg.timestep))
    assert defl[j] >= cfg.joint.d_high - tol and defl[j - 1] < cfg.joint.d_high + tol
    # Slower than the paper's collapse (0.12 s from contact to Kmin), as docs/paper-notes.md says: the
    # rotor opens the gap at the trajectory's speed (q1's peak 1.04 rad/s) against a link the wall
    # holds, so 0.151 -> 0.5236 rad takes about 0.36 s (0.49 s measured: the wall lets the link
    # follow part of the way). Twice the paper's 0.12 s is far below either.
    assert out["collapse_s"] > 2 * tc.PAPER["collapse_s"]


def test_force_zero_time_is_where_the_force_stays_below_1_n(paper_b):
    t0 = figures.force_zero_time(paper_b)
    f, t = paper_b["contact_force_norm"], paper_b.t
    k = int(round(t0 / paper_b.config.timestep))
    assert np.all(f[k:] < figures.FORCE_ZERO) and f[k - 1] >= figures.FORCE_ZERO
    assert t[k] == t0


def test_fig8_and_fig9_mark_the_papers_times(paper_b, monkeypatch, tmp_path):
    figs = []
    monkeypatch.setattr(figures, "save", lambda fig, path: figs.append(fig) or path)
    a = vphri_mj.simulate(vphri_mj.preset("paper-A"))
    figures.fig8_stiffness({"A": a, "B": paper_b}, tmp_path / "8.png")
    figures.fig9_force({"A": a, "B": paper_b}, tmp_path / "9.png")

    def vlines(ax):
        return {round(float(line.get_xdata()[0]), 6) for line in ax.get_lines()
                if len(set(np.atleast_1d(line.get_xdata()))) == 1 and line.get_linestyle() == "-."}

    for ax in figs[0].axes:
        assert set(figures.PAPER_ZONES) <= vlines(ax)
    whole = figs[1].axes[0]
    assert {figures.PAPER_FORCE_ZERO, round(figures.force_zero_time(paper_b), 6)} <= vlines(whole)


def test_the_papers_own_course_is_like_the_paper_and_the_presets_are_not(paper_b):
    tc = load_script("timecourse")
    c = tc.PAPER["contact_s"]
    paper = {"leave_after_contact_s": tc.PAPER["k_leaves_0.9kmax_s"] - c,
             "kmin_after_contact_s": tc.PAPER["k_reaches_kmin_s"] - c,
             "force_zero_after_contact_s": tc.PAPER["force_zero_s"] - c}
    assert tc.like_paper(paper) and tc.distance(paper) == pytest.approx(0.0, abs=1e-12)
    ours = tc.times(paper_b)
    assert not ours["like_paper"]  # it starts 0.16 s late and takes 0.49 s (docs/paper-notes.md)
    assert ours["leave_after_contact_s"] > tc.LEAVE_TOL

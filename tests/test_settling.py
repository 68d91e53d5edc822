"""Settling of case B's link and the damped virtual spring (joint.damping), against closed forms."""

import dataclasses
import math

import numpy as np
import pytest
from test_joint import one_joint

import vphri_mj
from vphri_mj import ConstantStiffness, VirtualJoint, resolve
from vphri_mj.analysis.settling import settling_time
from vphri_mj.core.errors import ConfigError, SimulationError
from vphri_mj.run.simulate import run_open_loop
from vphri_mj.run.stability import damping_rate, largest_stable_dt
from vphri_mj.scenario.config import JointConfig, ScenarioConfig, TrajectoryConfig
from vphri_mj.sim.joint import damping_for_ratio, link_mode

LINK = 0.01  # the link's inertia about the hinge [kg m^2] (test_joint.one_joint's)


def two_inertia(dt, k, b, ds, d0=0.1, duration=1.0):
    """Rotor b and link LINK on a spring k with damping ds, released from deflection d0, no torque."""
    plant = one_joint(dt)  # no gravity, no armature, its centre of mass on the hinge
    plant.reset(np.zeros(1))
    joint = VirtualJoint(ConstantStiffness(k=(k,)), rotor_inertia=(b,), damping=(ds,))
    return run_open_loop(plant, joint, np.zeros((int(round(duration / dt)), 1)), deflection=np.array([d0]))


def test_damped_spring_matches_the_two_inertia_closed_form():
    """Hand calculation: the relative coordinate d = theta - q of two inertias B and I on a spring K
    with damper D_s is mu d'' + D_s d' + K d = 0, mu = B I / (B + I): omega_n = sqrt(K / mu),
    zeta = D_s / (2 sqrt(K mu)). K = 50, B = 0.02, I = 0.01: mu = 0.02 / 3 kg m^2, omega_n =
    86.60 rad/s; D_s = 0.11547 gives zeta = 0.1000."""
    k, b, ds = 50.0, 0.02, 0.11547
    mu = b * LINK / (b + LINK)
    omega_n, zeta = math.sqrt(k / mu), ds / (2 * math.sqrt(k * mu))
    assert zeta == pytest.approx(0.1, abs=1e-4)
    rec = two_inertia(1e-4, k, b, ds)
    d, t = rec["deflection"], rec["t"]
    peaks = np.flatnonzero((d[1:-1] > d[:-2]) & (d[1:-1] >= d[2:]) & (d[1:-1] > 0)) + 1
    assert peaks.size >= 5
    # Logarithmic decrement over successive positive peaks: delta = 2 pi zeta / sqrt(1 - zeta^2).
    delta = np.mean(np.log(d[peaks[:-1]] / d[peaks[1:]]))
    measured_zeta = delta / math.sqrt(4 * math.pi ** 2 + delta ** 2)
    omega_d = 2 * math.pi / np.mean(np.diff(t[peaks]))
    # Symplectic Euler with the explicit damper: |z|^2 = 1 - c dt per step (c = D_s / mu = 17.3 1/s),
    # so the decay rate is off by about c dt / 2 = 0.09 %, the frequency by (omega dt)^2 / 8 = 0.01 %;
    # peaks sampled every 1e-4 s move each period by at most dt / T = 0.14 %: 1 % holds all of it.
    assert measured_zeta == pytest.approx(zeta, rel=0.01)
    assert omega_d == pytest.approx(omega_n * math.sqrt(1 - zeta ** 2), rel=0.01)
    # The linearised mode of vphri_mj.sim.joint agrees with the same closed form (no PD: Kp = Kd = 0).
    w, z = link_mode(k, b, LINK, 0.0, 0.0, ds)
    assert w == pytest.approx(omega_n, rel=1e-9) and z == pytest.approx(zeta, rel=1e-9)


def test_link_mode_limits_and_the_inverse():
    """With the rotor held rigidly (Kp -> inf) the link hangs on the spring alone: omega_n =
    sqrt(K / I), zeta = D_s / (2 sqrt(K I)); damping_for_ratio inverts link_mode."""
    k, b, link, ds = 49.0, 0.15, 0.43, 3.0
    w, z = link_mode(k, b, link, 1e9, 0.0, ds)
    # The rotor's residual compliance K / Kp = 5e-8 shifts omega by about that much.
    assert w == pytest.approx(math.sqrt(k / link), rel=1e-6)
    assert z == pytest.approx(ds / (2 * math.sqrt(k * link)), rel=1e-4)
    # The paper-B q1 joint (K 49, B 0.15, I 0.43, PD 800 / 40): the undamped link mode is barely
    # damped, zeta about 0.013, with a period of 0.6 s (what paper-B-free shows after T_f).
    w0, z0 = link_mode(k, b, link, 800.0, 40.0, 0.0)
    assert 0.005 < z0 < 0.03 and 2 * math.pi / w0 == pytest.approx(0.6, abs=0.01)
    d = damping_for_ratio(0.3, k, b, link, 800.0, 40.0)
    assert link_mode(k, b, link, 800.0, 40.0, d)[1] == pytest.approx(0.3, abs=1e-9)


def test_damped_stability_bound_matches_the_simulation():
    """Symplectic Euler on mu d'' = -K d - D_s d' is stable iff (omega dt)^2 + 2 c dt < 4 (c = D_s / mu):
    a run 3 % below the bound stays bounded, 3 % above it grows until the loop stops it."""
    k, b, ds = 50.0, 0.02, 1.0
    mu = b * LINK / (b + LINK)
    omega, rate = math.sqrt(k / mu), ds / mu
    assert rate == pytest.approx(damping_rate(b, LINK, 0.0, ds))  # no PD: the damper's relative rate
    dt_max = largest_stable_dt(omega, rate)
    assert (omega * dt_max) ** 2 + 2 * rate * dt_max == pytest.approx(4.0)
    stable = two_inertia(0.97 * dt_max, k, b, ds, d0=1e-3, duration=400 * dt_max)
    assert np.abs(stable["deflection"][-50:]).max() < 1e-3  # bounded (and decaying)
    with pytest.raises(SimulationError, match="unstable"):  # grows until the loop stops it
        two_inertia(1.03 * dt_max, k, b, ds, d0=1e-3, duration=400 * dt_max)


def test_spring_torque_is_k_d_plus_damping_and_exactly_k_d_without():
    """The joint torque written to the link is K d (joint.damping = 0: the paper's spring, bit for bit)
    or K d + D_s (theta_dot - qd) (ideal sensors, so the controller's qd is the recorded one)."""
    base = dataclasses.replace(vphri_mj.preset("paper-B-free"), duration=0.5,
                               sensors=vphri_mj.SensorConfig(resolution=0.0))
    ds = np.array([2.86, 6.05, 2.61, 0.296, 0.115, 0.0611])
    for damping in (np.zeros(6), ds):
        cfg = dataclasses.replace(base, joint=dataclasses.replace(base.joint, damping=tuple(damping)))
        r = vphri_mj.simulate(cfg)
        free = r["saturated"] == 0
        expect = r["K"] * r["deflection"] + damping * (r["theta_dot"] - r["qd"])
        if not damping.any():
            assert np.array_equal(r["joint_torque"][free], (r["K"] * r["deflection"])[free])
        np.testing.assert_allclose(r["joint_torque"][free], expect[free], rtol=0, atol=1e-12)
        assert np.abs(damping * (r["theta_dot"] - r["qd"])).max() > 0 or not damping.any()


def test_damping_settles_the_free_motion_and_costs_the_collision_its_yield():
    """paper-B-free for 4 s: undamped, the flange still swings by more than 1 mm 2 s after T_f and never
    settles into the 0.1 mm band; with the damped preset's spring it settles within 1 s of T_f.
    (paper-B-damped in the collision: see docs/paper-notes.md; tests elsewhere hold paper-B's.)"""
    free = dataclasses.replace(vphri_mj.preset("paper-B-free"), duration=4.0)
    damped = vphri_mj.preset("paper-B-damped")
    undamped_s = vphri_mj.simulate(free).summary()
    damped_s = vphri_mj.simulate(dataclasses.replace(free, joint=damped.joint)).summary()
    assert undamped_s["settling_time_s"] is None and undamped_s["residual_flange_error_mm"] > 1.0
    assert damped_s["settling_time_s"] is not None and damped_s["settling_time_s"] < 1.0
    assert damped_s["residual_flange_error_mm"] < damped_s["settling_band_mm"]
    # The residual per joint: the undamped q1 swings by about 4 mrad (the 0.6 s mode at 2-4 s).
    assert 2e-3 < undamped_s["residual_tracking_error_rad"][0] < 6e-3
    # paper-B-damped is paper-B with only the spring's damping changed.
    assert dataclasses.replace(damped, name="paper-B", description=vphri_mj.preset("paper-B").description,
                               joint=vphri_mj.preset("paper-B").joint) == vphri_mj.preset("paper-B")


def test_settling_time_of_an_exponential():
    """e(t) = A exp(-(t - T_f) / tau) enters a band b for good at T_f + tau ln(A / b)."""
    dt, t_f, a, tau, band = 1e-3, 2.0, 1.0, 0.2, 0.1
    t = np.arange(0.0, 5.0, dt)
    e = np.where(t < t_f, 2.0, a * np.exp(-(t - t_f) / tau))
    # Sampled every dt: the first sample inside the band is at most dt late.
    assert settling_time(t, e, band, t_f) == pytest.approx(tau * math.log(a / band), abs=dt)
    assert settling_time(t, np.where(t > 4.9, 1.0, 0.0), band, t_f) is None  # leaves the band at the end
    assert settling_time(t, np.zeros_like(t), band, t_f) == 0.0
    assert settling_time(t[t < t_f], e[t < t_f], band, t_f) is None  # the run ends before T_f


def test_damping_is_validated():
    with pytest.raises(ConfigError, match="joint.damping"):
        JointConfig(damping=(-1.0, 0, 0, 0, 0, 0))
    # The length is the robot's joint count, checked where the robot is known (ScenarioConfig).
    with pytest.raises(ConfigError, match="joint.damping: the ur3 has 6 joints; expected 6 numbers, got 2"):
        resolve(ScenarioConfig(trajectory=TrajectoryConfig(q0=(0.0,) * 6, qf=(0.0,) * 6),
                               joint=JointConfig(damping=(1.0, 2.0))))
    # The paper's undamped spring by default, one zero per joint of the robot.
    default = resolve(ScenarioConfig(trajectory=TrajectoryConfig(q0=(0.0,) * 6, qf=(0.0,) * 6))).config
    assert default.joint.damping == (0.0,) * 6

"""Beyond the paper: the momentum observer, the reactions, case B-physical, the gravity-aware trigger."""

import dataclasses

import numpy as np
import pytest

import vphri_mj


@pytest.fixture(scope="module")
def runs(preset_run):
    names = ("paper-A", "paper-B", "paper-A-momentum", "paper-A-free", "paper-B-physical", "paper-A-stop",
             "paper-A-torque-reflex", "paper-A-admittance", "paper-A-release", "paper-B-fig3",
             "paper-B-fig3-gravity-aware")
    return {n: preset_run(n) for n in names}


@pytest.mark.parametrize("name", ["paper-A", "paper-A-momentum"])
def test_estimators_converge_to_the_static_contact_torque(runs, name):
    """Held against the wall, the robot is static: both estimates must equal J^T F (Eq. 12)."""
    r = runs[name]
    last = r.t > r.t[-1] - 0.1
    est, jtf = r["tau_ext_est"][last, 0].mean(), r["jtf"][last, 0].mean()
    assert abs(jtf) > 2.0
    assert est == pytest.approx(jtf, rel=0.05)


def test_observer_is_a_first_order_filter_of_the_external_torque():
    """r' = K_O (tau_ext - r): after the contact settles, r lags J^T F by about 1/K_O."""
    r = vphri_mj.simulate(vphri_mj.preset("paper-A-momentum"))
    k_o = r.config.detection.observer_gain
    assert k_o * r.config.timestep < 1  # forward Euler is stable
    settled = (r.t > 1.5)
    np.testing.assert_allclose(r["momentum_r"][settled, 0], r["jtf"][settled, 0], atol=0.05 * np.abs(
        r["jtf"][settled, 0]).max())


def test_observer_free_motion_and_detection(runs):
    free = vphri_mj.simulate(dataclasses.replace(vphri_mj.preset("paper-A-free"), detection=dataclasses.replace(
        vphri_mj.preset("paper-A-free").detection, estimator="momentum")))
    s = free.summary()
    assert s["detection_time_s"] is None and s["free_motion_margin"] > 0.1  # sensor noise, no false alarm
    m = runs["paper-A-momentum"].summary()
    assert 0 <= m["detection_delay_s"] <= runs["paper-A"].summary()["detection_delay_s"]


def test_b_physical_keeps_the_motor_inertia_on_the_link(runs):
    a, b, bp = (runs[n].summary() for n in ("paper-A", "paper-B", "paper-B-physical"))
    # (the first-contact configurations differ by a hair, hence 1e-3)
    assert bp["impact_effective_mass_kg"] == pytest.approx(a["impact_effective_mass_kg"], rel=1e-3)
    assert b["impact_effective_mass_kg"] < 0.8 * a["impact_effective_mass_kg"]
    # The impact reduction that came from the inertia is gone; the yield (final force) survives.
    assert bp["impact_peak_force_N"] > 0.9 * a["impact_peak_force_N"] > b["impact_peak_force_N"]
    assert bp["final_contact_force_N"] < 1.0 < a["final_contact_force_N"]


def test_reactions(runs):
    a = runs["paper-A"].summary()
    stop = runs["paper-A-stop"]
    s = stop.summary()
    after = stop.t > s["detection_time_s"] + stop.config.timestep
    assert np.all(stop["qd_d"][after] == 0) and np.all(stop["q_d"][after] == stop["q_d"][after][0])
    # Both reflexes yield to the push: the arm ends further back than the freeze leaves it, with less
    # than half its final force. The torque reflex follows the push away (tens of cm); the admittance
    # (K_R = 0.01 rad/(Nm s), the preset's) moves its reference back only while the estimate says the
    # wall pushes, so it stops where the force has gone (a few mm, the tissue's compression).
    for name in ("paper-A-torque-reflex", "paper-A-admittance"):
        r = runs[name].summary()
        assert r["retreat_m"] > a["retreat_m"] and r["final_contact_force_N"] < 0.5 * a["final_contact_force_N"]
    assert runs["paper-A-torque-reflex"].summary()["retreat_m"] > 0.02
    release = runs["paper-A-release"]
    t_i, t_det = release["t_interp"], release.summary()["detection_time_s"]
    # Frozen at the detection, released after 0.2 s quiet, and the interpolation time moved on again
    # (here until the arm met the wall anew and froze once more).
    assert np.any(np.diff(t_i) == 0) and t_i[-1] > t_det + release.config.timestep


def test_gravity_aware_trigger_keeps_kmax_under_load(runs):
    plain, aware = runs["paper-B-fig3"], runs["paper-B-fig3-gravity-aware"]
    before = plain.t < 1.0
    assert plain["K"][before, 1].min() < 0.95 * 100.0  # q2 softens under its own weight (0.0873 rad passed)
    assert np.all(aware["K"][before, 1] == 100.0)

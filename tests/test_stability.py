"""The diagnosis of a failed run (vphri_mj.run.stability.diagnose), and the run that once failed.

A run of the built-in risk map (base ur3-pick-place-B, case B, speed scale 0.5) with a clamped hand
below the flange's path at the pick: the arm touches the hand's corner at 0.491 s. Until Eq. 13's force
took the contact normal (sim/contact.contact_normal) it acted along the nearest face of the deepest point, 90
degrees off the true normal and tangent to the wrist 3 capsule, which spun wrist 3 past the loop's 100 rad/s
at 0.52 s; the diagnosis rightly found every explicit mode stable at 1 ms. Now the run is valid, and no run of
the risk map diverges, so the diagnosis is tested on that run's own recording with a runaway written into it
after the contact (what the loop would have recorded): the text depends only on the recording and the model.
"""

from __future__ import annotations

import numpy as np
import pytest

import vphri_mj
from vphri_mj.robots.registry import robot
from vphri_mj.run import stability
from vphri_mj.run.simulate import Scenario
from vphri_mj.scenario.toml import load_scenario
from vphri_mj.sim.recording import Recording

#: The risk map's run (results.csv of `vphri sweep risk-map`): it diverged at 0.52 s until the normal was fixed.
ONCE_DIVERGED = {"wall.pos": [0.084787, -0.392609, 0.174007], "wall.euler": [0.0, 0.0, 3.070787],
                 "wall.body_region": "hand", "wall.mount": "clamped", "task.speed_scale": 0.5, "duration": 0.6}
WRIST_3 = 5


@pytest.fixture(scope="module")
def run():
    cfg = load_scenario("ur3-pick-place-B", ONCE_DIVERGED)
    sc = Scenario(cfg)
    result, _ = sc.run()
    return cfg, sc, result


def test_the_run_that_diverged_runs_to_its_end(run):
    cfg, _, result = run
    rec = result.recording
    assert rec.length == cfg.n_steps
    assert np.any(rec["contact_force_norm"] > 0)
    # Wrist 3 stays near its rated 360 deg/s (it went to 100 rad/s before): nothing spins it about its own axis.
    assert np.max(np.abs(rec["qd"][:, WRIST_3])) < 1.2 * robot("ur3").speed_limit[WRIST_3]
    worst = max(stability.modes(Scenario(cfg)), key=lambda m: m["omega_dt"])
    assert worst["omega_dt"] < stability.STABLE  # every explicit mode is stable at 1 ms


def runaway(sc, result):
    """The recording with wrist 3 ramped from its speed 10 ms after the first contact to 120 rad/s 20 ms later
    (the loop's limit is 100 rad/s), and the state at the failure's step: (recording, step)."""
    rec = Recording(list(result.recording.signals.values()), result.recording.n_steps, result.recording.joint_names)
    rec.array[:] = result.recording.array
    rec.length = result.recording.length
    touched = int(np.argmax(rec["contact_force_norm"] > 0))
    k0, step = touched + 10, touched + 30
    qd = rec.data["qd"]
    qd[k0:step + 1, WRIST_3] = np.linspace(qd[k0, WRIST_3], 120.0, step + 1 - k0)
    rec.length = step + 1
    sc.plant.data.qvel[sc.plant.dof_idx[WRIST_3]] = 120.0
    return rec, step, touched


def test_the_diagnosis_names_the_joint_that_ran_away_first(run):
    cfg, sc, result = run
    rec, step, touched = runaway(sc, result)
    rated = np.radians([180, 180, 180, 360, 360, 360])
    assert np.allclose(robot("ur3").speed_limit, rated)
    over = np.abs(rec["qd"]) > rated
    first_step = [int(np.argmax(over[:, j])) if over[:, j].any() else np.inf for j in range(6)]
    first = rec.joint_names[int(np.argmin(first_step))]
    assert first == "wrist_3_joint"
    message = stability.diagnose(sc, rec, step)
    assert f"It began at {first}:" in message, message
    assert touched <= min(first_step)
    assert "after the arm first touched the hand" in message
    assert f"link speed of {first} = 120" in message


def test_no_remedy_the_run_already_satisfies(run):
    cfg, sc, result = run
    rec, step, _ = runaway(sc, result)
    message = stability.diagnose(sc, rec, step)
    assert "timestep <=" not in message and "Not a timestep problem" in message, message


def test_the_remedy_of_light_links_keeps_the_run_valid_in_b_physical(run):
    """The motor inertia kept on the links (B-physical) runs the same task to its end, far from the loop's
    100 rad/s (the remedy the diagnosis offers for a runaway of case B's armature-free links)."""
    cfg, sc, result = run
    rec, step, _ = runaway(sc, result)
    assert 'case = "B-physical"' in stability.diagnose(sc, rec, step)
    other = vphri_mj.simulate(load_scenario("ur3-pick-place-B", {**ONCE_DIVERGED, "case": "B-physical"}))
    assert other.recording.length == other.config.n_steps
    assert np.max(np.abs(other.recording["qd"])) < 0.2 * stability.MAX_SPEED


@pytest.mark.parametrize(("omega_dt", "said"), [(0.5004, "0.5004 > 0.5"), (0.504, "0.504 > 0.5"),
                                                (0.64, "0.64 > 0.5"), (0.5000000001, "0.5000000001 > 0.5")])
def test_the_coarse_integration_warning_reads_true(monkeypatch, caplog, omega_dt, said):
    """A mode just above the accuracy bound is printed with the digits that make the inequality read true
    ("0.5004 > 0.5", never "0.50 > 0.5"); the check itself compares the unrounded number."""
    mode = {"mode": "PD on the rotor of shoulder_lift_joint", "omega_dt": omega_dt, "max_stable_dt_s": 0.004,
            "omega_rad_s": 500.0, "damping_rate_1_s": 10.0}
    monkeypatch.setattr(stability, "modes", lambda scenario: [mode])
    with caplog.at_level("WARNING", logger="vphri_mj"):
        assert stability.check(None) == [mode]
    (msg,) = [r.getMessage() for r in caplog.records]
    assert f"stability number {said}, integrated coarsely" in msg
    number = float(msg.split("stability number ")[1].split(" ")[0])
    assert number > stability.ACCURATE


def test_no_coarse_integration_warning_at_the_bound(monkeypatch, caplog):
    mode = {"mode": "PD", "omega_dt": stability.ACCURATE, "max_stable_dt_s": 0.004}
    monkeypatch.setattr(stability, "modes", lambda scenario: [mode])
    with caplog.at_level("WARNING", logger="vphri_mj"):
        stability.check(None)
    assert caplog.records == []

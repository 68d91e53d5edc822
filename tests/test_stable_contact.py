"""Runs of the risk map that diverged at 1 ms now run to their end, valid, and their peaks are converged in dt.

Two case-B runs of `vphri sweep risk-map --base ur3-pick-place-B-safety` (results.csv of main before the
contact normal's fix: both "diverged", wrist 3 past the loop's 100 rad/s 24 ms and 270 ms after the contact): the
wrist 3 capsule on the corner of a clamped hand (00403, speed scale 0.5) and of a clamped lower arm (01098, 0.3).
With Eq. 13's force along the contact normal (sim/contact.contact_normal) each is a valid run with a verdict, and
halving the timestep moves its peak contact force by under 1 % (measured: 0.06 % and 0.3 %), as an integration
stable and resolved at 1 ms must (the contact's stability number omega dt = 0.37, run/stability.py).
"""

from __future__ import annotations

import pytest

import vphri_mj
from vphri_mj.scenario.toml import load_scenario

pytestmark = pytest.mark.slow

#: (run id, the risk map's keys for it).
FORMERLY_DIVERGED = {
    "00403": {"wall.pos": [0.229364, -0.326172, 0.2547], "wall.euler": [0.0, 0.0, -0.95765],
              "wall.body_region": "hand", "wall.mount": "clamped", "case": "B", "task.speed_scale": 0.5},
    "01098": {"wall.pos": [0.362543, -0.135666, 0.175125], "wall.euler": [0.0, 0.0, 1.129053],
              "wall.body_region": "lower_arm", "wall.mount": "clamped", "case": "B", "task.speed_scale": 0.3},
}


@pytest.mark.parametrize("run_id", sorted(FORMERLY_DIVERGED))
def test_a_formerly_diverging_run_is_valid_and_its_peak_converged(run_id):
    cfg = load_scenario("ur3-pick-place-B-safety", FORMERLY_DIVERGED[run_id])
    assert cfg.timestep == 0.001
    fine = load_scenario("ur3-pick-place-B-safety", {**FORMERLY_DIVERGED[run_id], "timestep": cfg.timestep / 2})
    coarse_run, fine_run = vphri_mj.simulate(cfg), vphri_mj.simulate(fine)
    peaks = []
    for result in (coarse_run, fine_run):
        assert result.recording.length == result.config.n_steps  # it ran to its end
        s = result.summary()
        assert s["valid"], s.get("invalid_reasons")
        assert s["within_limits"] in (True, False)  # a definite verdict
        peaks.append(s["peak_contact_force_N"])
    assert peaks[0] > 50.0
    assert abs(peaks[1] - peaks[0]) < 0.01 * peaks[1], peaks

"""Case B's wrist bouncing on a clamped hand that the paper's estimator never sees (docs/paper-notes.md, "Case B:
repeated impacts that Eq. 15 does not detect"), on tests/data/place.toml (the UR5e's descent at 0.25 m/s onto the
hand beside the place point, then back up; examples/pick-place.toml's line 19 does the same at 0.1 m/s).

In case B Eq. 15's measured torque is the spring torque F = K(d) d (Eq. 10), so |tau_hat - F| <= |tau_hat| +
the spring's capacity: on the joints whose Kmax is the rule's K_yield (capacity + feedforward below 0.9 x the
detection torque, docs/paper-notes.md "The Kmax rule") the estimate cannot reach the threshold whatever the
contact torque, and on the others it needs the link displaced from the rotor's hold by 0.2 tau_max / Kmax
(0.06-0.21 rad), which a 75 N/mm hand compressed by 2 mm does not do: the impact's torque goes into the links'
inertia, not into the springs. The momentum observer, which sees the torque on the link, detects the same
contact within its first episode; the freeze that follows stops the rotor but not the undamped springs' ringing,
and the wrist goes on hitting the hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vphri_mj.run.simulate import simulate
from vphri_mj.scenario.resolve import load_resolved

PLACE = Path(__file__).resolve().parent / "data" / "place.toml"


def run(**overrides):
    return simulate(load_resolved(PLACE, {"case": "B", **overrides}))


@pytest.fixture(scope="module")
def paper():
    return run()


@pytest.fixture(scope="module")
def observer():
    return run(**{"detection.estimator": "momentum"})


def hand(result):
    (part,) = [p for p in result.summary_record.body_parts if p.name == "hand"]
    return part


def test_repeated_impacts_and_no_detection(paper):
    """The wrist hits the hand again and again (every episode a transient over 100 N), and nothing freezes."""
    eps = hand(paper).episodes
    assert len(eps) >= 3
    assert all(e.kind == "transient" and e.peak_force_N > 100.0 for e in eps)
    assert paper.summary_record.detection_time_s is None
    assert not np.any(paper["detected"])
    # the interpolation time runs on through every episode: the program ends at its planned time
    assert paper["t_interp"][-1] == pytest.approx(paper.config.task.durations[0], abs=2e-3)


def test_contact_torque_passes_the_threshold_the_estimate_does_not(paper):
    """The contact's own torque on the joints, J^T F, passes the detection torque (0.2 tau_max), on a joint whose
    estimate the spring's capacity keeps below 0.9 of it: what the springs carry, not the contact, is seen."""
    es_thr = paper.config.detection.threshold
    tau_max = paper.torque_limit
    jtf = np.abs(paper["jtf"])
    est = np.abs(paper["tau_ext_est"])
    g = paper["g"]
    assert g.max() < es_thr
    # |tau_hat - F| <= max |tau_hat| + capacity, F = K(d) d never more than the spring's capacity
    bound = np.abs(paper["tau_hat"]).max(axis=0) + paper.spring_capacity
    assert np.all(est.max(axis=0) <= bound + 1e-9)
    # q1's Kmax is the rule's K_yield (142 Nm/rad on this program: capacity 26.6 Nm + feedforward 0.4 Nm, 0.9 of
    # the 30 Nm detection torque): its estimate cannot reach the threshold, whatever the contact does
    assert bound[0] < es_thr * tau_max[0]
    # while the contact torque on q1 passes twice the detection torque (the 150 N impacts, 0.45 m from its axis)
    assert jtf[:, 0].max() > 2.0 * es_thr * tau_max[0]


def test_the_springs_are_not_displaced_enough(paper):
    """Eq. 15 in B is the spring's torque change: detection on joint i needs the link displaced from where the
    rotor holds it by 0.2 tau_max_i / Kmax_i (F's slope is at most Kmax); the bounces displace it by less."""
    need = paper.config.detection.threshold * paper.torque_limit / np.asarray(paper.config.joint.kmax, float)
    link = paper["q"] - paper["q_d"]
    rotor = paper["theta"] - paper["theta_d"]
    moved = np.abs(link - rotor).max(axis=0)
    assert np.all(moved < need)
    # and where F is linear (K = Kmax throughout the run) the estimate is that displacement times K, the
    # one-step delay of the controller's load deflection aside
    k = paper["K"]
    linear = np.all(k == k[0], axis=0)
    assert linear[0]
    est = paper["tau_ext_est"][:, linear]
    assert np.abs(est - k[:, linear] * (link - rotor)[:, linear]).max() < 0.05 * np.abs(est).max()


def test_observer_detects_the_same_contact_and_the_freeze_does_not_end_the_bouncing(paper, observer):
    """The momentum observer sees the contact torque on the link: it detects within the first episode. The freeze
    holds the rotor; the undamped springs ring on, and the wrist hits the hand again after it."""
    first = hand(paper).episodes[0]
    t_det = observer.summary_record.detection_time_s
    assert first.start_s <= t_det <= first.end_s
    later = [e for e in hand(observer).episodes if e.start_s > t_det]
    assert len(later) >= 3
    assert max(e.peak_force_N for e in later) > 50.0

"""A free body part is free within its reach: beyond validity.part_travel_m from where it
stood an end stop holds it (sim/reach.py: the region's Annex A spring k, critically damped on
m_H), so a dragged part becomes a clamped one, and its contact is judged as one (a quasi-static episode).

The push: paper-A-hand-chest without its chest. The paper's estimator misses the light hand's first impact and
the arm pushes the free hand along, 0.22 m with the default reach of 0.25 m; with a reach of 0.10 m the stop
catches it there and the arm keeps pressing it against the stop to the run's end.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import vphri_mj
from vphri_mj.human import iso
from vphri_mj.scenario.thresholds import ValidityConfig

REACH = 0.10


@pytest.fixture(scope="module")
def pushed():
    cfg = vphri_mj.preset("paper-A-hand-chest")
    cfg = dataclasses.replace(cfg, bodies=(), validity=ValidityConfig(part_travel_m=REACH))
    r = vphri_mj.simulate(cfg)
    return cfg, r, r.summary()


def test_a_free_hand_pushed_steadily_stops_at_its_reach(pushed):
    """At rest at the stop, Newton on the hand along its displacement d (n = d / |d|): the arm's push P = k_s s +
    k_hold |d|, s = |d| - reach the stop's compression, so s = (P - k_hold |d|) / k_s with k_s = 75 N/mm (the
    hand's Annex A spring) and k_hold = m_H (2 pi 1 Hz)^2 = 23.7 N/m. Over the run's last 0.5 s (the hand still:
    its speed under 1 mm/s) that holds to 1 % of s; the hand never went further than its reach by more than the
    largest push over k_s. The same run without the stop (the default reach, 0.25 m) carries the hand 0.19 m,
    nearly twice the stop's reach."""
    cfg, r, s = pushed
    x = r["wall_position"] - r["wall_position"][0]
    dist = np.linalg.norm(x, axis=1)
    n = x / np.maximum(dist, 1e-300)[:, None]
    push = -np.einsum("ij,ij->i", r["wall_force"], n)  # wall_force is the hand's force on the arm
    k_s, _ = cfg.wall.reach_stop
    k_hold, _ = cfg.wall.hold_gains
    assert k_s == iso.region("hand").stiffness_N_per_m == 75e3
    last = r.t > cfg.duration - 0.5
    speed = np.linalg.norm(np.gradient(x, cfg.timestep, axis=0), axis=1)
    assert speed[last].max() < 1e-3
    compression = dist[last] - REACH
    assert push[last].min() > 10.0  # the arm still presses (17 N)
    assert compression == pytest.approx((push[last] - k_hold * dist[last]) / k_s, rel=0.01)
    assert dist.max() - REACH <= push.max() / k_s
    p = s["body_parts"][0]
    assert p["reach_m"] == REACH and p["reach_stop_stiffness_N_per_m"] == k_s
    assert p["held_at_reach_s"] == pytest.approx(r.t[np.flatnonzero(dist > REACH)[0]], abs=1e-12)
    assert p["held_at_reach_until_s"] == pytest.approx(r.t[-1], abs=1e-12)
    assert p["max_reach_compression_m"] == pytest.approx(dist.max() - REACH, rel=1e-12)
    free = vphri_mj.simulate(dataclasses.replace(cfg, validity=ValidityConfig())).summary()["body_parts"][0]
    assert free["max_displacement_m"] > 1.5 * REACH and free["held_at_reach_s"] is None  # measured: 0.189 m


def test_the_contact_after_the_stop_is_judged_quasi_static(pushed):
    """The hand held at its stop is clamped: its contact lasts past 0.5 s, so the episode that holds the stop is
    quasi-static, its force from 0.5 s after its start on against the hand's quasi-static limit (140 N); the run
    is valid (the stop held it: no "part travel")."""
    cfg, r, s = pushed
    p = s["body_parts"][0]
    held = [e for e in p["episodes"] if e["start_s"] <= p["held_at_reach_s"] < e["end_s"]]
    assert len(held) == 1
    e = held[0]
    assert e["kind"] == "quasi-static" and e["limit_N"] == iso.region("hand").quasi_static_N
    force = r["wall_force_norm"]
    after = (r.t >= e["start_s"] + 0.5 - 1e-9) & (r.t < e["end_s"] - 1e-9)
    assert e["peak_force_N"] == pytest.approx(force[after].max(), rel=1e-12)
    assert s["valid"] and not any(m.startswith("part travel") for m in s["invalid_reasons"])


def test_the_stop_is_stable_where_an_explicit_one_would_not_be():
    """A 0.05 kg hand (human_mass) with a reach of 0.05 m: its stop's critical damper, c = 2 sqrt(k m_H) = 122 N s/m,
    is a damping rate c / m_H = 2449 1/s, c dt = 2.45 at 1 ms: integrated explicitly (symplectic Euler, stable
    only while omega^2 dt^2 + 2 c dt < 4, run/stability.py) it would blow up at its first touch of the stop. By
    backward Euler (sim/contact.py) the hand is held: the run ends normally, the hand within its reach plus the
    largest push over k, at rest at the end."""
    cfg = vphri_mj.preset("paper-A-hand-chest")
    cfg = dataclasses.replace(cfg, bodies=(), wall=dataclasses.replace(cfg.wall, human_mass=0.05),
                              validity=ValidityConfig(part_travel_m=0.05))
    k, c = cfg.wall.reach_stop
    assert c / 0.05 * cfg.timestep > 2.0
    r = vphri_mj.simulate(cfg)
    x = r["wall_position"] - r["wall_position"][0]
    dist = np.linalg.norm(x, axis=1)
    assert r.summary()["body_parts"][0]["held_at_reach_s"] is not None
    assert dist.max() - 0.05 <= r["wall_force_norm"].max() / k
    speed = np.linalg.norm(np.gradient(x, cfg.timestep, axis=0), axis=1)
    assert speed[r.t > cfg.duration - 0.5].max() < 1e-3

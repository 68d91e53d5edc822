"""The depth the tissue model is judged at: the body part's own spring, a cover's compression left out, and past the
model's reach with a spring at least the region's an OVER (k x > 2 F_T), not "no verdict"."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import vphri_mj
from vphri_mj.analysis import validity
from vphri_mj.human import iso
from vphri_mj.scenario.toml import load_scenario, scenario_from_dict
from vphri_mj.scenario.write import scenario_to_toml


def test_a_foam_cover_s_compression_is_not_depth_into_a_clamped_hand():
    """A UR10e (case A, ur10e-B's motion) under a 30 mm Shore A 10 foam cover on its wrists strikes a clamped hand.
    The covered surface goes 18.7 mm into the hand's box, past 2 F_T / k = 7.5 mm, but most of it is the foam's:
    the tissue's own spring is compressed 3.7 mm. The run keeps its verdict (the force decides it), and at the
    deepest tissue step the hand's spring carries the force, k_h x, to the damper's share (80 N s/m at the turning
    point of the depth, under 1 % of the 280 N)."""
    doc = tomllib.loads(scenario_to_toml(vphri_mj.preset("ur10e-B")))
    doc["wall"].update(body_region="hand", mount="clamped")
    doc["case"] = "A"
    doc["cover"] = [{"links": ["wrist_1_link", "wrist_2_link", "wrist_3_link"], "thickness_mm": 30.0, "shore_a": 10}]
    res = vphri_mj.simulate(scenario_from_dict(doc))
    s = res.summary()
    (part,) = s["body_parts"]
    hand = iso.region("hand")
    limit = 2 * hand.transient_N / hand.stiffness_N_per_m
    assert part["max_penetration_m"] > limit > part["max_tissue_depth_m"] > 0
    assert s["valid"], s["invalid_reasons"]
    depth, force, pen = res["wall_tissue_depth"], res["wall_force_norm"], res["wall_penetration"]
    k = int(np.argmax(depth))
    assert force[k] == pytest.approx(hand.stiffness_N_per_m * depth[k], rel=0.01)
    assert np.all(depth <= pen + 1e-15)  # the cover only takes some of the depth


@pytest.mark.slow
def test_past_the_tissue_model_with_the_region_s_spring_is_over_not_no_verdict():
    """Risk-map run 00839 (ur3-pick-place-B-safety, B-physical, a clamped hand at the transfer, speed scale 0.5):
    8.2 mm into the hand, past 2 F_T / k = 7.5 mm; with the region's own spring that is k x > 2 F_T = 560 N. Once "no
    verdict: penetration", now a valid run, over its limits, the part beyond the tissue model. (The run this test
    first took, 00850 without the safety system, a free lower arm at the same place, went 18.2 mm deep while Eq. 13's
    force acted along the box face nearest to the deepest point; along the contact normal it stays within 16 mm.)"""
    cfg = load_scenario("ur3-pick-place-B-safety", {"case": "B-physical", "task.speed_scale": 0.5,
                                                    "wall.pos": [0.298713, -0.111235, 0.3547],
                                                    "wall.euler": [0.0, 0.0, -0.356928], "wall.body_region": "hand",
                                                    "wall.mount": "clamped"})
    s = vphri_mj.simulate(cfg).summary()
    (part,) = s["body_parts"]
    assert validity.beyond_tissue_model(cfg, part)
    assert part["max_tissue_depth_m"] > validity.depth_limit_m(cfg, part) == pytest.approx(2 * 280.0 / 75e3)
    assert s["valid"] and s["within_limits"] is False
    assert part["peak_contact_force_N"] > 2 * 280.0
    assert part["beyond_tissue_model"] is True
    assert s["verdict"].startswith("OVER the limits, beyond the tissue model: wall: ")

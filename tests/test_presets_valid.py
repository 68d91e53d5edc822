"""Every shipped preset is a valid run (issue 20): one a real arm and a real body could produce.

vphri_mj/validity.py decides it (summary.json's ``valid`` and ``invalid_reasons``: no joint over
its rated speed, the joint torque not held at the motor's limit for most of the contact, no
penetration past 2 F_T / k, no transient body part carried past 0.25 m, no divergence). A preset
that fails here is a demonstration of an arm or a body that cannot exist: change its placement,
speed or drive limits (docs/paper-notes.md, "Valid runs only: drive limits and the presets";
scripts/measure_validity.py prints every preset's numbers), never the rule.

Slow: the 38 presets take about 35 s together (the pick-and-place ones several seconds each), run
one after another.
"""

from __future__ import annotations

import pytest

import vphri_mj

#: Presets still invalid, and why (docs/paper-notes.md, "Valid runs only: drive limits and the presets",
#: "Not changed, still invalid"): strict, so that the day one becomes valid this test says so and the
#: entry must go.
KNOWN_INVALID = {
    "paper-A-hand-chest": "penetration and part travel: the pushed hand pinched against the chest at 1765 N",
    "paper-B-hand-chest": "joint speed and penetration: the pushed hand pinched against the chest at 1308 N",
    "paper-A-admittance": "torque saturation: the admittance reflex's retreat holds the base at its limit",
}
NAMES = [pytest.param(n, marks=pytest.mark.xfail(reason=KNOWN_INVALID[n], strict=True)) if n in KNOWN_INVALID
         else n for n in sorted(vphri_mj.preset_names())]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_preset_is_a_valid_run(name):
    summary = vphri_mj.simulate(vphri_mj.preset(name)).summary()
    if "valid" not in summary:
        pytest.skip("the summary has no 'valid' key: vphri_mj/validity.py (the lead's) is not merged into this tree")
    assert summary["valid"] is True, f"{name}: {summary['invalid_reasons']}"
    assert summary["invalid_reasons"] == []

"""scripts/design_pick_place.py still runs and still writes the shipped pick-and-place presets.

The script once called robots.motion's path and segments on unresolved scenarios (a task without joints until
scenario.resolve solves its IK: a TypeError) and nothing noticed, since no test ran it. Here its core runs on
every robot: the task's waypoints, the Kmax of the paper's rule along the task, the first touch of the hand
along the desired motion, and the preset text it writes from them, against the shipped files. The hand's
placement (place_hand: full runs of both cases per tried height) is checked on the UR3 in the slow tier.
"""

from __future__ import annotations

import pytest
from scripts_module import load_script

import vphri_mj

#: The paper's Kmax rule rounds to 0.5 Nm/rad (robots.derive.paper_kmax), so a change of the joint waypoints the
#: size of rounding can move a value by one step: the Panda's joint 3 is 198.5 from the script and 198.0 in its
#: shipped presets, written before the IK was made continuous (docs/design-notes.md, "Across machines"); the
#: presets keep their reviewed value (tests/test_golden.py), the script may differ by that one step.
KMAX_STEP = 0.5


def _kmax(line: str) -> list[float]:
    return [float(v) for v in line.split("=", 1)[1].strip(" []").split(",")]


@pytest.mark.parametrize("name", ["ur3", "ur3e", "ur5e", "ur10e", "panda"])
def test_the_script_writes_the_shipped_presets(name):
    d = load_script("design_pick_place")
    k = d.kmax(d.scenario(name, "B"))
    # the script's waypoints and segments do not depend on the case: computed once (the segments resolve the task)
    waypoints, seg = d.waypoints(name), d.segments(d.scenario(name))
    for case in ("A", "B"):
        cfg = vphri_mj.preset(f"{name}-pick-place-{case}")
        assert cfg.task.waypoints == waypoints and cfg.task.home == d.home(name)
        touch = d.first_touch(d.scenario(name, wall=cfg.wall))
        # the first touch is during the descent onto the place spot (segment PLACE), as the design rule asks
        assert seg.starts[d.PLACE] <= touch[0] <= seg.starts[d.PLACE] + seg.durations[d.PLACE]
        top = round(cfg.wall.pos[2] + d.HAND[1] - waypoints[d.PLACE][2], 4)
        assert top in d.HAND_TOPS
        written = d.preset_toml(name, case, cfg.wall, (*touch, top), k).splitlines()
        shipped = (d.PRESETS / f"{name}-pick-place-{case}.toml").read_text().splitlines()
        assert len(written) == len(shipped)
        for w, s in zip(written, shipped, strict=True):
            if s.startswith("kmax = "):
                assert w.startswith("kmax = ") and _kmax(w) == pytest.approx(_kmax(s), abs=KMAX_STEP)
            else:
                assert w == s


@pytest.mark.slow
def test_the_hand_is_placed_where_the_ur3_presets_have_it():
    """place_hand's rule on the UR3: the highest of HAND_TOPS touched on the descent at which both cases are
    valid runs (without the safety system) is the shipped hand's, 0 mm below the flange's place height."""
    d = load_script("design_pick_place")
    wall, touch = d.place_hand("ur3", d.kmax(d.scenario("ur3", "B")))
    shipped = vphri_mj.preset("ur3-pick-place-B").wall
    assert wall.pos == shipped.pos and wall.euler == shipped.euler and wall.size == shipped.size
    assert touch[3] == 0.0 and touch[2] == "wrist_3_link"

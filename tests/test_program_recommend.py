"""An assessed program's segments as its moves, and recommended.script from per-move scales
(robots.program.recommend): the mapping names lines and units, the rewrite changes only the scaled moves' v and a
(rounded down), every other line byte-identical, and the result plans with the new speeds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vphri_mj.core.errors import ConfigError
from vphri_mj.robots import moves as M
from vphri_mj.robots import urscript as U
from vphri_mj.robots.program.recommend import recommended_script, round_down, segment_move
from vphri_mj.robots.registry import robot

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "pick-place.script"
HOME = np.array([0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0])


@pytest.fixture(scope="module")
def planned():
    text = EXAMPLE.read_text()
    return text, M.plan(robot("ur5e"), U.parse(text).statements, HOME)


def test_segments_are_the_moves_by_line(planned):
    text, traj = planned
    w = segment_move(traj, 5)
    assert (w.line, w.kind, w.v, w.a, w.unit) == (19, "movel", 0.1, 1.2, "m/s")
    assert w.name == "line 19, movel to place" and text.splitlines()[18].strip().startswith("movel(place")
    first = segment_move(traj, 1)
    assert (first.line, first.kind, first.v, first.unit) == (13, "movej", 1.05, "rad/s")
    with pytest.raises(ConfigError, match="8 moves"):
        segment_move(traj, 8)


def test_round_down_never_above():
    assert round_down(0.25 * 0.733) == 0.183 and round_down(1.05 * 0.5) == 0.525 and round_down(0.1 * 3) == 0.3
    for x in np.random.default_rng(0).uniform(1e-3, 10, 200):
        assert round_down(x) <= x and round_down(x) > x * (1 - 1e-2)


def test_recommended_script_round_trip(planned):
    """program -> plan -> recommended.script: the scaled moves' v and a replaced (a comment with the old values and
    why), every other line byte-identical; planned again, those moves run at the new speeds."""
    text, traj = planned
    out = recommended_script(text, traj, {1: (0.5, "hand clamped, case B"), 4: (0.733, "forearm, case A"),
                                          5: (1.0, "safe as written")})
    old, new = text.splitlines(keepends=True), out.splitlines(keepends=True)
    assert len(old) == len(new)
    changed = [i + 1 for i, (a, b) in enumerate(zip(old, new, strict=True)) if a != b]
    assert changed == [13, 18]
    assert "movej(pick_above, a=0.7, v=0.525)" in new[12] and "# vphri: v was 1.05, a was 1.4: x0.5" in new[12]
    assert "movel(place_above, a=0.879, v=0.183, r=0.05)" in new[17] and "forearm, case A" in new[17]
    again = M.plan(robot("ur5e"), U.parse(out).statements, HOME)
    w = segment_move(again, 4)
    assert (w.v, w.a) == (0.183, 0.879)
    assert again.t_final > traj.t_final


def test_recommended_script_refuses_bad_scales_and_timed_moves(planned):
    text, traj = planned
    with pytest.raises(ConfigError, match=r"line 14, movel to pick: a scale in \(0, 1\]"):
        recommended_script(text, traj, {2: (1.5, "x")})
    timed = "movej([0, -1.5708, 1.5708, -1.5708, -1.5708, 0.5], t=2)\n"
    traj2 = M.plan(robot("ur5e"), U.parse(timed).statements, HOME)
    with pytest.raises(ConfigError, match="t = 2 s sets its duration"):
        recommended_script(timed, traj2, {0: (0.5, "x")})

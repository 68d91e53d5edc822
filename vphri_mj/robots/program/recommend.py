"""A program's assessed segments as its moves, and the recommended program (robots.moves, robots.urscript).

An assessment of a program task (``[task] program``) judges each move, with its blend, as one segment: segment i
is the planned trajectory's window i (``Trajectory.windows``: the moves in program order, a move the controller
skips for overlapping blends left out). ``segment_move`` names it as the report does ("line 12, movel to
place_above") with the program's v and a in their own units. ``recommended_script`` writes the program with each
move's v and a multiplied by its highest safe scale, rounded down to SIGNIFICANT digits (never above the safe
value), through urscript.rewrite: each changed line ends with a comment giving the old values and why, every other
line byte for byte as it was.
"""

from __future__ import annotations

import math

from ...core.errors import ConfigError
from .plan import Trajectory, Window
from .rewrite import rewrite

#: Significant digits of a recommended v and a: 3 (0.183 m/s, 1.04 rad/s), rounded down.
SIGNIFICANT = 3


def segment_move(traj: Trajectory, index: int) -> Window:
    """The move that assessed segment `index` is: its window (line, kind, name, the program's a and v, v's unit
    "m/s" or "rad/s", its start and end [s])."""
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(traj.windows):
        raise ConfigError(f"segment {index!r}: the program has {len(traj.windows)} moves (segments 0 to "
                          f"{len(traj.windows) - 1})")
    return traj.windows[index]


def round_down(x: float, digits: int = SIGNIFICANT) -> float:
    """x rounded down to `digits` significant digits (x > 0)."""
    if not (math.isfinite(x) and x > 0):
        raise ConfigError(f"a recommended speed or acceleration must be a finite number > 0, got {x!r}")
    step = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    down = math.floor(x / step * (1 + 1e-12)) * step  # 1e-12: 0.1 x 3 stays 0.3, not 0.299
    return float(f"{min(down, x):.{digits}g}")


def recommended_script(text: str, traj: Trajectory, scales: dict) -> str:
    """The program `text` (the one `traj` was planned from) with the v and a of each move i of `scales`
    ({segment index: (scale in (0, 1], why)}) multiplied by its scale (a scale of 1 leaves the line as it is).
    A move timed by t (t has priority over a and v, URScript manual 15.25) is refused: its recommendation is a
    longer t, not a v."""
    changes = {}
    for index, (scale, why) in sorted(scales.items()):
        w = segment_move(traj, index)
        if not (isinstance(scale, float | int) and 0 < scale <= 1):
            raise ConfigError(f"{w.name}: a scale in (0, 1] is needed, got {scale!r}")
        if scale == 1:
            continue
        if w.line is None:
            raise ConfigError(f"{w.name}: the move has no line in a program text")
        if w.t > 0:
            raise ConfigError(f"{w.name}: t = {w.t:g} s sets its duration (it has priority over v and a): its "
                              f"recommendation is t = {w.t / scale:.3g} s, which the rewrite does not write")
        v, a = round_down(w.v * scale), round_down(w.a * scale)
        changes[w.line] = (v, a, f"x{scale:.3g} of the program's speed, {why}")
    return rewrite(text, changes)

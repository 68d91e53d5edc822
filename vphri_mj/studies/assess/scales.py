"""A task's segments at given speed scales, and what their desired motion gives: the scenario's own scales
(``base_scales``), the resolved scenario with each segment at a fraction of the rated joint limits
(``at_scales``; ``AtScales``, once per distinct run of an assessment), and each segment's peak TCP speed
(``tcp_peaks_mm_s``).
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from ...robots.kinematics import flange_positions, kinematics
from ...robots.motion import reference
from ...robots.registry import robot
from ...scenario.resolve import resolve
from ...scenario.toml import scenario_from_dict
from ...scenario.write import flatten, unflatten
from .parts import Part
from .program import is_program, moves
from .program import tcp_peaks_mm_s as tcp_peaks_mm_s_of
from .records import windows


def base_scales(cfg) -> tuple[float, ...]:
    """The scenario's own fraction of the joint limits per segment: speed_scale x each factor (1 unset)."""
    task = cfg.task
    if is_program(cfg):  # a program's: the factor on each move's v and a (program.py), 1 unset
        return tuple(task.segment_speed_scales or (1.0,) * len(moves(cfg).windows))
    factors = task.segment_speed_scales or (1.0,) * len(task.durations)
    return tuple(task.speed_scale * f for f in factors)


def at_scales(cfg, case: str, scales, part: Part | None = None) -> Any:
    """The resolved scenario `cfg` as case `case` with each segment at fraction scales[i] of the joint
    limits (speed_scale 1, the factors the fractions); its duration the task's end plus settling (a
    given duration is dropped: a slower task must run to its end); its [wall] the generated `part` if given."""
    flat = flatten(cfg)
    flat.pop("duration", None)
    flat.update({"case": case, "task.segment_speed_scales": tuple(float(s) for s in scales)})
    if not is_program(cfg):  # a program refuses any speed_scale but its default (program.py)
        flat["task.speed_scale"] = 1.0
    if part is not None:
        flat.update(part.overrides())
    return resolve(scenario_from_dict(unflatten(flat))).config


class AtScales:
    """``at_scales``, each distinct (case, scales, part, program) resolved once: an assessment's (its Runner's;
    thread-safe). A search reads a run's scenario again for its windows and its TCP speeds, and resolving a
    program's scenario plans the program (robots.program.task: seconds for a long one, in Python)."""

    def __init__(self):
        self.resolved: dict[tuple, Any] = {}
        self.lock = threading.Lock()

    def __call__(self, cfg, case: str, scales, part: Part | None = None) -> Any:
        key = (case, tuple(float(s) for s in scales), None if part is None else part.name,
               getattr(cfg.task, "program", None))
        with self.lock:
            found = self.resolved.get(key)
        if found is None:  # two threads asking at once may both resolve it: the same scenario, one kept
            found = at_scales(cfg, case, scales, part)
            with self.lock:
                found = self.resolved.setdefault(key, found)
        return found


def tcp_peaks_mm_s(cfg, n: int = 4000) -> list[float]:
    """The peak flange speed of each segment of the desired (unfrozen) motion [mm/s]: forward kinematics
    of robots.motion.reference on n samples over the task, differentiated (central differences: at 4000
    samples over a 10-30 s task the sixth-order polynomial's speed is resolved to better than 0.1 %). A program's:
    each move's peak TCP speed as planned (program.tcp_peaks_mm_s)."""
    if is_program(cfg):
        return tcp_peaks_mm_s_of(cfg)
    win = windows(cfg)
    r = robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit)
    kin = kinematics(r)
    t = np.linspace(0.0, win[-1][1], n)
    x = flange_positions(kin.model, kin.qpos_idx, reference(cfg, t), r.flange_site)
    speed = np.linalg.norm(np.gradient(x, t, axis=0), axis=1) * 1e3
    return [float(speed[(t >= a) & (t <= b)].max(initial=0.0)) for a, b, _ in win]

"""A program's plan is made once per set of speed factors in a process, however many times an assessment
resolves a scenario at those factors and reads its windows (robots.program.task.Outline): the samples are kept
for a few plans, the outline for every one. With only the samples' 8-entry cache, an assessment of a program
of 26 moves (78 searches, one thread each) evicted each plan before it read it again and planned each set of
factors three or four times."""

from pathlib import Path

import pytest

from vphri_mj.robots.program import task as program_task
from vphri_mj.scenario.resolve import resolve
from vphri_mj.scenario.toml import load_scenario
from vphri_mj.studies.assess.records import windows
from vphri_mj.studies.assess.scales import AtScales, at_scales, tcp_peaks_mm_s

DATA = Path(__file__).parent / "data"


@pytest.fixture
def plans(monkeypatch):
    """The plans made (their factors), counted at robots.program.task's plan; every cache of them emptied."""
    made = []
    real = program_task.plan

    def counted(r, statements, home, dt):
        made.append(tuple(round(s.v, 9) for s in statements if hasattr(s, "v")))
        return real(r, statements, home, dt=dt)

    monkeypatch.setattr(program_task, "plan", counted)
    program_task._planned.cache_clear()
    monkeypatch.setattr(program_task, "_OUTLINES", {})
    return made


@pytest.mark.slow  # 13 plans in Python (about 30 s on 2 shared cores)
def test_each_set_of_factors_is_planned_once_whatever_asks(plans):
    cfg = resolve(load_scenario(DATA / "place.toml")).config
    factor_sets = [(f, 1.0) for f in (0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85)]
    at = AtScales()  # an assessment's
    first, peaks = {}, {}
    for fs in factor_sets:  # more sets than the samples' cache holds, each resolved, then its windows read
        first[fs] = windows(at(cfg, "A", fs))
    for fs in factor_sets:  # and again, as a search's run does after its record, and its TCP speeds
        assert windows(at(cfg, "A", fs)) == first[fs]
        peaks[fs] = tcp_peaks_mm_s(at(cfg, "A", fs))
    # each set of factors planned once (move 1's v = 0.25 m/s times its factor)...
    scaled = [p for p in plans if p != (0.25, 0.25)]
    assert sorted(scaled) == sorted((round(0.25 * f, 9), 0.25) for f, _ in factor_sets), plans
    # ... and the program as written (the factors' base) once per robot spec: the scenario's as read and as
    # resolved (whose robot.model names the model file), not once per set
    assert plans.count((0.25, 0.25)) <= 2, plans
    # a slower first move ends later: the windows are each set's own, not one kept for all
    ends = [first[fs][0][1] for fs in factor_sets]
    assert all(a > b for a, b in zip(ends, ends[1:], strict=False))
    # and the first move's peak TCP speed is its v (0.25 m/s) times the factor: a movel's plateau (to 1e-6)
    for fs in factor_sets:
        assert abs(peaks[fs][0] - 250.0 * fs[0]) < 250.0 * fs[0] * 1e-6, (fs, peaks[fs])


def test_the_outline_is_the_plans_own(plans):
    cfg = resolve(load_scenario(DATA / "place.toml")).config
    run = at_scales(cfg, "A", (0.5, 1.0))
    o = program_task.outline(run.task.program, *_robot_home(run), run.timestep, run.task.segment_speed_scales)
    traj = program_task.planned(run.task.program, *_robot_home(run), run.timestep, run.task.segment_speed_scales)
    assert o.t_final == traj.t_final and o.windows == tuple(traj.windows)
    assert o.q_end == tuple(float(v) for v in traj.q[-1])
    speed = traj.tool_speed() * 1e3  # the peak over each move's motion, computed here from the samples
    assert o.tcp_peaks_mm_s == tuple(float(speed[(traj.time >= w.start - 1e-9) & (traj.time <= w.end + 1e-9)].max())
                                     for w in traj.windows)
    assert run.task.durations == (traj.t_final,)


def _robot_home(cfg):
    from vphri_mj.robots.registry import robot

    r = robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit)
    return r, cfg.task.home

"""A shipped pick-and-place preset as waypoints against the same motion as a robot program of movel.

The preset (default ur5e-pick-place-A) joins its flange waypoints by the joint-space time scaling
(robots/task.py). The program written here (printed) runs the same cycle as a UR would with linear moves: from
the preset's home, a movel to each waypoint in turn and back home (the flange's orientation at home, the TCP the
flange), each movel with t = the preset's segment duration (the manual's t: "Time setting has priority over
speed and acceleration settings", so both take the same time per segment) and a sleep of the preset's dwell at
each waypoint. Both run in free motion (the wall disabled), case A. Printed per segment: the flange path's
largest distance from the straight line between its waypoints (planned and simulated), and each run's peak TCP
speed (the summary's peak_tcp_speed_mm_s) and cycle time.

With --safe I (the segment where the preset's hand is pressed: 4, the descent to place), the hand kept: the
highest factor on that one segment's speed, up to 1 / speed_scale of the preset's (its joint limits), at which
the run is valid and within the ISO/TS 15066 limits, by bisection to 1/64 of that range (the criterion of vphri
assess, for this one body part and case A): waypoints, task.segment_speed_scales on the joint-space segment;
movel, that move written 1 / speed_scale times faster (its t divided) and the factor on its v and a.
And the TCP speed at the first contact there.

    PYTHONPATH=. python scripts/program_vs_waypoints.py [PRESET] [--out DIR] [--safe I]

docs/programs.md, "Waypoints against movel", gives the numbers of ur5e-pick-place-A.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np

import vphri_mj
from vphri_mj.robots import moves as M
from vphri_mj.robots.motion import program, reference
from vphri_mj.scenario.config import TaskConfig
from vphri_mj.scenario.resolve import resolve


def off_line(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance of `points` from the segment a-b [m]."""
    u = (b - a) / np.linalg.norm(b - a)
    rel = points - a
    along = np.clip(rel @ u, 0.0, np.linalg.norm(b - a))
    return float(np.max(np.linalg.norm(rel - np.outer(along, u), axis=1)))


def program_text(res, speedup: float = 1.0, only: int | None = None) -> str:
    """The preset's cycle as movel (module docstring); segment `only` (all, if None) `speedup` times faster."""
    task, arm = res.config.task, M.Arm(res.robot)
    rv = M.matrix_to_rotvec(arm.tool0(np.asarray(task.home))[1])
    home_pos = arm.tool0(np.asarray(task.home))[0]
    points = [*task.waypoints, tuple(home_pos)]
    lines = [f"def {res.config.name.replace('-', '_')}_movel():"]
    for i, (pt, dur) in enumerate(zip(points, task.durations, strict=True)):
        pose = ", ".join(f"{v:.6f}" for v in (*pt, *rv))
        lines.append(f"  movel(p[{pose}], t={dur / (speedup if only in (None, i) else 1.0):.6f})")
        if task.dwell and i < len(points) - 1:
            lines.append(f"  sleep({task.dwell:g})")
    lines.append("end")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="ur5e-pick-place-A")
    ap.add_argument("--out", help="write the program here (default: a temporary folder)")
    ap.add_argument("--safe", type=int, help="also the highest safe factor on this segment, the hand kept")
    args = ap.parse_args()
    cfg = vphri_mj.preset(args.preset)
    hand = cfg.wall
    cfg = dataclasses.replace(cfg, case="A", wall=dataclasses.replace(cfg.wall, enabled=False))
    wp = resolve(cfg)
    text = program_text(wp)
    out = Path(args.out or tempfile.mkdtemp(prefix="vphri-movel-"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "movel.script").write_text(text)
    print(text)
    task = TaskConfig(home=wp.config.task.home, program=str(out / "movel.script"))
    mv = resolve(dataclasses.replace(wp.config, task=task, trajectory=None, duration=None))
    arm = M.Arm(wp.robot)
    zero = M.Pose((0.0,) * 6)
    flange = lambda qs: np.array([arm.tcp(q, zero)[0] for q in qs])  # noqa: E731

    home_pos = arm.tool0(np.asarray(wp.config.task.home))[0]
    corners = [home_pos, *map(np.asarray, wp.config.task.waypoints), home_pos]
    runs = {"waypoints": vphri_mj.simulate(wp), "movel": vphri_mj.simulate(mv)}
    seg = wp.segments
    traj = program(mv.config)
    print("segment                     waypoints: planned / simulated   movel: planned / simulated  [mm off the line]")
    for i in range(len(seg.starts)):
        a, b = corners[i], corners[i + 1]
        t_wp = np.linspace(seg.starts[i], seg.starts[i] + seg.durations[i], 200)
        w = traj.windows[i]
        rows = []
        for name, times, planned in (("waypoints", t_wp, flange(reference(wp.config, t_wp))),
                                     ("movel", np.arange(w.start, w.end, traj.dt),
                                      traj.tcp_position[int(round(w.start / traj.dt)):int(round(w.end / traj.dt))])):
            rec = runs[name]
            t = np.asarray(rec["t"])
            inside = (t >= times[0]) & (t <= times[-1])
            rows.append((off_line(planned, a, b) * 1e3, off_line(flange(np.asarray(rec["q"])[inside]), a, b) * 1e3))
        print(f"  {i}: {np.linalg.norm(b - a) * 1e3:6.0f} mm long             {rows[0][0]:7.2f} / {rows[0][1]:7.2f}"
              f"                {rows[1][0]:7.3f} / {rows[1][1]:7.3f}")
    for name, rec in runs.items():
        s = rec.summary_record
        print(f"{name:10s} peak TCP speed {s.peak_tcp_speed_mm_s:.1f} mm/s, cycle {float(rec['t'][-1]):.3f} s "
              f"(incl. 0.5 s settling)")
    if args.safe is not None:
        # the factor's range: up to 1 / speed_scale of the preset's speed (its joint limits) for both forms; the
        # program written that much faster (its t divided), its factors in (0, 1] then read in the preset's units
        top = 1.0 / wp.config.task.speed_scale
        (out / "movel-fast.script").write_text(program_text(wp, top, only=args.safe))
        fast = resolve(dataclasses.replace(mv.config, task=TaskConfig(home=wp.config.task.home,
                                                                      program=str(out / "movel-fast.script")),
                                           duration=None))
        n = len(seg.starts)
        for name, base, unit in (("waypoints", wp.config, 1.0), ("movel", fast.config, top)):
            f, speed = safe_factor(base, hand, args.safe, n, top / unit)
            print(f"{name:10s} segment {args.safe}: safe up to x{f * unit if f else 0:.3g} of the preset's speed, "
                  f"TCP speed at the first contact {speed} mm/s")


def safe_factor(base, hand, index: int, n: int, top: float = 1.0) -> tuple:
    """(the highest factor in (0, top] on segment `index` at which the run with the hand is valid and within the
    limits, to top/64; the TCP speed at the first contact there [mm/s]); (None, None) if none down to top/64."""
    def run(f):
        scales = tuple(f if i == index else 1.0 for i in range(n))
        task = dataclasses.replace(base.task, segment_speed_scales=scales, durations=None)
        cfg = dataclasses.replace(base, task=task, wall=hand, duration=None)
        s = vphri_mj.simulate(resolve(cfg)).summary_record
        return bool(s.valid and s.within_limits), s.tcp_speed_at_contact_mm_s

    ok, speed = run(top)
    if ok:
        return top, speed
    lo, hi, best = 0.0, top, (None, None)
    for _ in range(6):
        mid = (lo + hi) / 2
        ok, speed = run(mid)
        lo, hi = (mid, hi) if ok else (lo, mid)
        if ok:
            best = (mid, speed)
    return best


if __name__ == "__main__":
    main()

"""`vphri bench --sweep NAME`: a sweep's runs timed with shared free motion (shared.py) and with --full-runs.

Both passes run the same runs in this one process (no worker pool: its start-up would blur the comparison),
interleaved group by group, each group's order alternating, so that a change of the machine's load (other
processes on the cores) weighs on both alike. Reported: each
pass's wall time, the steps it simulated and skipped, whether the two gave the same table (every
metric of every run: text and integers exactly, floats within 1e-9 relative), and the fraction of the
raw-MuJoCo limit: the time raw mj_step takes for the steps a pass simulated over the pass's wall time. The same
fraction is also given in CPU time (this process's, on both sides): on a machine shared with other work a pass's
wall time holds the time the process waited for a core, and the raw replays (a few seconds) and the passes (minutes)
wait unequally; the CPU-time figure leaves that out of both.
Raw mj_step is timed per group, right after the group's full runs (the same spell of the machine's load),
on the group's own model and contacts: sim/baseline.replay (the median of REPEAT) of one of its runs (the
first that touches its body part, else the first), that run's own recorded joint torques and J^T F, as
`vphri bench` measures it; a pass's raw time is the sum over the groups of that figure times the steps the pass
simulated in the group (for the shared pass, its runs' steps and its free motion's). So 1 means a pass
costs nothing but MuJoCo's steps; what it is below 1 is the
loop's own work (`vphri bench`'s ratio) and each run's cost besides its steps (building its scenario,
its summary, the shared start). The figure for the shared pass against all the full pass's steps is above 1 when sharing
beats simulating every step at MuJoCo's own speed. And the ceiling of the speed-up under the same-table rule:
a run simulates every step from its first contact to its end (its state is its own from the contact on:
measured, it never returns to the free motion's, bit for bit, nor repeats itself), so with those steps
the full pass's steps over them bound what sharing can gain, even at no cost per run. ``groups`` takes that
many of the sweep's groups of shared free motion, drawn at random with a fixed seed (each with all its runs):
a representative subset of a sweep too long to time twice.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from ...run.simulate import Scenario
from ...sim.baseline import replay
from ...sim.mjc import address
from . import shared
from .execute import METRICS, work_group, work_noting_warnings
from .expand import validate
from .spec import SweepConfig

#: Replays of a group's raw figure, their median taken: one is at the mercy of a moment's load.
REPEAT = 3
#: The seed of the subset of groups (`groups`): any fixed number, so that a subset is the same every time.
SEED = 0


def _clocks() -> tuple[float, float]:
    """(wall time, this process's CPU time) [s]."""
    return time.perf_counter(), time.process_time()


def _replay_s(cfg, torque: np.ndarray, jtf: np.ndarray) -> tuple[float, float]:
    """The (wall, CPU) time raw mj_step takes on `cfg`'s model (a fresh one: its initial state) for the forces
    given [s]."""
    sc = Scenario(cfg)
    p, d = sc.plant, sc.plant.data
    w0, c0 = _clocks()
    replay(address(p.model), address(d), p.act_idx.astype(np.int64), p.dof_idx.astype(np.int64), d.ctrl,
           d.qfrc_applied, torque, jtf)
    w1, c1 = _clocks()
    return w1 - w0, c1 - c0


def group_raw_us(unit: list, full_rows: list[dict], repeat: int = REPEAT) -> tuple[float, float]:
    """Raw mj_step on a group's model and contacts [us/step], in wall and in CPU time: the medians of `repeat`
    replays of one of its runs (the first that touches its body part, else the first that does not fail), its
    own recorded forces; NaN if every run fails."""
    order = sorted(range(len(unit)), key=lambda i: full_rows[i].get("contact_step") is None)
    for i in order:
        if full_rows[i].get("status") != "ok":
            continue
        rec = Scenario(unit[i][2]).execute()
        torque, jtf = (np.ascontiguousarray(rec.data[k][:rec.length]) for k in ("joint_torque", "jtf"))
        times = [_replay_s(unit[i][2], torque, jtf) for _ in range(repeat)]
        return tuple(statistics.median(t[j] for t in times) / torque.shape[0] * 1e6 for j in (0, 1))
    return math.nan, math.nan


def _same(a, b) -> bool:
    if a == b:
        return True
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0) or (math.isnan(a) and math.isnan(b))
    return False


def _steps(rows: list[dict]) -> tuple[int, int]:
    """(steps simulated, steps taken from the shared free motion) of some runs' rows."""
    run = sum(r["steps"][1] - r["steps"][0] for r in rows)
    return run, sum(r["steps"][2] for r in rows) - run


def _free_steps(unit: list, rows: list[dict]) -> int:
    """The steps of a group's free motion as its shared pass simulated it (execute.work_group: for a group of
    more than one run): the task's steps if a run used it (started late or took its free tail: the free
    motion was whole), else 0 (it was not run or failed: then no run uses it; not counted)."""
    used = any(r["steps"][0] > 0 or r.get("end_rule") == "free-tail" for r in rows)
    return unit[0][2].n_steps if len(unit) > 1 and used else 0


def bench_sweep(sweep: SweepConfig, groups: int | None = None, log=None) -> dict:
    """Time `sweep` (or `groups` of its groups) both ways; returns the figures."""
    plan = validate(sweep)
    units = shared.groups(plan)
    if groups is not None and groups < len(units):  # drawn with a fixed seed: the same subset every time
        chosen = np.random.default_rng(SEED).choice(len(units), size=groups, replace=False)
        units = [units[i] for i in sorted(chosen)]
    items = [item for unit in units for item in unit]
    if log:
        log(f"{len(items)} of {len(plan)} runs, {len(units)} groups of shared free motion")
    full: list[dict] = []
    rows: list[dict] = []
    t_full = t_shared = 0.0
    cpu = {"full": 0.0, "shared": 0.0}  # each pass's CPU time [s]
    raw_full = raw_shared = 0.0  # what raw mj_step takes for each pass's simulated steps [s]
    cpu_raw = {"full": 0.0, "shared": 0.0}  # the same in CPU time [s]
    free_steps = 0  # the steps of the groups' free motions (the shared pass simulates them too)
    raws: list[float] = []
    cpu_raws: list[float] = []
    for i, unit in enumerate(units):  # interleaved, group by group, the order alternating: the machine's load
        unit_full: list[dict] = []  # drifts alike on both
        unit_shared: list[dict] = []
        for what in (("full", "raw", "shared") if i % 2 == 0 else ("shared", "full", "raw")):
            t0, c0 = _clocks()
            if what == "shared":
                unit_shared = work_group(unit)
                t_shared += time.perf_counter() - t0
                cpu["shared"] += time.process_time() - c0
            elif what == "full":
                unit_full = [work_noting_warnings(item) for item in unit]
                t_full += time.perf_counter() - t0
                cpu["full"] += time.process_time() - c0
            else:  # raw: after the full runs (it replays one of them), within the group's passes
                wall_us, cpu_us = group_raw_us(unit, unit_full)
                raws.append(wall_us)
                cpu_raws.append(cpu_us)
        free_steps += (free := _free_steps(unit, unit_shared))
        simulated = {"full": _steps(unit_full)[0], "shared": _steps(unit_shared)[0] + free}
        raw_full += raws[-1] * 1e-6 * simulated["full"]
        raw_shared += raws[-1] * 1e-6 * simulated["shared"]
        for k in cpu_raw:
            cpu_raw[k] += cpu_raws[-1] * 1e-6 * simulated[k]
        full.extend(unit_full)
        rows.extend(unit_shared)
        if log:
            log(f"group {i + 1}/{len(units)}: full runs {t_full:.1f} s, shared {t_shared:.1f} s so far; raw mj_step "
                f"{raws[-1]:.2f} us/step; at {raw_full / t_full:.2f} and {raw_shared / t_shared:.2f} of the raw "
                f"limit so far (in CPU time {cpu_raw['full'] / cpu['full']:.2f} and "
                f"{cpu_raw['shared'] / cpu['shared']:.2f})")

    (full_run, _), (shared_run, skipped) = _steps(full), _steps(rows)
    touched = [r for r in full if r["contact_step"] is not None]
    own = sum(r["steps"][1] - r["contact_step"] for r in touched)  # from the first contact to the end (or failure)
    same = all(_same(a.get(k), b.get(k)) for a, b in zip(full, rows, strict=True) for k in ("run_id", *METRICS))
    raw = 1e6 * raw_full / full_run if full_run else math.nan  # the groups' figures weighted by the full runs' steps
    rules: dict[str, int] = {}
    for r in rows:
        rules[r.get("end_rule", "end")] = rules.get(r.get("end_rule", "end"), 0) + 1
    return {
        "end_rules": rules,
        "sweep": sweep.name, "runs": len(items), "runs_in_sweep": len(plan), "groups": len(units),
        "full_s": t_full, "shared_s": t_shared, "speedup": t_full / t_shared,
        "full_steps": full_run, "shared_steps": shared_run, "skipped_steps": skipped, "same_table": same,
        "free_motion_steps": free_steps,
        "raw_us_per_step": raw,
        "group_raw_us_per_step": raws,
        "full_raw_fraction": raw_full / t_full,
        "shared_raw_fraction": raw_shared / t_shared,
        # the same fractions in this process's CPU time: the time it waited for a core (other processes on a
        # busy machine) is in neither side of them
        "full_s_cpu": cpu["full"], "shared_s_cpu": cpu["shared"], "group_raw_us_per_step_cpu": cpu_raws,
        "full_raw_fraction_cpu": cpu_raw["full"] / cpu["full"],
        "shared_raw_fraction_cpu": cpu_raw["shared"] / cpu["shared"],
        "shared_vs_raw_all_steps": raw_full / t_shared,
        "touched_runs": len(touched), "own_steps": own, "ceiling": full_run / own if own else math.inf,
        "interval_steps": shared.INTERVAL, "sample_steps": shared.SAMPLE,
    }


def lines(out: dict) -> list[str]:
    """The figures as the command line prints them."""
    part = "" if out["runs"] == out["runs_in_sweep"] else f" (a subset of {out['runs_in_sweep']})"
    return [
        f"sweep {out['sweep']}: {out['runs']} runs{part}, {out['groups']} groups of shared free motion, one process",
        f"full runs (--full-runs)   {out['full_s']:8.1f} s   {out['full_steps']} steps simulated",
        f"shared free motion        {out['shared_s']:8.1f} s   {out['shared_steps']} steps simulated, "
        f"{out['skipped_steps']} skipped (the shared free motion's: before a run's start and after its end), "
        f"and the free motions' own {out['free_motion_steps']}",
        "how the shared runs ended: " + ", ".join(f"{n} {rule}" for rule, n in sorted(out["end_rules"].items())),
        f"speed-up {out['speedup']:.2f}x; the same table both ways: {'yes' if out['same_table'] else 'NO'}",
        f"raw mj_step {out['raw_us_per_step']:.2f} us/step (each group's model and contacts, timed with its "
        f"passes): full runs at {out['full_raw_fraction']:.2f} of the raw-MuJoCo limit, shared at "
        f"{out['shared_raw_fraction']:.2f} of the raw-MuJoCo limit for the steps it simulates (its runs' and "
        "free motions') "
        f"({out['shared_vs_raw_all_steps']:.2f} counted over all the full runs' steps)",
        f"in CPU time (this process's, both sides: not the time it waited for a core): full runs at "
        f"{out['full_raw_fraction_cpu']:.2f}, shared at {out['shared_raw_fraction_cpu']:.2f} of the raw-MuJoCo limit "
        f"({out['full_s_cpu']:.1f} s and {out['shared_s_cpu']:.1f} s of CPU against {out['full_s']:.1f} s and "
        f"{out['shared_s']:.1f} s of wall time)",
        f"the ceiling: {out['touched_runs']} of {out['runs']} runs touch a body part, and from its first contact on "
        f"a run is its own: {out['own_steps']} steps ({out['own_steps'] / max(out['full_steps'], 1):.0%} of the full "
        f"runs'), which no sharing can skip with the same table: at most {out['ceiling']:.2f}x",
    ]

"""`vphri bench`: the full loop against raw MuJoCo on the same model and contacts, in one run.

Measured in one process, as medians over rounds whose order alternates:
  (a) raw: mj_step replaying the generalized forces recorded from a case-B run (paper-B for the UR3,
      <robot>-B with --robot; its joint torques
      and the wall's J^T F), compiled like the loop, so that only MuJoCo's own work remains;
  (b) the full case-B loop (sensors, spring, rotor, controller with inverse dynamics, estimator,
      selector, wall, recording);
  (c) the full case-A loop.
The ratio (b)/(a), the median over rounds of each round's own ratio, is the cost of everything
vphri_mj adds. Every round is timed twice, by the wall clock and by this process's CPU time
(``time.process_time``); the CPU-time figures leave out the time the process waited for a core, which
on a machine shared with other work stretches some rounds and not others (raw rounds 1.5-1.9x apart by
the wall clock), so they are the ones to compare there. The first call's cost (compiling, or
loading numba's cache) is reported apart. These machines are shared: compare ratios from one run,
not times across runs. ``verdicts`` turns the figures into sentences that say what they mean: a
loop/raw ratio below 1 is noise (the loop does all of raw MuJoCo's work and more), a parallel
"speed-up" below 1 is a slow-down, and rounds whose raw times differ by more than BUSY_SPREAD
mean that the machine was busy and the figures are unreliable.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from ..core.errors import ConfigError
from ..core.executor import local
from ..core.parallel import default_workers
from ..run.batch import run_many
from ..run.simulate import Scenario, simulate
from ..scenario.presets import preset
from ..scenario.toml import preset_names
from ..sim.baseline import replay
from ..sim.jit import DISABLED
from ..sim.mjc import address

#: Rounds whose slowest raw time exceeds the fastest by this factor: the machine was busy (other
#: processes took the cores) and the medians mix disturbed and undisturbed rounds. On an idle
#: machine the same replay repeats within about 10 %; 1.5 flags only gross disturbance.
BUSY_SPREAD = 1.5


def _clocks() -> tuple[float, float]:
    """(wall time, this process's CPU time) [s]."""
    return time.perf_counter(), time.process_time()


def _timed(work, steps: int, clock=_clocks) -> tuple[float, float]:
    """Run ``work()`` and return its (wall, CPU) time per step [s] read from ``clock``."""
    w0, c0 = clock()
    work()
    w1, c1 = clock()
    return (w1 - w0) / steps, (c1 - c0) / steps


def _time_loop(name: str) -> tuple[float, float]:
    sc = Scenario(preset(name))  # setup (model, tables, preallocated recording) is not timed
    return _timed(sc.execute, sc.cfg.n_steps)


def presets_for(robot: str) -> dict[str, str]:
    """The collision presets a robot is benchmarked on: paper-A/B for the UR3, <robot>-A/B otherwise."""
    names = {"A": "paper-A", "B": "paper-B"} if robot == "ur3" else {"A": f"{robot}-A", "B": f"{robot}-B"}
    missing = [n for n in names.values() if n not in preset_names()]
    if missing:
        raise ConfigError(f"--robot: {robot!r} has no collision presets ({', '.join(missing)}); robots with them: "
                          "ur3, " + ", ".join(sorted({n[:-2] for n in preset_names() if n.endswith("-B")
                                                      and not n.startswith("paper")})))
    return names


def _time_raw(joint_torque: np.ndarray, jtf: np.ndarray, base: str = "paper-B") -> tuple[float, float]:
    sc = Scenario(preset(base))
    p, d = sc.plant, sc.plant.data
    act, dof = p.act_idx.astype(np.int64), p.dof_idx.astype(np.int64)
    return _timed(lambda: replay(address(p.model), address(d), act, dof, d.ctrl, d.qfrc_applied, joint_torque, jtf),
                  joint_torque.shape[0])


def paired_rounds(timers: dict, rounds: int, log=None) -> dict[str, list[tuple[float, float]]]:
    """Each timer (a callable returning (wall, CPU) per step [s]) once per round, the order reversed every
    other round (so that a drift of the machine's load weighs on each alike); every timer's rounds in order."""
    order = list(timers)
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in order}
    for r in range(rounds):
        for name in order if r % 2 == 0 else order[::-1]:
            times[name].append(timers[name]())
        if log:
            log(f"round {r + 1}/{rounds}: " + ", ".join(
                f"{k} {1e6 * v[-1][0]:.2f} us ({1e6 * v[-1][1]:.2f} CPU)" for k, v in times.items()))
    return times


def figures(times: dict[str, list[tuple[float, float]]], clock: int, suffix: str = "") -> dict:
    """The figures of `paired_rounds`' times by one clock (0: wall, 1: CPU; ``suffix`` on their keys): the
    medians [us/step], each loop's ratio to raw as the median of the rounds' own ratios (paired: a slow spell
    affects both sides of a round's ratio), the ratio of the medians and of the fastest rounds, the spreads."""
    t = {k: [r[clock] for r in v] for k, v in times.items()}
    med = {k: statistics.median(v) * 1e6 for k, v in t.items()}
    out = {
        "raw_us_per_step": med["raw"],
        "full_us_per_step": med["B"],
        "full_case_a_us_per_step": med["A"],
        "ratio": statistics.median(b / r for b, r in zip(t["B"], t["raw"], strict=True)),
        "ratio_case_a": statistics.median(a / r for a, r in zip(t["A"], t["raw"], strict=True)),
        "ratio_of_medians": med["B"] / med["raw"],
        # The fastest round of each: the least disturbed by the machine's other load.
        "ratio_of_minima": min(t["B"]) / min(t["raw"]),
        "ratio_case_a_of_minima": min(t["A"]) / min(t["raw"]),
        # max / min of the rounds' times: how much the rounds disagree (1 = not at all).
        "raw_spread": max(t["raw"]) / min(t["raw"]),
        "full_spread": max(t["B"]) / min(t["B"]),
        "full_case_a_spread": max(t["A"]) / min(t["A"]),
    }
    return {k + suffix: v for k, v in out.items()}


def _parallel(n_runs: int, workers: int, base: str = "paper-B") -> dict:
    cfgs = [preset(base)] * n_runs
    t0 = time.perf_counter()
    run_many(cfgs, workers=1)
    serial = time.perf_counter() - t0
    with local(workers) as ex:
        ex.start()  # warm the workers first: their start-up is not the work
        t0 = time.perf_counter()
        ex.map(_run_b, [base] * n_runs)
        par = time.perf_counter() - t0
    return {"parallel_runs": n_runs, "parallel_workers": workers, "serial_s": serial, "parallel_s": par,
            "parallel_speedup": serial / par}


def _run_b(base):
    return simulate(preset(base)).summary()["peak_contact_force_N"]


def bench(rounds: int = 7, parallel_runs: int = 8, workers: int | None = None, log=None,
          robot: str = "ur3") -> dict:
    """Run the benchmark on a robot's collision presets (the UR3: paper-A/B); returns the figures
    (microseconds per step, ratio, first call, speed-up)."""
    names = presets_for(robot)
    t0 = time.perf_counter()
    sc = Scenario(preset(names["B"]))
    rec = sc.execute()
    first_call = time.perf_counter() - t0
    joint_torque = np.ascontiguousarray(rec.data["joint_torque"])
    jtf = np.ascontiguousarray(rec.data["jtf"])
    t0 = time.perf_counter()
    _time_raw(joint_torque[:10], jtf[:10], names["B"])
    first_call += time.perf_counter() - t0
    times = paired_rounds({"raw": lambda: _time_raw(joint_torque, jtf, names["B"]),
                           "B": lambda: _time_loop(names["B"]), "A": lambda: _time_loop(names["A"])}, rounds, log)
    out = {
        **figures(times, 0),
        **figures(times, 1, "_cpu"),  # the same in this process's CPU time
        "rounds": rounds,
        "steps_per_round": int(joint_torque.shape[0]),
        "first_call_s": first_call,
        "compiled": not DISABLED,
        "mujoco": mujoco.__version__,
        "robot": robot,
        "presets": names,
    }
    out["busy"] = out["raw_spread"] > BUSY_SPREAD
    if parallel_runs > 1:
        out.update(_parallel(parallel_runs, workers or default_workers(), names["B"]))
    return out


def _ratio_text(r: float) -> str:
    if r < 1.0:
        return (f"ratio {r:.2f}: below 1 is measurement noise (the loop does all of raw MuJoCo's work and more), "
                "not a speed-up")
    return f"ratio {r:.2f} (the loop takes {r:.2f}x raw MuJoCo's time: {100 * (r - 1):.0f} % added)"


def verdicts(out: dict) -> dict[str, str]:
    """The figures of ``bench`` as sentences that say what they mean (for the command line)."""
    v = {key: _ratio_text(out[key]) for key in ("ratio", "ratio_case_a", "ratio_of_minima", "ratio_case_a_of_minima",
                                                "ratio_cpu", "ratio_case_a_cpu") if key in out}
    if "parallel_speedup" in out:
        n, w, sp = out["parallel_runs"], out["parallel_workers"], out["parallel_speedup"]
        head = f"{n} runs on {w} process{'es' if w != 1 else ''}: "
        times = f"({out['serial_s']:.2f} s on one -> {out['parallel_s']:.2f} s)"
        if w == 1:
            v["parallel"] = head + f"one process only, no parallelism to measure {times}"
        elif sp >= 1.0:
            v["parallel"] = head + f"{sp:.2f}x faster than on one process {times}; ideal {w}x"
        else:
            v["parallel"] = head + (f"{1 / sp:.2f}x SLOWER than on one process, a slow-down, not a speed-up {times}: "
                                    "other work held the cores, or the runs were too few or short to pay for "
                                    "the processes")
    spreads = f"raw {out['raw_spread']:.2f}x, B {out['full_spread']:.2f}x, A {out['full_case_a_spread']:.2f}x"
    if out["busy"]:
        cpu = (f"; the CPU-time figures leave the waiting for a core out (raw's CPU-time rounds "
               f"{out['raw_spread_cpu']:.2f}x apart): compare those" if "raw_spread_cpu" in out else "")
        v["spread"] = (f"the rounds disagree (slowest / fastest: {spreads}; over {BUSY_SPREAD}x for raw): the machine "
                       f"was busy, so the wall-time figures are unreliable{cpu}")
    else:
        v["spread"] = f"the rounds agree (slowest / fastest: {spreads}; at most {BUSY_SPREAD}x for raw)"
    return v

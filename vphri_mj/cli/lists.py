"""The commands that list and print: ``vphri presets``, ``robots``, ``preset NAME``, ``sweep``, ``bench``."""

from __future__ import annotations

import sys
from pathlib import Path

from ..core.parallel import hold_sigint
from .common import DEFAULT_OUT, ignore_further_interrupts


def cmd_presets(args) -> int:
    from ..scenario.presets import preset
    from ..scenario.toml import preset_names
    from ..studies.sweep.spec import load_sweep, sweep_names

    for name in preset_names():
        print(f"{name:18s} {preset(name).description}")
    for name in sweep_names():
        print(f"{name:18s} (sweep) {load_sweep(name).description}")
    return 0


def cmd_robots(args) -> int:
    from ..robots.registry import table

    print(table())
    return 0


def _print_starter(spec: str) -> int:
    """A robot's starting scenario (scenario.presets.starter) on stdout: a built-in robot by name, or a user's MJCF
    scene file (its path written out resolved, so the printed file runs wherever it is saved)."""
    from ..robots.registry import builtin_names
    from ..scenario.presets import starter
    from ..scenario.resolve import resolve
    from ..scenario.write import scenario_to_toml

    cfg = resolve(starter(spec)).config
    who = f"the {spec}" if spec in builtin_names() else f"the robot of {spec}"
    header = [f"A starting scenario for {who}: case B from the model's home pose, a 0.5 rad turn of joint 1, no",
              "wall. The per-joint values below are derived (docs/paper-notes.md, \"Other robots: derived",
              "parameters\"): armature = the model's; Kmax by the rule of scripts/derive_paper_kmax.py; K = Kmax;",
              "Kp = I_ii(q0) w^2, Kd = 2 zeta w I_ii(q0) with w = 40 rad/s, zeta = 1 (the UR3: its own values).",
              "Delete a line to have it derived again from your trajectory. Save as mine.toml and run it with",
              "`vphri run mine.toml`; a body part: a [wall] table (the scene needs no wall body of its own) or",
              "[[body]] tables, placed with `vphri frame mine.toml`."]
    sys.stdout.write(scenario_to_toml(cfg, header="\n".join(header)))
    return 0


def cmd_preset(args) -> int:
    import difflib

    from ..core.errors import ConfigError, NameLookupError
    from ..robots.registry import builtin_names
    from ..scenario.presets import preset
    from ..scenario.resolve import resolve
    from ..scenario.toml import preset_names, preset_path
    from ..scenario.write import scenario_to_toml
    from ..studies.sweep.spec import SWEEP_DIR, sweep_names

    robot_spec = getattr(args, "robot", None)
    if robot_spec is not None and args.name is not None:
        raise ConfigError(f"vphri preset: {args.name!r} and --robot {robot_spec!r} exclude each other: give a preset "
                          "name, or --robot MODEL for a robot's starting scenario")
    if robot_spec is None and args.name is None:
        raise ConfigError("vphri preset: give a preset name (vphri presets lists them), or --robot MODEL (a robot of "
                          "`vphri robots` or your MJCF scene file) for a starting scenario")
    if robot_spec is not None:
        return _print_starter(robot_spec)
    if args.name not in preset_names() and args.name in sweep_names():  # a built-in sweep: its file as it is
        usage = ["# A built-in sweep. Save as mine.toml, edit, and run with `vphri sweep mine.toml` (the output",
                 f"# goes to vphri-out/sweeps/mine/); `vphri sweep {args.name}` runs it as it is.", ""]
        sys.stdout.write("\n".join(usage) + (SWEEP_DIR / f"{args.name}.toml").read_text())
        return 0
    if args.name not in preset_names() and args.name not in builtin_names():
        close = difflib.get_close_matches(args.name, [*preset_names(), *sweep_names(), *builtin_names()], n=1)
        raise NameLookupError(f"unknown preset {args.name!r}." + (f" Did you mean {close[0]!r}?" if close else "")
                              + f" Scenario presets: {', '.join(preset_names())}. Sweeps: {', '.join(sweep_names())}."
                              f" Robots: {', '.join(builtin_names())}.")
    if args.name not in preset_names() and args.name in builtin_names():  # a robot: its derived parameters
        return _print_starter(args.name)
    cfg = resolve(preset(args.name)).config  # the scenario as it runs: every derived value written out
    header = [line for line in preset_path(args.name).read_text().splitlines() if line.startswith("#")][:3]
    usage = ["# Save as mine.toml, edit, and run with `vphri run mine.toml`: the output goes to",
             "# vphri-out/mine/, named after this file (not after `name`); `--out DIR` chooses another.",
             "# Single values can also be changed without a copy: vphri run NAME --set wall.damping=40", ""]
    sys.stdout.write("\n".join(header + usage) + scenario_to_toml(cfg))
    return 0


def cmd_sweep(args) -> int:
    with hold_sigint():  # a Ctrl-C while they load (C extensions: matplotlib) is a clean 130, not an ImportError
        from ..core.progress import Progress
        from ..studies.sweep.execute import warning_lines
        from ..studies.sweep.session import run_sweep
        from ..studies.sweep.spec import base_label, load_sweep, with_base

    sweep = load_sweep(args.sweep)
    default = sweep.name
    if args.base is not None:
        sweep = with_base(sweep, args.base)
        default = f"{sweep.name}-{base_label(args.base)}"  # each base its own directory, so each resumes
    out = Path(args.out) if args.out else DEFAULT_OUT / "sweeps" / default
    bar = {"p": None}

    def progress(done, total):
        if bar["p"] is None:
            bar["p"] = Progress(f"sweep {sweep.name}", total, unit="runs")
        bar["p"](done - 1)

    def log(line):
        print(line, file=sys.stderr)

    try:
        summary = run_sweep(sweep, out, workers=args.workers, scheduler=args.scheduler, max_runs=args.max_runs,
                            progress=progress, log=log, full_runs=args.full_runs)
    finally:
        if bar["p"] is not None:
            bar["p"].__exit__(None, None, None)
    with hold_sigint(deliver=False) as held:  # a second Ctrl-C does not cut the closing lines short
        state = "complete" if summary["complete"] else ("interrupted" if summary["interrupted"] else "partial")
        print(f"sweep {sweep.name}: {summary['done_now']} runs now ({summary['failed_now']} failed) in "
              f"{summary['seconds']:.1f} s; {summary['done_total']}/{summary['runs']} done in all, "
              f"{summary['failed_total']} failed; {state}")
        run, skipped = summary.get("steps_run", 0), summary.get("steps_skipped", 0)
        if skipped:
            early = summary.get("runs_ended_early", 0)
            print(f"steps: {run} simulated, {skipped} skipped ({skipped / (run + skipped):.0%}: shared free motion"
                  + (f"; {early} runs ended early, their rest the free motion's" if early else "") + ")")
        elif run:
            print(f"steps: {run} simulated")
        print(f"results: {summary['results']} (with sweep.toml, its base scenario(s) and run.json beside it)")
        for name, path in summary.get("report", {}).items():
            print(f"  {name}: {path}")
        envelope = summary.get("report", {}).get("envelope.txt")
        if envelope is not None and Path(envelope).is_file():  # the answer in words: the safe speed per region
            print(Path(envelope).read_text(), end="")
        if not summary["complete"]:
            print("run the same command again to do the missing runs")
        sys.stdout.flush()  # the runs' warnings after the summary, each message once with its count of runs
        for line in warning_lines(summary.get("warnings", {})):
            print(f"vphri: {line}", file=sys.stderr)
    if summary["interrupted"] or held.received:
        ignore_further_interrupts()
        return 130
    return 0


def cmd_bench(args) -> int:
    import json

    with hold_sigint():  # a Ctrl-C while it loads (C extensions) is a clean 130, not an ImportError
        from ..studies.bench import bench, verdicts

    log = None if args.json else (lambda line: print(line, file=sys.stderr))
    if args.sweep is not None:
        with hold_sigint():
            from ..studies.sweep.spec import load_sweep
            from ..studies.sweep.timing import bench_sweep, lines

        out = bench_sweep(load_sweep(args.sweep), groups=args.groups, log=log)
        print(json.dumps(out) if args.json else "\n".join(lines(out)))
        return 0
    out = bench(rounds=args.rounds, parallel_runs=args.parallel_runs, log=log, robot=args.robot)
    if args.json:
        print(json.dumps(out))
        return 0
    v = verdicts(out)
    print(f"raw mj_step (replayed forces)   {out['raw_us_per_step']:7.2f} us/step")
    print(f"full loop, case B               {out['full_us_per_step']:7.2f} us/step   {v['ratio']}")
    print(f"full loop, case A               {out['full_case_a_us_per_step']:7.2f} us/step   {v['ratio_case_a']}")
    print(f"fastest rounds (least disturbed): B {v['ratio_of_minima']}; A {v['ratio_case_a_of_minima']}")
    print(f"in CPU time (this process's: not the time it waited for a core): raw {out['raw_us_per_step_cpu']:.2f}, "
          f"B {out['full_us_per_step_cpu']:.2f}, A {out['full_case_a_us_per_step_cpu']:.2f} us/step; "
          f"B {v['ratio_cpu']}; A {v['ratio_case_a_cpu']}")
    print(f"first call (compile or cache)   {out['first_call_s']:7.2f} s (not in the figures above)")
    if "parallel_speedup" in out:
        print(v["parallel"])
    print(f"medians of {out['rounds']} rounds of {out['steps_per_round']} steps, alternating order"
          + ("" if out["compiled"] else "; NOT compiled (NUMBA_DISABLE_JIT or no numba)"))
    print(v["spread"])
    return 0


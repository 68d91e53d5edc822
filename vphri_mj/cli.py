"""The `vphri` command line.

  vphri reproduce [--out DIR] [--no-video]    the paper's case A vs B: figures, video, summary
  vphri run SCENARIO [--out DIR] [--set K=V]  one scenario (a preset name or a TOML file)
            [--video] [--force]
  vphri presets                               list the presets
  vphri preset NAME                           print a preset as an editable TOML file
  vphri view SCENARIO                         replay a run in MuJoCo's interactive viewer
  vphri sweep SWEEP [--scheduler ADDRESS]     a resumable parameter sweep, ISO/TS 15066 envelope, risk map
            [--base PRESET_OR_FILE]
  vphri bench [--json]                        the loop's cost against raw MuJoCo
  vphri frame [SCENARIO] [--overwrite]        a still frame: a scenario's start pose with its wall

Outputs replace only what vphri wrote (--overwrite, a manifest in each directory); every run
directory holds scenario.toml (the resolved scenario) and run.json (what produced it).
Exit codes: 0 success, 2 bad input (no traceback), 3 a simulation that failed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import ConfigError, RenderError, SimulationError, VphriError

DEFAULT_OUT = Path("vphri-out")
#: The cameras of the bundled scenes (models/ur3/scene.xml); a scenario's own model is checked by name.
CAMERAS = ("overview", "contact", "side", "top")


def _positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
        if value <= 0:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value
    return parse


def _cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    out = Path(args.out) if args.out else DEFAULT_OUT / "reproduce"
    if not args.no_video:
        from .scenario_io import preset

        _check_camera(preset("paper-A"), args.camera)
    reproduce(out, video=not args.no_video, camera=args.camera, fps=args.fps, speed=args.speed,
              width=args.width, height=args.height, overwrite=args.overwrite)
    return 0


def _output_for(args, cfg) -> Path:
    """--out, or vphri-out/NAME: a preset's name, or a scenario file's own name (mine.toml -> mine)."""
    from .outputs import inside, safe_name
    from .scenario_io import is_file_spec

    if args.out:
        return Path(args.out)
    if is_file_spec(args.scenario):
        name = safe_name(f"{args.scenario}: the default output directory is named after the file, and "
                         f"{Path(args.scenario).stem!r}", Path(args.scenario).stem)
    else:
        name = cfg.name
    out = DEFAULT_OUT / name
    inside(DEFAULT_OUT, out)
    return out


def _check_camera(cfg, camera: str) -> None:
    """Refuse an unknown camera before anything is simulated (the scenario's own model decides)."""
    from .assets import load_model
    from .naming import object_id

    object_id(load_model(cfg.model), "camera", camera)


def _fmt_value(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if v is None:
        return "n/a"
    if isinstance(v, list):
        return ", ".join(_fmt_value(x) for x in v) or "none"
    return str(v)


def print_run_summary(cfg, s: dict, out: Path, files: str) -> None:
    """The lines `vphri run` prints: the headline metrics, in words where a quantity does not exist."""
    print(f"{cfg.name} (case {cfg.case}):")
    if s.get("first_contact_time_s") is None:
        parts = [name for name, _ in cfg.body_parts]
        print("  no wall (free motion)" if not parts else "  no contact: the arm never touched the wall"
              if parts == ["wall"] else "  no contact: the arm never touched a body part")
        keys = ("peak_joint_speed_rad_s", "free_motion_margin")
    else:
        keys = ("peak_contact_force_N", "final_contact_force_N", "first_contact_time_s", "max_penetration_m",
                "impact_peak_force_N", "tcp_speed_at_contact_mm_s")
    for k in keys:
        print(f"  {k:32s} {_fmt_value(s.get(k))}")
    if s.get("first_contact_time_s") is not None:
        t_det = s.get("detection_time_s")
        print(f"  {'detection_time_s':32s} " + ("no detection (the trajectory never froze)" if t_det is None
                                                else _fmt_value(t_det)))
    parts = s.get("body_parts") or []
    for p in parts:
        if not p["episodes"] and len(parts) == 1:
            continue
        within = {True: "within", False: "OVER", None: "no verdict"}[p["within_limits"]]
        if not p["episodes"]:
            print(f"  body part {p['name']!r} ({p['body_region']}, {p['mount']}): no contact")
            continue
        print(f"  body part {p['name']!r} ({p['body_region']}, {p['mount']}): {len(p['episodes'])} contact(s), "
              f"impact peak {_fmt_value(p['impact_peak_force_N'])} N (closed form "
              f"{_fmt_value(p['closed_form_peak_N'])} N), peak {_fmt_value(p['peak_contact_force_N'])} N, final "
              f"{_fmt_value(p['final_contact_force_N'])} N: {within}")
        for i, e in enumerate(p["episodes"]):
            judged = "" if e["within"] is None else "within" if e["within"] else "OVER"
            print(f"    contact {i + 1}: {e['start_s']:.3f}-{e['end_s']:.3f} s, {e['kind']}, peak "
                  f"{e['peak_force_N']:.4g} N against {e['limit_N']:.4g} N"
                  + (f" (first 0.5 s: {e['transient_peak_N']:.4g} N against {e['transient_limit_N']:.4g} N)"
                     if e["kind"] == "quasi-static" else "") + (f": {judged}" if judged else ""))
    print(f"  {'verdict':32s} {s['verdict']}")
    print(f"wrote {out}/ ({files})")


def _cmd_run(args) -> int:
    import json

    from .outputs import atomic_write_text, staged_directory
    from .reproduce import run_with_progress
    from .scenario_io import load_scenario, parse_set

    cfg = load_scenario(args.scenario, parse_set(args.set))
    if args.video:
        _check_camera(cfg, args.camera)
    out = _output_for(args, cfg)
    failure = None
    with staged_directory(out, args.overwrite) as tmp:
        try:
            result = run_with_progress(cfg, force=args.force)
        except SimulationError as exc:  # keep the recording up to the failure, and say what failed
            failure = exc
            exc.result.save(tmp)
            atomic_write_text(tmp / "failure.json", json.dumps({"error": str(exc), "step": exc.step}, indent=2) + "\n")
        except ConfigError as exc:  # a refused scenario: name the file (the message names the key)
            where = args.scenario if str(exc).startswith(str(args.scenario)) else None
            raise ConfigError(str(exc) if where else f"{args.scenario}: {exc}") from None
        else:
            result.save(tmp)
            if args.video:
                from .progress import Progress
                from .video import case_frames, frame_times, write_video

                times = frame_times(float(result.t[-1]), args.fps, args.speed)
                with Progress("rendering video  ", len(times)) as p:
                    frames, fps = case_frames(result, args.camera, args.width, args.height, args.fps, args.speed,
                                              progress=p)
                write_video(tmp / "video.mp4", frames, fps)
    if failure is not None:
        print(f"vphri: simulation failed: {failure}", file=sys.stderr)
        print(f"wrote the recording up to the failure to {out}/ (timeseries.csv, summary.json, scenario.toml, "
              "run.json, failure.json)", file=sys.stderr)
        return 3
    s = result.summary()
    if not s["valid"]:
        print(f"vphri: warning: {s['verdict']}", file=sys.stderr)
    print_run_summary(cfg, s, out, "timeseries.csv, summary.json, scenario.toml, run.json"
                      + (", video.mp4" if args.video else ""))
    return 0


def _cmd_presets(args) -> int:
    from .scenario_io import preset, preset_names
    from .sweep import load_sweep, sweep_names

    for name in preset_names():
        print(f"{name:18s} {preset(name).description}")
    for name in sweep_names():
        print(f"{name:18s} (sweep) {load_sweep(name).description}")
    return 0


def _cmd_robots(args) -> int:
    from .robots import table

    print(table())
    return 0


def _cmd_preset(args) -> int:
    import difflib

    from .errors import NameLookupError
    from .robots import builtin_names, starter
    from .scenario_io import preset, preset_names, preset_path, scenario_to_toml
    from .sweep import SWEEP_DIR, sweep_names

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
        header = [f"# A starting scenario for the {args.name}: case B from the model's home pose, a 0.5 rad turn of",
                  "# joint 1, no wall. The per-joint values below are derived (docs/paper-notes.md, \"Other robots:",
                  "# derived parameters\"): armature = the model's; Kmax by the rule of scripts/derive_paper_kmax.py;",
                  "# K = Kmax; Kp = I_ii(q0) w^2, Kd = 2 zeta w I_ii(q0) with w = 40 rad/s, zeta = 1 (the UR3: its",
                  "# own values). Delete a line to have it derived again from your trajectory."]
        sys.stdout.write("\n".join(header + [""]) + scenario_to_toml(starter(args.name)))
        return 0
    cfg = preset(args.name)
    header = [line for line in preset_path(args.name).read_text().splitlines() if line.startswith("#")][:3]
    usage = ["# Save as mine.toml, edit, and run with `vphri run mine.toml`: the output goes to",
             "# vphri-out/mine/, named after this file (not after `name`); `--out DIR` chooses another.",
             "# Single values can also be changed without a copy: vphri run NAME --set wall.damping=40", ""]
    sys.stdout.write("\n".join(header + usage) + scenario_to_toml(cfg))
    return 0


def _cmd_view(args) -> int:
    from .render import _has_display
    from .scenario_io import load_scenario

    cfg = load_scenario(args.scenario)
    if not _has_display():
        raise RenderError("vphri view needs a display (DISPLAY or WAYLAND_DISPLAY is not set). Headless, use "
                          f"'vphri run {args.scenario} --video' for an offscreen video instead.")
    import time

    import mujoco
    import mujoco.viewer

    from . import bodies
    from .reproduce import run_with_progress
    from .simulation import scenario_model

    result = run_with_progress(cfg)
    model, data, qpos_idx = scenario_model(cfg)  # the run's model, wall placed, for display only
    with mujoco.viewer.launch_passive(model, data) as viewer:
        start = time.monotonic()
        while viewer.is_running():
            t = (time.monotonic() - start) * args.speed % float(result.t[-1])
            k = int(t / cfg.timestep)
            data.qpos[qpos_idx] = result["q"][k]
            bodies.replay(model, data, cfg, result.recording, k)
            mujoco.mj_forward(model, data)
            viewer.sync()
            time.sleep(1 / 60)
    return 0


def _cmd_sweep(args) -> int:
    from .progress import Progress
    from .sweep import base_label, load_sweep, run_sweep, warning_lines, with_base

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
                            progress=progress, log=log)
    finally:
        if bar["p"] is not None:
            bar["p"].__exit__(None, None, None)
    from .parallel import hold_sigint

    with hold_sigint(deliver=False) as held:  # a second Ctrl-C does not cut the closing lines short
        state = "complete" if summary["complete"] else ("interrupted" if summary["interrupted"] else "partial")
        print(f"sweep {sweep.name}: {summary['done_now']} runs now ({summary['failed_now']} failed) in "
              f"{summary['seconds']:.1f} s; {summary['done_total']}/{summary['runs']} done in all, "
              f"{summary['failed_total']} failed; {state}")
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
        _ignore_further_interrupts()
        return 130
    return 0


def _cmd_bench(args) -> int:
    import json

    from .bench import bench, verdicts

    log = None if args.json else (lambda line: print(line, file=sys.stderr))
    out = bench(rounds=args.rounds, parallel_runs=args.parallel_runs, log=log, robot=args.robot)
    if args.json:
        print(json.dumps(out))
        return 0
    v = verdicts(out)
    print(f"raw mj_step (replayed forces)   {out['raw_us_per_step']:7.2f} us/step")
    print(f"full loop, case B               {out['full_us_per_step']:7.2f} us/step   {v['ratio']}")
    print(f"full loop, case A               {out['full_case_a_us_per_step']:7.2f} us/step   {v['ratio_case_a']}")
    print(f"fastest rounds (least disturbed): B {v['ratio_of_minima']}; A {v['ratio_case_a_of_minima']}")
    print(f"first call (compile or cache)   {out['first_call_s']:7.2f} s (not in the figures above)")
    if "parallel_speedup" in out:
        print(v["parallel"])
    print(f"medians of {out['rounds']} rounds of {out['steps_per_round']} steps, alternating order"
          + ("" if out["compiled"] else "; NOT compiled (NUMBA_DISABLE_JIT or no numba)"))
    print(v["spread"])
    return 0


def _cmd_frame(args) -> int:
    import mujoco
    import numpy as np

    from .outputs import write_file_checked
    from .render import still_frame

    if args.scenario is not None:
        if args.model is not None:
            raise ConfigError(f"vphri frame: --model {args.model!r} and a scenario exclude each other: the scenario "
                              "names its model (its 'model' key)")
        from .scenario_io import load_scenario
        from .simulation import scenario_model

        cfg = load_scenario(args.scenario)
        model, data, _ = scenario_model(cfg)  # the start pose q0, the wall where the scenario puts it
        if cfg.bodies:
            parts = ", ".join(f"{name} ({p.body_region}, {p.mount}) at {tuple(p.pos)} m" for name, p in cfg.body_parts)
            what = f"scenario {cfg.name!r} at its start (t = 0, q0), body parts: {parts}"
        else:
            what = f"scenario {cfg.name!r} at its start (t = 0, q0), wall at {tuple(cfg.wall.pos)} m" + (
                "" if cfg.wall.enabled else " (disabled: not shown)")
    else:
        from .assets import load_model

        model = load_model(args.model or "scene")
        data = mujoco.MjData(model)
        if model.nkey:
            mujoco.mj_resetDataKeyframe(model, data, 0)
        what = f"model {args.model or 'scene'!r}, keyframe 0" if model.nkey else f"model {args.model or 'scene'!r}"
    image = still_frame(model, data, camera=args.camera, width=args.width, height=args.height)
    out = Path(args.out)
    import matplotlib.image

    write_file_checked(out, lambda f: matplotlib.image.imsave(f, np.asarray(image), format="png"), args.overwrite)
    print(f"wrote {out} ({args.width}x{args.height}, camera {args.camera!r}): {what}")
    return 0


def _video_options(p, width=640, height=360):
    p.add_argument("--camera", default="overview",
                   help=f"camera name: {', '.join(CAMERAS)} (the bundled scenes' cameras; default: overview)")
    p.add_argument("--fps", type=_positive(float), default=25.0, help="video frames per second (default: 25)")
    p.add_argument("--speed", type=_positive(float), default=0.25,
                   help="playback speed, 1 = real time (default: 0.25, slow motion)")
    p.add_argument("--width", type=_positive(int), default=width, help=f"frame width per case (default: {width})")
    p.add_argument("--height", type=_positive(int), default=height, help=f"frame height (default: {height})")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vphri", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("reproduce", help="the paper's case A vs B: figures, video, summary")
    p.add_argument("--out", help=f"output directory (default: {DEFAULT_OUT / 'reproduce'})")
    p.add_argument("--no-video", action="store_true", help="skip compare.mp4")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    _video_options(p)
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("run", help="run one scenario (a preset name or a TOML file)")
    p.add_argument("scenario", help="preset name (see 'vphri presets') or path to a .toml file")
    p.add_argument("--out", help=f"output directory (default: {DEFAULT_OUT}/NAME: the preset's name, or the "
                                 "scenario file's name without .toml)")
    p.add_argument("--video", action="store_true", help="also render video.mp4")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    p.add_argument("--force", action="store_true",
                   help="run even if the checks refuse the scenario (unstable timestep, robot starting inside the "
                        "wall); what was overridden is printed and recorded in summary.json and run.json")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override one value (dotted key as `vphri preset` prints it, value as TOML: 0.5, [1, 2], "
                        "true, \"text\" or a bare word); repeatable, recorded in scenario.toml")
    _video_options(p)
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("presets", help="list the presets")
    p.set_defaults(func=_cmd_presets)

    p = sub.add_parser("robots", help="list the robots a scenario can choose ([robot] model = NAME)")
    p.set_defaults(func=_cmd_robots)

    p = sub.add_parser("preset", help="print a preset or a built-in sweep as TOML (or a robot's starting scenario, "
                                      "derived values)")
    p.add_argument("name")
    p.set_defaults(func=_cmd_preset)

    p = sub.add_parser("view", help="replay a scenario in the interactive viewer (needs a display)")
    p.add_argument("scenario")
    p.add_argument("--speed", type=_positive(float), default=0.25, help="playback speed (default: 0.25)")
    p.set_defaults(func=_cmd_view)

    p = sub.add_parser("sweep", help="a parameter sweep (a sweep preset or TOML file), resumable")
    p.add_argument("sweep", help="sweep preset (speed-envelope, risk-map, ...: vphri presets) or path to a sweep .toml")
    p.add_argument("--out", help=f"output directory, new or this sweep's own to resume it (default: "
                   f"{DEFAULT_OUT}/sweeps/NAME)")
    p.add_argument("--workers", type=_positive(int), help="local processes (default: all cores)")
    p.add_argument("--scheduler", help="a dask.distributed scheduler address, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--max-runs", type=_positive(int), help="do at most this many of the missing runs")
    p.add_argument("--base", metavar="PRESET_OR_FILE",
                   help="replace the sweep's base scenario (e.g. vphri sweep risk-map --base ur5e-pick-place-B); "
                   "recorded in sweep.toml and base.toml, the default --out becomes sweeps/NAME-BASE")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("bench", help="the full loop's cost against raw MuJoCo on the same model and contacts")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--rounds", type=_positive(int), default=7, help="rounds per figure (default: 7)")
    p.add_argument("--robot", default="ur3", help="benchmark this robot's collision presets (default: ur3, "
                   "the paper's paper-A/B; others: <robot>-A/B, see `vphri robots`)")
    p.add_argument("--parallel-runs", type=int, default=8, help="runs for the parallel speed-up, 0 to skip (default 8)")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("frame", help="render a still frame: a scenario's start pose and wall, or a model's home pose")
    p.add_argument("scenario", nargs="?", help="preset name or .toml file: its start pose with its wall, to check "
                   "the wall placement before a run (default: the bundled scene's home pose)")
    p.add_argument("--model", help="without a scenario: bundled model name or .xml path (default: scene)")
    p.add_argument("--camera", default="overview", help="camera name (default: overview)")
    p.add_argument("--width", type=_positive(int), default=1280)
    p.add_argument("--height", type=_positive(int), default=720)
    p.add_argument("--out", default=str(DEFAULT_OUT / "frame.png"),
                   help=f"output PNG (default: {DEFAULT_OUT / 'frame.png'})")
    p.add_argument("--overwrite", action="store_true", help="replace an existing PNG (only one vphri wrote)")
    p.set_defaults(func=_cmd_frame)
    return parser


def _log_to_stderr() -> None:
    """The library's warnings (a forced check, a coarse timestep) as 'vphri: warning: ...' lines."""
    import logging

    class _Stderr(logging.Handler):  # writes to the sys.stderr of the moment (a test may replace it)
        def emit(self, record):
            sys.stderr.write(f"vphri: warning: {self.format(record)}\n")

    logger = logging.getLogger("vphri_mj")
    if not any(isinstance(h, _Stderr) or type(h).__name__ == "_Stderr" for h in logger.handlers):
        logger.addHandler(_Stderr(logging.WARNING))
        logger.propagate = False


def main(argv: list[str] | None = None) -> int:
    try:  # Ctrl-C before the command runs (while the arguments are parsed): a clean 130, no traceback
        return _main(argv)
    except KeyboardInterrupt:
        print("vphri: interrupted; no partial output was left behind", file=sys.stderr)
        _ignore_further_interrupts()
        return 130


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    _log_to_stderr()
    from . import provenance

    provenance.set_command(["vphri", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except SimulationError as exc:
        print(f"vphri: simulation failed: {exc}", file=sys.stderr)
        return 3
    except (ConfigError, RenderError, VphriError) as exc:
        print(f"vphri: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vphri: interrupted; no partial output was left behind", file=sys.stderr)
        _ignore_further_interrupts()
        return 130
    except BrokenPipeError:  # `vphri robots | head`: the reader is gone; not an error of ours
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that flushing stdout at exit does not raise again
        return 0


def _ignore_further_interrupts() -> None:
    """The command is ending with 130: a second Ctrl-C (``timeout -s INT`` signals the process, then
    its group; users press twice) must not turn that exit into a death by SIGINT during shutdown."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


if __name__ == "__main__":
    raise SystemExit(main())

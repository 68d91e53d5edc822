"""The `vphri` command line.

  vphri reproduce [--out DIR] [--no-video]    the paper's case A vs B: figures, video, summary
  vphri run SCENARIO [--out DIR] [--set K=V]  one scenario (a preset name or a TOML file)
            [--video] [--force] [--strict]
  vphri presets                               list the presets
  vphri preset NAME                           print a preset as an editable TOML file
  vphri preset --robot my_arm/scene.xml       a starting scenario for your robot's MJCF
  vphri view SCENARIO                         replay a run in MuJoCo's interactive viewer
  vphri sweep SWEEP [--scheduler ADDRESS]     a resumable parameter sweep, ISO/TS 15066 envelope, risk map
            [--base PRESET_OR_FILE]
  vphri assess SCENARIO --out DIR            the highest safe speed of every task segment, and a report
            [--workers N] [--scheduler ADDRESS]
  vphri bench [--json]                        the loop's cost against raw MuJoCo
  vphri frame [SCENARIO] [--overwrite]        a still frame: a scenario's start pose with its wall

Outputs replace only what vphri wrote (--overwrite, a manifest in each directory); every run
directory holds scenario.toml (the resolved scenario) and run.json (what produced it).
Exit codes: 0 success; 1 `vphri run --strict`: the run is OVER the limits or invalid; 2 bad input (no
traceback); 3 a simulation that failed; 130 interrupted (Ctrl-C), no partial output left behind.
"""

from __future__ import annotations

import argparse
import sys

from ..core.errors import ConfigError, RenderError, SimulationError, VphriError
from .assess import add_parser as _add_assess
from .common import CAMERAS, DEFAULT_OUT, ignore_further_interrupts, positive
from .lists import cmd_bench, cmd_preset, cmd_presets, cmd_robots, cmd_sweep
from .run import cmd_reproduce, cmd_run
from .scene import cmd_frame, cmd_view


def _video_options(p, width=640, height=360):
    p.add_argument("--camera", default="overview",
                   help=f"camera name: {', '.join(CAMERAS)} (the bundled scenes' cameras), a camera of your scene, or "
                        "free (MuJoCo's free camera, the whole model in view; what a scene without an overview camera "
                        "is rendered from); default: overview")
    p.add_argument("--fps", type=positive(float), default=25.0, help="video frames per second (default: 25)")
    p.add_argument("--speed", type=positive(float), default=0.25,
                   help="playback speed, 1 = real time (default: 0.25, slow motion)")
    p.add_argument("--width", type=positive(int), default=width, help=f"frame width per case (default: {width})")
    p.add_argument("--height", type=positive(int), default=height, help=f"frame height (default: {height})")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vphri", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("reproduce", help="the paper's case A vs B: figures, video, summary")
    p.add_argument("--out", help=f"output directory (default: {DEFAULT_OUT / 'reproduce'})")
    p.add_argument("--no-video", action="store_true", help="skip compare.mp4")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    _video_options(p)
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("run", help="run one scenario (a preset name or a TOML file) or a robot program (.script)")
    p.add_argument("scenario", help="preset name (see 'vphri presets'), path to a .toml file, or a URScript program "
                                    "(.script) run alone: on --robot from its home keyframe, case B, its bundled "
                                    "scene with no body part or wall (free motion), every other value the "
                                    "scenario's default (a scenario file's [task] program = \"x.script\" adds "
                                    "body parts)")
    p.add_argument("--robot", help="with a .script: the robot that runs it (a name of 'vphri robots' or an MJCF "
                                   "file; default: ur3)")
    p.add_argument("--out", help=f"output directory (default: {DEFAULT_OUT}/NAME: the preset's name, or the "
                                 "scenario file's name without .toml or .script)")
    p.add_argument("--video", action="store_true", help="also render video.mp4")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    p.add_argument("--force", action="store_true",
                   help="run even if the checks refuse the scenario (unstable timestep, robot starting inside the "
                        "wall); what was overridden is printed and recorded in summary.json and run.json")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override one value (dotted key as `vphri preset` prints it, value as TOML: 0.5, [1, 2], "
                        "true, \"text\" or a bare word; an array of tables whole: cover=[{...}], surface=[...], "
                        "body=[...]; one of its tables' keys: body.NAME.KEY, cover.N.KEY, surface.N.KEY); "
                        "repeatable, recorded in scenario.toml")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 when the run is OVER the ISO/TS 15066 limits or invalid (no verdict), for a CI job "
                        "to gate on; the outputs are written all the same")
    _video_options(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("presets", help="list the presets")
    p.set_defaults(func=cmd_presets)

    p = sub.add_parser("robots", help="list the robots a scenario can choose ([robot] model = NAME)")
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser("preset", help="print a preset or a built-in sweep as TOML (or a robot's starting scenario, "
                                      "derived values)")
    p.add_argument("name", nargs="?", help="a scenario preset, a built-in sweep or a robot of `vphri robots`")
    p.add_argument("--robot", metavar="MODEL", help="instead: a starting scenario for this robot, a name of `vphri "
                   "robots` or your MJCF scene file (my_arm/scene.xml): case B, a base turn from the model's home "
                   "pose, every derived value written out")
    p.set_defaults(func=cmd_preset)

    p = sub.add_parser("view", help="replay a scenario in the interactive viewer (needs a display)")
    p.add_argument("scenario")
    p.add_argument("--speed", type=positive(float), default=0.25, help="playback speed (default: 0.25)")
    p.set_defaults(func=cmd_view)

    p = sub.add_parser("sweep", help="a parameter sweep (a sweep preset or TOML file), resumable")
    p.add_argument("sweep", help="sweep preset (speed-envelope, risk-map, ...: vphri presets) or path to a sweep .toml")
    p.add_argument("--out", help=f"output directory, new or this sweep's own to resume it (default: "
                   f"{DEFAULT_OUT}/sweeps/NAME)")
    p.add_argument("--workers", type=positive(int), help="local processes (default: all cores)")
    p.add_argument("--scheduler", help="a dask.distributed scheduler address, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--max-runs", type=positive(int), help="do at most this many of the missing runs")
    p.add_argument("--full-runs", action="store_true", help="simulate every run from t = 0 (default: runs that differ "
                   "only in where their body part is share their free motion up to its possible first contact; "
                   "the table is the same)")
    p.add_argument("--base", metavar="PRESET_OR_FILE",
                   help="replace the sweep's base scenario (e.g. vphri sweep risk-map --base ur5e-pick-place-B); "
                   "recorded in sweep.toml and base.toml, the default --out becomes sweeps/NAME-BASE")
    p.set_defaults(func=cmd_sweep)

    _add_assess(sub, positive)

    p = sub.add_parser("bench", help="the full loop's cost against raw MuJoCo on the same model and contacts")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--rounds", type=positive(int), default=7, help="rounds per figure (default: 7)")
    p.add_argument("--robot", default="ur3", help="benchmark this robot's collision presets (default: ur3, "
                   "the paper's paper-A/B; others: <robot>-A/B, see `vphri robots`)")
    p.add_argument("--parallel-runs", type=int, default=8, help="runs for the parallel speed-up, 0 to skip (default 8)")
    p.add_argument("--sweep", metavar="SWEEP", help="instead: time this sweep (a preset such as risk-map, or a file) "
                   "with shared free motion and with --full-runs, in one process")
    p.add_argument("--groups", type=positive(int), help="with --sweep: only this many of its groups of shared free "
                   "motion, drawn with a fixed seed (default: all)")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("frame", help="render a still frame: a scenario's start pose and wall, or a model's home pose")
    p.add_argument("scenario", nargs="?", help="preset name or .toml file: its start pose with its wall, to check "
                   "the wall placement before a run (default: the bundled scene's home pose)")
    p.add_argument("--model", help="without a scenario: bundled model name or .xml path (default: scene)")
    p.add_argument("--camera", default="overview", help="camera name, or free (MuJoCo's free camera); default: "
                   "overview (the free camera on a scene without an overview camera)")
    p.add_argument("--width", type=positive(int), default=1280)
    p.add_argument("--height", type=positive(int), default=720)
    p.add_argument("--out", default=str(DEFAULT_OUT / "frame.png"),
                   help=f"output PNG (default: {DEFAULT_OUT / 'frame.png'})")
    p.add_argument("--overwrite", action="store_true", help="replace an existing PNG (only one vphri wrote)")
    p.set_defaults(func=cmd_frame)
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
        ignore_further_interrupts()  # first: a SIGINT pending or arriving now must not turn the 130 into -2
        print("vphri: interrupted; no partial output was left behind", file=sys.stderr)
        return 130


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    _log_to_stderr()
    from ..core import provenance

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
        ignore_further_interrupts()  # first: a SIGINT pending or arriving now must not turn the 130 into -2
        print("vphri: interrupted; no partial output was left behind", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `vphri robots | head`: the reader is gone; not an error of ours
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that flushing stdout at exit does not raise again
        return 0


if __name__ == "__main__":
    raise SystemExit(main())

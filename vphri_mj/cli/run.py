"""The commands that run: ``vphri reproduce`` (the paper's case A against B) and ``vphri run`` (any scenario),
with the run's summary printed.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..core.errors import ConfigError, SimulationError
from ..core.parallel import hold_sigint
from .common import DEFAULT_OUT

if TYPE_CHECKING:
    from ..analysis.summary import Summary


def cmd_reproduce(args) -> int:
    with hold_sigint():  # a Ctrl-C while it loads (C extensions: matplotlib) is a clean 130, not an ImportError
        from ..studies.reproduce import reproduce

    out = Path(args.out) if args.out else DEFAULT_OUT / "reproduce"
    if not args.no_video:
        from ..scenario.presets import preset

        _check_camera(preset("paper-A"), args.camera)
    reproduce(out, video=not args.no_video, camera=args.camera, fps=args.fps, speed=args.speed,
              width=args.width, height=args.height, overwrite=args.overwrite)
    return 0


def _output_for(args, cfg) -> Path:
    """--out, or vphri-out/NAME: a preset's name, or a scenario file's own name (mine.toml -> mine)."""
    from ..core.outputs import inside, safe_name
    from ..scenario.toml import is_file_spec

    if args.out:
        return Path(args.out)
    if is_file_spec(args.scenario):
        name = safe_name(f"{args.scenario}: the default output directory is named after the file, and "
                         f"{Path(args.scenario).stem!r}", Path(args.scenario).stem)
    elif str(args.scenario).endswith(".script"):
        name = cfg.name
    else:
        name = cfg.name
    out = DEFAULT_OUT / name
    inside(DEFAULT_OUT, out)
    return out


def _check_camera(cfg, camera: str) -> None:
    """Refuse an unknown camera before anything is simulated (the scenario's own model decides; the default camera
    on a scene without it is MuJoCo's free camera: report.render.camera_id)."""
    from ..report.render import camera_id
    from ..robots.assets import load_model

    camera_id(load_model(cfg.model), camera)


def _fmt_value(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if v is None:
        return "n/a"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt_value(x) for x in v) or "none"
    return str(v)


def print_run_summary(cfg, s: Summary, out: Path, files: str) -> None:
    """The lines `vphri run` prints: the headline metrics, in words where a quantity does not exist."""
    print(f"{cfg.name} (case {cfg.case}):")
    if s.first_contact_time_s is None:
        parts = [name for name, _ in cfg.body_parts]
        print("  no wall (free motion)" if not parts else "  no contact: the arm never touched the wall"
              if parts == ["wall"] else "  no contact: the arm never touched a body part")
        keys = ("peak_joint_speed_rad_s", "free_motion_margin")
    else:
        keys = ("peak_contact_force_N", "final_contact_force_N", "first_contact_time_s", "max_penetration_m",
                "impact_peak_force_N", "tcp_speed_at_contact_mm_s")
    for k in keys:
        print(f"  {k:32s} {_fmt_value(s.get(k))}")
    if s.first_contact_time_s is not None:
        t_det = s.detection_time_s
        print(f"  {'detection_time_s':32s} " + ("no detection (the trajectory never froze)" if t_det is None
                                                else _fmt_value(t_det)))
    parts = s.body_parts
    # an invalid run's numbers are printed (to see why), never as what a person or a device would meet
    unmeasured = "" if s.valid else " [an invalid run: not a measurement, no verdict]"
    for p in parts:
        if not p.episodes and len(parts) == 1:
            continue
        within = {True: "within", False: "OVER", None: "no verdict"}[p.within_limits]
        if not p.episodes:  # only the arm's contacts are judged, not a load another part passes on
            print(f"  body part {p.name!r} ({p.body_region}, {p.mount}): no contact with the arm (a load "
                  "another body part passes on to it is not judged)")
            continue
        speed = p.approach_speed_m_s
        at = "" if speed is None else f" at the first touch's normal speed {1000 * speed:.4g} mm/s"
        print(f"  body part {p.name!r} ({p.body_region}, {p.mount}): {len(p.episodes)} contact(s), "
              f"impact peak {_fmt_value(p.impact_peak_force_N)} N (closed form "
              f"{_fmt_value(p.closed_form_peak_N)} N{at}), peak {_fmt_value(p.peak_contact_force_N)} N, final "
              f"{_fmt_value(p.final_contact_force_N)} N: {within}")
        for i, e in enumerate(p.episodes):
            judged = "" if e.within is None else "within" if e.within else "OVER"
            print(f"    contact {i + 1}: {e.start_s:.3f}-{e.end_s:.3f} s, {e.kind}, peak "
                  f"{e.peak_force_N:.4g} N against {e.limit_N:.4g} N"
                  + (f" (first 0.5 s: {e.transient_peak_N:.4g} N against {e.transient_limit_N:.4g} N)"
                     if e.kind == "quasi-static" else "") + (f": {judged}" if judged else ""))
            if e.contact_permitted is False:  # a free skull or face (human.iso.forbidden)
                print(f"      {e.reason}")
            if e.has("peak_pressure_N_per_cm2"):
                first = (f" (first 0.5 s: {e.transient_peak_pressure_N_per_cm2:.4g} N/cm^2 against "
                         f"{e.transient_pressure_limit_N_per_cm2:.4g} N/cm^2)"
                         if e.kind == "quasi-static" else "")
                print(f"      pressure {e.peak_pressure_N_per_cm2:.4g} N/cm^2 against "
                      f"{e.pressure_limit_N_per_cm2:.4g} N/cm^2{first}; governed by {e.governing_limit}")
        if p.contact_model:
            print(f"    peak pressure {p.peak_pressure_N_per_cm2:.4g} N/cm^2 over {p.contact_area_cm2:.3g} cm^2 "
                  f"({p.contact_model} on {p.contact_surface}); limits "
                  f"{p.pressure_limit_transient_N_per_cm2:.4g} transient, "
                  f"{p.pressure_limit_quasi_static_N_per_cm2:.4g} quasi-static N/cm^2{unmeasured}")
        if p.has("device_peak_force_N"):
            print(f"    the measuring device reads {p.device_peak_force_N:.4g} N at its peak, "
                  f"{p.device_peak_pressure_N_per_cm2:.3g} N/cm^2 over its {p.device_pad_area_cm2:.3g} cm^2 pad "
                  f"(spring {p.device_spring_rate_N_per_mm:.4g} N/mm behind a Shore A {p.device_pad_shore_a:g} "
                  f"pad of {p.device_pad_stiffness_N_per_mm:.4g} N/mm, moving mass "
                  f"{p.device_moving_mass_kg:g} kg){unmeasured}")
    if s.has("safety_stops"):  # the robot's safety system is on ([safety])
        from ..analysis.safety import describe

        print(f"  {'safety stop':32s} {describe(s) or 'none: no safety limit passed'}")
    print(f"  {'verdict':32s} {s.verdict}")
    print(f"wrote {out}/ ({files})")


def cmd_run(args) -> int:
    import json

    with hold_sigint():  # a Ctrl-C while they load (C extensions: matplotlib) is a clean 130, not an ImportError
        from ..core.outputs import atomic_write_text, staged_directory
        from ..scenario.resolve import load_resolved
        from ..scenario.toml import parse_set
        from ..studies.reproduce import run_with_progress

    if str(args.scenario).endswith(".script"):  # a robot program alone
        from ..scenario.program import program_scenario
        from ..scenario.resolve import resolve

        cfg = resolve(program_scenario(args.scenario, args.robot, parse_set(args.set))).config
    elif getattr(args, "robot", None):
        raise ConfigError(f"--robot {args.robot}: only with a robot program (.script); a scenario names its robot "
                          f"in [robot] model (or --set robot.model={args.robot})")
    else:
        cfg = load_resolved(args.scenario, parse_set(args.set)).config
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
                from ..core.progress import Progress
                from ..report.video import case_frames, frame_times, write_video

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
    s = result.summary_record
    if not s.valid:
        print(f"vphri: warning: {s.verdict}", file=sys.stderr)
    print_run_summary(cfg, s, out, "timeseries.csv, summary.json, scenario.toml, run.json"
                      + (", video.mp4" if args.video else ""))
    return strict_code(args, s)


#: `vphri run --strict`'s exit code for a run OVER the limits or invalid (its outputs written all the same).
STRICT_FAILED = 1


def strict_code(args, s: Summary) -> int:
    """0, or with --strict STRICT_FAILED when the run is OVER the limits (within_limits false) or invalid (no
    verdict): a CI job gates on the verdict. A run within the limits, also one without contact, is 0."""
    if not getattr(args, "strict", False) or (s.valid and s.within_limits is not False):
        return 0
    why = "OVER the limits" if s.valid else "invalid (no verdict)"
    print(f"vphri: --strict: the run is {why}: exit {STRICT_FAILED}", file=sys.stderr)
    return STRICT_FAILED


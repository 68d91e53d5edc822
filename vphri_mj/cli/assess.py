"""``vphri assess SCENARIO --out DIR``: the highest safe speed of every task segment, in every case,
the recommended scenario re-run, and a report (vphri_mj.studies.assess)."""

from __future__ import annotations

import sys

from ..core.parallel import hold_sigint


def _cmd_assess(args) -> int:
    with hold_sigint():  # a Ctrl-C while they load (C extensions: matplotlib) is a clean 130, not an ImportError
        from ..scenario.fields import CASES
        from ..scenario.resolve import load_resolved
        from ..studies.assess.write import write_assessment

    cfg = load_resolved(args.scenario).config
    cases = tuple(args.cases.split(",")) if args.cases else CASES

    def progress(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    out, doc, _ = write_assessment(cfg, args.out, cases=cases, workers=args.workers, scheduler=args.scheduler,
                                   lo=args.lo, hi=args.hi, tol=args.tol, overwrite=args.overwrite,
                                   progress=None if args.quiet else progress)
    print(f"{cfg.name}: {doc['runs']} runs in {doc['wall_time_s']:.0f} s (a search is at most "
          f"{doc['search']['per_search_at_most']} runs; a grid of the same resolution "
          f"{doc['search']['grid_of_same_resolution']})")
    for seg in doc["segments"]:
        rec = seg["recommended_scale"]
        if rec is not None:
            said = f"{rec:.3g} ({seg['recommended_tcp_speed_mm_s']:.0f} mm/s peak TCP)"
        else:
            said = f"none: {seg['note']}"
        mv = seg.get("move")  # a program's segment is a move: its v in the program's unit
        if mv is not None:
            v = (f"{mv['recommended_v']:.3g} {mv['unit']} ({seg['recommended_tcp_speed_mm_s']:.0f} mm/s peak TCP)"
                 if rec is not None else f"none: {seg['note']}")
            print(f"  {mv['name']}: v = {mv['program_v']:g} {mv['unit']}, recommended {v}")
        else:
            print(f"  segment {seg['segment']}: scenario {seg['scenario_scale']:.3g}, recommended {said}")
    gen = doc.get("generated_parts")
    if gen:
        print(f"  body parts: none in the scenario, {gen['count']} generated ({len(gen['regions'])} regions x "
              f"{len(gen['mounts'])} mounts x {len(gen['positions'])} positions along the task), one run each")
    ct = doc["cycle_time_s"]
    print(f"  cycle time: {ct['scenario']:.2f} s at the scenario's speeds, "
          + (f"{ct['recommended']:.2f} s recommended" if ct["recommended"] is not None else ct["why_none"]))
    for w in doc["warnings"]:
        print(f"  warning ({w['runs']} runs): {w['message']}", file=sys.stderr)
    for case, v in doc["recommended_run"].items():
        print(f"  recommended.toml, case {case}: {v['verdict']}")
    script = doc.get("recommended_script_run") or {}
    for case, v in script.items():
        print(f"  recommended.script as written, case {case}: {v['verdict']}")
    print(f"wrote {out}/ (assessment.json, segment_speeds.csv, "
          + ("parts.csv, " if doc.get("generated_parts") else "") + "recommended.toml, "
          + ("recommended.script, " if script else "") + "run.json, report.html, report.md)")
    return 0 if all(v["safe"] for v in (*doc["recommended_run"].values(), *script.values())) else 1


def add_parser(sub, positive) -> None:
    from ..studies.assess.assess import HI, LO, TOL

    p = sub.add_parser("assess", help="the highest safe speed of every task segment, and a report")
    p.add_argument("scenario", help="a preset name or a scenario TOML file with a [task] and its body parts "
                                    "(without any: every Annex A region, both mounts, at the risk map's positions "
                                    "along the task)")
    p.add_argument("--out", required=True, help="output directory (new, or one assess wrote with --overwrite)")
    p.add_argument("--workers", type=positive(int), default=1, help="local processes (default: 1)")
    p.add_argument("--scheduler", help="a dask.distributed scheduler address, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--cases", help=f"comma-separated cases (default: all, {','.join(('A', 'B', 'B-physical'))})")
    p.add_argument("--lo", type=float, default=LO, help=f"lowest scale of the bracket (default {LO})")
    p.add_argument("--hi", type=float, default=HI, help=f"highest scale of the bracket (default {HI})")
    p.add_argument("--tol", type=float, default=TOL, help=f"the search's tolerance (default {TOL})")
    p.add_argument("--overwrite", action="store_true", help="replace --out if assess wrote it")
    p.add_argument("--quiet", action="store_true", help="no line per run on stderr")
    p.set_defaults(func=_cmd_assess)

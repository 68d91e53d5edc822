"""A program task's assessed segments are its moves (robots.program.recommend): segment i is move i's window of
the program as written (``moves``: task.segment_speed_scales unset), searched by its factor on the move's v and
a (task.segment_speed_scales, in (0, 1]: 1 is the program's own speed; task.speed_scale left at its default),
judged on the contact episodes that begin between its start and the next move's (a blended move's window
overlaps the next one's: the episode belongs to the move that started last), with the TCP's peak speed (the
program's set_tcp, as the run's summary reports it).

``script_text`` writes recommended.script from an assessment: the input program with each recommended move's v
and a times its factor (rounded down, robots.program.recommend), the line ending with the old values and why; a
move with no recommendation (not exercised, not reached, no safe speed) keeps its v and a, its line ending with a
comment saying so; every other line byte-identical. ``script_config`` is the scenario running that script (its
re-run in every case, assess.assess; recommended.toml points at it).
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

from ...core.errors import ConfigError
from ...report.document import Table, fixed
from ...robots.motion import program_outline
from ...robots.program.recommend import recommended_script, round_down, segment_move
from ...scenario.resolve import resolve
from ...scenario.toml import scenario_from_dict
from ...scenario.write import flatten, unflatten

#: What a program's scale is (assessment.json's "search", the report).
SCALE = ("factor on each move's v and a (task.segment_speed_scales), per move: 1 is the program's own speed, and "
         "a move's safe v is its v times its highest safe factor")
#: The columns segment_speeds.csv adds for a program, after CSV_COLUMNS (write.py): the move, v's unit, the
#: program's v, the highest safe v in the case (v x its highest safe factor) and the recommended v (rounded down).
CSV_COLUMNS = ("line", "kind", "move", "unit", "program_v", "highest_safe_v", "recommended_v")
#: The file a program's recommendation is written to, beside recommended.toml (which runs it).
SCRIPT = "recommended.script"


def is_program(cfg) -> bool:
    """Whether a scenario's task is a robot program (task.program)."""
    return getattr(getattr(cfg, "task", None), "program", None) is not None


def moves(cfg):
    """The outline of the planned program of a scenario as written (its segment_speed_scales unset; run time,
    windows, last sample: robots.program.task.Outline): the moves whose windows are the segments; None for any
    other scenario."""
    if not is_program(cfg):
        return None
    return program_outline(dataclasses.replace(cfg, task=dataclasses.replace(cfg.task, segment_speed_scales=None)))


def move_spans(cfg) -> list[tuple[str, float, float]] | None:
    """Per move of a program scenario (each an assessed segment): (its name, "line 8, movel to place", its start,
    its motion's duration [s]); None for a waypoint task."""
    traj = moves(cfg)
    if traj is None:
        return None
    return [(w.name, float(w.start), float(w.end - w.start)) for w in traj.windows]


def windows(traj) -> list[tuple[float, float, float]]:
    """Per move of a planned program: (start, end of its motion, the next move's start; the last to infinity)
    [s], records.Window on the program's time (a program's interpolation time)."""
    ws = traj.windows
    return [(float(w.start), float(w.end), float(ws[i + 1].start) if i + 1 < len(ws) else float("inf"))
            for i, w in enumerate(ws)]


def tcp_peaks_mm_s(cfg) -> list[float]:
    """Each move's peak TCP speed over its motion [mm/s] of a program scenario as resolved, as planned
    (robots.program.task.tcp_peaks_mm_s: its TCP path, central differences at the control step)."""
    return list(program_outline(cfg).tcp_peaks_mm_s)


def check_moves(cfg) -> None:
    """A program assess can recommend for: no move timed by t (t has priority over v and a, URScript manual:
    its recommendation would be a longer t, which recommended.script does not write)."""
    traj = moves(cfg)
    if traj is None:
        return
    timed = [w for w in traj.windows if w.t > 0]
    if timed:
        raise ConfigError(f"assess: task.program {Path(cfg.task.program).name}: "
                          + "; ".join(f"{w.name} has t = {w.t:g} s" for w in timed)
                          + ": t sets a move's duration over its v and a, and assess searches and recommends a "
                            "move's v and a; give those moves v and a instead of t")


def move_cells(traj, i: int, scale: float | None) -> list:
    """segment_speed_scales.csv's CSV_COLUMNS of segment i at the factor `scale` (None: no safe v)."""
    w = segment_move(traj, i)
    return [w.line, w.kind, w.name, w.unit, w.v, None if scale is None else w.v * scale,
            None if scale is None else (w.v if scale == 1 else round_down(w.v * scale))]


def _why(seg) -> str:
    """Why a segment has its recommendation: the case whose highest safe factor it is, and what bounds it."""
    safe = [cs for cs in seg.cases if cs.decided.search.safe_scale is not None]
    cs = min(safe, key=lambda c: c.decided.search.safe_scale)
    b = cs.decided.search.result.bound
    return f"the highest safe in case {cs.case}" + (" (the bracket's top)" if b is None else _bound(b))


def _bound(b) -> str:
    """" (x0.8 unsafe: <the reason's first clause, at most 120 characters>)" of a search's bound (None: "")."""
    if b is None:
        return ""
    return f" (x{b.scale:.3g} {b.outcome.verdict.value}: {b.outcome.reason.split('; ')[0][:120]})"


def _unassessed(seg, lo: float, hi: float) -> str:
    if seg.status == "none-safe":
        bad = [cs for cs in seg.cases if cs.decided.search.status == "none-safe"]
        said = "; ".join(f"case {cs.case}" + _bound(cs.decided.search.result.bound) for cs in bad)
        return f"NOT SAFE: no safe speed in [x{lo:g}, x{hi:g}] of it in {said or 'some case'}; v and a kept"
    return "not assessed: " + ("reached in no case" if "not reached" in seg.note else
                               "no body part touched in this move in any case") + "; v and a kept"


def script_text(a) -> str:
    """recommended.script of a program's assessment (module docstring)."""
    traj = moves(a.config)
    text = Path(a.config.task.program).read_text()
    scales, notes = {}, {}
    for seg in a.segments:
        if seg.recommended_scale is None:
            notes[seg.index] = _unassessed(seg, a.lo, a.hi)
        elif seg.recommended_scale < 1:
            scales[seg.index] = (float(seg.recommended_scale), _why(seg))
    return annotate(recommended_script(text, traj, scales), traj, notes)


def annotate(text: str, traj, notes: dict) -> str:
    """`text` with the line of each move i of `notes` ({segment index: words}) ending with a comment
    "# vphri: <words>" (after its own comment, if any), its code and every other line unchanged."""
    lines = text.splitlines(keepends=True)
    for i, words in sorted(notes.items()):
        w = segment_move(traj, i)
        raw = lines[w.line - 1]
        body = raw.rstrip("\r\n")
        lines[w.line - 1] = body + ("; " if "#" in body else "  # ") + f"vphri: {words}" + raw[len(body):]
    return "".join(lines)


def script_config(cfg, path: str | Path):
    """The resolved scenario `cfg` running the program at `path` (recommended.script) at its own speeds."""
    flat = flatten(cfg)
    flat.pop("duration", None)
    flat.update({"task.program": str(path), "task.segment_speed_scales": None})
    return resolve(scenario_from_dict(unflatten(flat))).config


def script_runs(a, rerun, runner, t0: float):
    """A program's assessment `a` with its recommended.script (``script_text``) and that script's re-run in every
    case, ``rerun(scenario)`` (assess.final_runs of the scenario running it at its own speeds), from a temporary
    copy: its rounded-down v and a are what a robot would run, not the factors searched."""
    text = script_text(a)
    with tempfile.TemporaryDirectory(prefix="vphri-assess-") as tmp:
        path = Path(tmp) / SCRIPT
        path.write_text(text)
        sc = script_config(a.config, path)
        runs, more = rerun(sc)
    sc = dataclasses.replace(sc, name=f"{a.config.name}-recommended", task=dataclasses.replace(sc.task, program=SCRIPT))
    return dataclasses.replace(a, script=text, script_runs=runs, script_config=sc,
                               runs_in_process=a.runs_in_process + more,
                               runs=runner.count, wall_time_s=time.perf_counter() - t0)


def program_task(a) -> str | None:
    """The report's "task" line of a program (None for waypoints)."""
    if a.script is None:
        return None
    return f"the program {Path(a.config.task.program).name}: {len(a.segments)} moves, each an assessed segment"


def move_tables(a) -> tuple:
    """The report's per-move tables of a program (none for waypoints): per move its line, kind, the program's v,
    the recommended v (recommended.script's) in its own unit and the peak TCP speeds; per move and case the
    highest safe v (not exercised: none)."""
    if a.script is None:
        return ()
    traj = moves(a.config)
    rows, safe = [], []
    for seg in a.segments:
        line, kind, name, unit, v, _, rec = move_cells(traj, seg.index, seg.recommended_scale)
        rows.append((seg.index, name, kind, unit, v, rec, seg.scenario_tcp_speed_mm_s, seg.recommended_tcp_speed_mm_s,
                     seg.note or None))
        for cs in seg.cases:
            d = cs.decided
            safe.append((name, cs.case, d.search.status, unit, move_cells(traj, seg.index, d.search.safe_scale)[5],
                         d.tcp_speed_mm_s))
    return (
        Table(("segment", "move", "kind", "unit", "program v", "recommended v", "program TCP [mm/s]",
               "recommended TCP [mm/s]", "note"), tuple(rows),
              caption="The program's moves: v in the program's unit (m/s for movel and movep, rad/s for movej) as "
                      "written and as recommended.script writes it (rounded down), beside the peak TCP speed",
              formats={"program TCP [mm/s]": fixed(0), "recommended TCP [mm/s]": fixed(0)}),
        Table(("move", "case", "status", "unit", "highest safe v", "TCP [mm/s]"), tuple(safe),
              caption="Per move and case the highest safe v (the program's v times the highest safe factor; none "
                      "where the move was not exercised or not reached), with its peak TCP speed",
              formats={"TCP [mm/s]": fixed(0)}),
    )

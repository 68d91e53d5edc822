"""A finished sweep's report: plots of peak and final force against each axis, a heat map of two
axes, and, where the sweep has case, body region and speed, the ISO/TS 15066 safe-speed envelope.

Everything is from valid runs only (vphri_mj.tables, vphri_mj.validity): an invalid run is never safe or
unsafe; tables count invalid runs with their reasons, and every figure draws them as their own mark
(INVALID: an x; a hatched "invalid" cell in a heat map), never as a blank or a value.

The envelope (``envelope``: envelope.csv, envelope.json, envelope.txt, envelope.png) is per robot, case,
body region and mount: the highest safe speed (the conservative bound of vphri_mj.tables.highest_safe)
as the task's speed scale and the TCP speed at contact [mm/s] (vphri_mj.pfl: the flange's speed when
the arm met the body part, in the unit a robot's TCP speed is set in; its peak over the run beside it),
beside the ISO/TS 15066 PFL formula's speed for the same robot (its own moving mass M and payload m_L,
the table's ``robot_moving_mass_kg`` and ``payload_kg``), region and mount. With the robot as an axis
(a sweep over the base scenario), one figure compares the robots (``envelope_robots.png``) instead of
``envelope.png``. envelope.txt holds the envelope in words, a line per entry.

The force plots (``force_figure``) have a row per body region, so that regions with different limits are
never averaged together, each with the region's transient and quasi-static limits drawn.

With a position grid (an axis ``key = "wall.pos"`` with ``grid = {...}``), the report is the risk map
(vphri_mj.risk_map: ``risk_map.csv`` and ``risk_map.png``) and the force plots of the other axes.

Every axis is labelled with its scenario key and unit (the unit from the config's field comment,
as `vphri preset` prints it); every case has its vphri_mj.palette colour. Figures are drawn on
``matplotlib.figure.Figure`` with an Agg canvas (no pyplot, no global matplotlib state).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
from matplotlib.patches import Patch, Rectangle

from . import iso, palette, tables
from .figures import new_figure, save_png
from .outputs import atomic_write_text

#: Envelope bars by kind of bound: (hatch, arrow direction, words).
BOUNDS = {"at least": ("//", 1, "at least"), "between": (None, 0, ""), "none": (None, 0, "none")}
#: How an invalid run is drawn in every figure of the report: its own mark, never a blank or a value.
INVALID = {"marker": "x", "color": "0.35", "ms": 7, "mew": 1.8, "ls": "none"}
#: The ISO/TS 15066 limit lines of the force plots.
LIMIT_STYLE = {"transient": "--", "quasi-static": ":"}
INVALID_LABEL = "invalid run: no verdict (vphri_mj.validity)"


#: A table's cell as a number (NaN where it is none): the tables module's reader (one definition).
_num = tables.num


def _save(fig, path: Path) -> str:
    return str(save_png(fig, path, dpi=100))


def key_unit(key: str) -> str | None:
    """The unit of a scenario key ("wall.stiffness" -> "N/m"), from its field comment; None for a
    key without one (a category such as case or wall.body_region)."""
    from . import config as C
    from .scenario_io import SECTIONS, _field_comments

    section, _, name = key.rpartition(".")
    cls = SECTIONS.get(section) if section else C.ScenarioConfig
    if cls is None:
        return None
    found = re.search(r"\[([^\]]+)\]", _field_comments(cls).get(name, ""))
    return found.group(1) if found else None


def _axis_label(ax) -> str:
    """The axis's key (and the keys that move with it) and its unit, e.g. "trajectory.t_final
    (= duration) [s]"; a category says so."""
    label = ax.keys[0] + (f" (= {', '.join(ax.keys[1:])})" if len(ax.keys) > 1 else "")
    unit = key_unit(ax.keys[0])
    return f"{label} [{unit}]" if unit else f"{label} (category)"


def _axis_name(ax) -> str:
    return ax.keys[0] if len(ax.keys) == 1 else "+".join(ax.keys)


def _axis_value(row, ax):
    return row.get(ax.keys[0], "")


def _tick(v) -> str:
    x = _num(v)
    return f"{x:g}" if math.isfinite(x) else str(v)


def _mm(v) -> str:
    return f"{v:.0f} mm/s" if v is not None and math.isfinite(v) else "no contact"


def base_facts(sweep) -> dict[str, dict]:
    """Per base label: its T_f [s], mount, own speed scale and robot (pfl.RobotMass), from the sweep's
    base scenarios; {} for a sweep whose bases cannot be loaded (a hand-made table)."""
    from .pfl import robot_mass
    from .sweep import base_configs

    try:
        cfgs = base_configs(sweep)
    except Exception:  # a synthetic sweep (tests, a table read on its own): the rows carry what is needed
        return {}
    out = {}
    for label, cfg in cfgs.items():
        try:
            mass = robot_mass(cfg)
        except Exception:
            mass = None
        out[label] = {"t_final": cfg.trajectory.t_final, "mount": cfg.wall.mount, "mass": mass,
                      "speed_scale": cfg.task.speed_scale if cfg.task is not None else 1.0}
    return out


def run_speed_scale(row: dict, facts: dict) -> float:
    """A run's speed scale [1]: its task.speed_scale, else its base's T_f over its T_f (1: the base's own
    motion), else 1 / T_f [1/s] where the base is not known (the order is the same)."""
    if "task.speed_scale" in row and math.isfinite(_num(row["task.speed_scale"])):
        return _num(row["task.speed_scale"])
    tf = _num(row.get("trajectory.t_final"))
    if not math.isfinite(tf) or tf <= 0:
        return facts.get(row.get("base", ""), {}).get("speed_scale", 1.0)
    base = facts.get(row.get("base", "")) or (facts.get("") if len(facts) == 1 else None)
    return round(base["t_final"] / tf, 9) if base else 1.0 / tf


def envelope(rows: list[dict], facts: dict | None = None) -> list[dict]:
    """Per (robot, case, body region, mount): the highest safe speed over valid runs only
    (vphri_mj.tables.highest_safe: every run at that speed scale or slower is valid and within both
    ISO/TS 15066 limits), as the task's speed scale and the TCP speed at contact [mm/s] (pfl: the
    flange's speed when the arm met the body part; its peak over the run beside it), and the
    formula's speed for the same robot (its moving mass M and payload m_L from the table's
    robot_moving_mass_kg and payload_kg, else from the base), region and mount (like with like:
    transient limit for a free part, quasi-static for a clamped one). A robot that two bases drive is
    told apart by base: "BASE (ROBOT)". `facts`: base_facts of the sweep."""
    facts = facts or {}
    groups: dict[tuple[str, str, str, str], list[tuple[float, dict]]] = {}
    masses: dict[str, tuple[float, float] | None] = {}
    bases: dict[str, set[str]] = {}
    for r in rows:
        bases.setdefault(r.get("robot") or "", set()).add(r.get("base") or "")
    for r in rows:
        base = facts.get(r.get("base") or "", {})
        region = r.get("wall.body_region") or r.get("body_region") or ""
        mount = r.get("wall.mount") or base.get("mount") or ""
        robot = r.get("robot") or (base["mass"].robot if base.get("mass") else "")
        if len(bases.get(r.get("robot") or "", ())) > 1:
            robot = f"{r.get('base')} ({robot})"
        m, pl = _num(r.get("robot_moving_mass_kg")), _num(r.get("payload_kg"))
        if math.isfinite(m) and math.isfinite(pl):
            masses[robot] = (m, pl)
        elif base.get("mass") and robot not in masses:
            masses[robot] = (base["mass"].moving_mass_kg, base["mass"].payload_kg)
        groups.setdefault((robot, r.get("case", ""), region, mount), []).append((run_speed_scale(r, facts), r))
    out = []
    for (robot, case, region, mount), pts in sorted(groups.items()):
        runs = [r for _, r in pts]
        valid = [r for r in runs if tables.is_valid(r)]
        tcp = {s: _num(r.get("tcp_speed_at_contact_mm_s")) for s, r in pts}

        def shown(s, tcp=tcp):
            return f"speed scale {s:g} ({_mm(tcp[s])} at contact)"

        b = tables.highest_safe(pts, shown)
        at = [_num(r.get("tcp_speed_at_contact_mm_s")) for r in b.runs]
        peaks = [_num(r.get("peak_tcp_speed_mm_s")) for r in b.runs]
        lowest_tcp = min((v for v in (_num(r.get("tcp_speed_at_contact_mm_s")) for s, r in pts if s == b.lowest)
                          if math.isfinite(v)), default=math.nan)
        if b.kind == "none":
            note = (f"none of the tested speeds (lowest {_mm(lowest_tcp)} at contact, speed scale {b.lowest:g}): "
                    + b.capped_by) if b.lowest is not None else "no runs"
        elif b.kind == "at least":
            note = "at least: every speed tried is valid and within the limits"
        else:
            note = f"below the next speed tried: {b.capped_by}"
        if b.non_monotone:
            note += "; non-monotone: a faster speed is safe again"
        mass = masses.get(robot)
        pfl = iso.pfl_speed_for_mount(region, mount or "transient", *mass) if mass and region in iso.REGIONS \
            else None
        limits = iso.REGIONS.get(region)
        out.append({"robot": robot, "robot_moving_mass_kg": mass[0] if mass else None,
                    "payload_kg": mass[1] if mass else None, "case": case, "body_region": region, "mount": mount,
                    "transient_limit_N": limits.transient_N if limits else None,
                    "quasi_static_limit_N": limits.quasi_static_N if limits else None,
                    "safe_speed_scale": b.speed, "safe_tcp_speed_mm_s": min(at) if at and b.speed is not None
                    and all(math.isfinite(v) for v in at) else None,
                    "safe_peak_tcp_speed_mm_s": max(peaks) if peaks and all(math.isfinite(v) for v in peaks)
                    else None,
                    "bound": b.kind, "capped_by": b.capped_by, "non_monotone": b.non_monotone, "note": note,
                    "lowest_tcp_speed_mm_s": lowest_tcp if math.isfinite(lowest_tcp) else None,
                    "iso_pfl_speed_m_s": pfl, "iso_pfl_speed_mm_s": None if pfl is None else 1000.0 * pfl,
                    "iso_pfl_contact": None if pfl is None else ("transient" if mount != "clamped" else "quasi-static"),
                    "runs": len(runs), "valid_runs": len(valid), "invalid_runs": len(runs) - len(valid),
                    "invalid_reason": tables.rules_text(tables.reason_rules(runs)),
                    "speeds_tried": len(pts), "distinct_speeds": len({round(s, 6) for s, _ in pts}),
                    "invalid_points": [(_num(r.get("tcp_speed_at_contact_mm_s")), tables.invalid_reason(r))
                                       for r in runs if not tables.is_valid(r)]})
    return out


#: envelope.csv's columns (envelope.json holds every key of an entry).
ENVELOPE_COLUMNS = ("robot", "robot_moving_mass_kg", "payload_kg", "case", "body_region", "mount",
                    "transient_limit_N", "quasi_static_limit_N", "safe_speed_scale", "safe_tcp_speed_mm_s",
                    "safe_peak_tcp_speed_mm_s", "iso_pfl_speed_mm_s", "iso_pfl_contact", "bound", "capped_by",
                    "non_monotone", "runs", "valid_runs", "invalid_runs", "invalid_reason", "note")


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def envelope_csv(env: list[dict]) -> str:
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(ENVELOPE_COLUMNS)
    for e in env:
        w.writerow([_cell(e[c]) for c in ENVELOPE_COLUMNS])
    return buf.getvalue()


def envelope_lines(env: list[dict]) -> list[str]:
    """The envelope in words, a line per robot, case, region and mount (what the sweep command prints)."""
    out = []
    for e in env:
        if e["bound"] == "none":
            safe = e["note"].split("; non-monotone")[0]
        else:
            safe = (f"{'at least ' if e['bound'] == 'at least' else ''}{_mm(e['safe_tcp_speed_mm_s'])} at contact "
                    f"(speed scale {e['safe_speed_scale']:g}, peak {_mm(e['safe_peak_tcp_speed_mm_s'])})")
        pfl = f"{e['iso_pfl_speed_mm_s']:.0f} mm/s" if e["iso_pfl_speed_mm_s"] is not None else \
            "unknown (no robot mass)"
        inv = f"; {e['invalid_runs']} of {e['runs']} runs invalid ({e['invalid_reason']})" if e["invalid_runs"] else ""
        cap = f"; capped by: {e['capped_by']}" if e["capped_by"] and e["bound"] != "none" else ""
        out.append(f"{e['robot'] or 'robot?'} case {e['case']} {e['body_region']} ({e['mount'] or 'mount?'}): "
                   f"highest safe TCP speed {safe}; ISO/TS 15066 PFL formula {pfl} ({e['iso_pfl_contact']}, "
                   f"M = {_cell(e['robot_moving_mass_kg'])} kg, payload {_cell(e['payload_kg'])} kg){cap}{inv}")
    return out


def report(sweep, rows: list[dict], out: Path) -> dict:
    """The report of a finished sweep (module docstring) from valid runs only (vphri_mj.tables): each
    figure draws an invalid run as its own mark (INVALID), each table counts invalid runs with their
    reasons."""
    out = Path(out)
    written: dict[str, str] = {}
    cases = sorted({r.get("case", "") for r in rows}) or [""]
    grid = any(getattr(ax, "grid", ()) for ax in sweep.axes)
    # A position grid (risk_map) is reported as the risk map, not as an axis to plot force against.
    others = [ax for ax in sweep.axes if ax.keys != ("case",) and not getattr(ax, "grid", ())]
    for ax in others:
        name = _axis_name(ax)
        written[f"force_vs_{name}"] = _save(force_figure(sweep, rows, ax, cases, len(others) > 1),
                                            out / f"force_vs_{name.replace('.', '_').replace('+', '_')}.png")
    if len(others) >= 2:
        written.update(_heatmaps(sweep, rows, cases, others, out))
    if grid:  # the map takes the envelope's place: an envelope over every position would mix places
        from . import risk_map

        written.update(risk_map.write(sweep, rows, out, _save))
    elif rows and "case" in rows[0] and any(r.get("body_region") or r.get("wall.body_region") for r in rows):
        env = envelope(rows, base_facts(sweep))
        if any(e["distinct_speeds"] > 1 for e in env):  # an envelope needs speeds to compare
            atomic_write_text(out / "envelope.csv", envelope_csv(env))
            written["envelope.csv"] = str(out / "envelope.csv")
            atomic_write_text(out / "envelope.txt", "\n".join(envelope_lines(env)) + "\n")
            written["envelope.txt"] = str(out / "envelope.txt")
            if len({e["robot"] for e in env}) > 1:
                written["envelope_robots.png"] = _save(envelope_robots_figure(env, sweep.name),
                                                       out / "envelope_robots.png")
            else:
                written["envelope.png"] = _save(envelope_figure(env, sweep.name), out / "envelope.png")
            atomic_write_text(out / "envelope.json", json.dumps(env, indent=2) + "\n")
    return written


def _region_of(r: dict) -> str:
    return r.get("body_region") or r.get("wall.body_region") or ""


def force_figure(sweep, rows: list[dict], ax, cases: list[str], averaged: bool):
    """Peak and final force against one axis: a row of two panels per body region (regions have their own
    limits: they are never averaged together), a line per case (its palette colour) through the mean of
    the valid runs at each value (over the other axes), the region's ISO/TS 15066 transient limit on
    the peak panel and its quasi-static limit on the final panel, and each invalid run as an x at
    the foot of its panel. An axis over the body region itself is one row, each region's limits a short
    line at its own tick."""
    over_region = ax.keys[0] in ("wall.body_region", "body_region")
    regions = [""] if over_region else (sorted({_region_of(r) for r in rows}) or [""])
    xs_all = [_axis_value(r, ax) for r in rows]
    numeric = all(math.isfinite(_num(x)) for x in xs_all)
    keys = sorted(set(xs_all), key=(_num if numeric else str))
    pos = {k: (_num(k) if numeric else i) for i, k in enumerate(keys)}
    fig, axes = new_figure((10, 2.9 * len(regions) + 1.3), len(regions), 2, squeeze=False)
    metrics = (("peak_contact_force_N", "peak contact force [N]", "transient"),
               ("final_contact_force_N", "final contact force [N]", "quasi-static"))
    any_invalid = False
    for i, region in enumerate(regions):
        sub = [r for r in rows if over_region or _region_of(r) == region]
        for k, (metric, label, limit_kind) in enumerate(metrics):
            a = axes[i, k]
            for case in cases:
                runs = [r for r in sub if r.get("case", "") == case and tables.is_valid(r)]
                at = [key for key in keys if any(_axis_value(r, ax) == key for r in runs)]
                ys = [float(np.mean([_num(r[metric]) for r in runs if _axis_value(r, ax) == key])) for key in at]
                a.plot([pos[x] for x in at], ys, "o-", color=palette.colour(case),
                       label=f"case {case}" if case else "all runs")
            bad = [r for r in sub if not tables.is_valid(r)]
            if bad:
                any_invalid = True
                a.plot([pos[_axis_value(r, ax)] for r in bad], [0.0] * len(bad), clip_on=False, zorder=4,
                       label=INVALID_LABEL, **INVALID)
            limit_of = (lambda g: iso.REGIONS[g].transient_N) if limit_kind == "transient" else \
                (lambda g: iso.REGIONS[g].quasi_static_N)
            if over_region:
                for key in keys:
                    if key in iso.REGIONS:
                        a.hlines(limit_of(key), pos[key] - 0.35, pos[key] + 0.35, color=palette.REFERENCE,
                                 ls=LIMIT_STYLE[limit_kind], lw=1.5,
                                 label=f"ISO/TS 15066 {limit_kind} limit of the region")
            elif region in iso.REGIONS:
                a.axhline(limit_of(region), color=palette.REFERENCE, ls=LIMIT_STYLE[limit_kind], lw=1.5,
                          label=f"ISO/TS 15066 {limit_kind} limit of the region")
            a.set_ylim(bottom=0)
            _ticks_inside(a)
            if not numeric:
                a.set_xticks(range(len(keys)), [_tick(x) for x in keys], rotation=30, fontsize=7)
            a.set_xlabel(_axis_label(ax))
            a.set_ylabel(label)
            limit = f" ({limit_kind} limit {limit_of(region):g} N)" if region in iso.REGIONS else ""
            a.set_title((f"{region}: " if region else "") + label.split(" [")[0] + limit, fontsize=9)
            a.grid(alpha=0.3)
    handles, labels = [], []
    for a in axes.ravel():
        for h, lab in zip(*a.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"sweep {sweep.name}: force against {_axis_name(ax)}, "
                 + ("mean of the valid runs over the other axes" if averaged else "valid runs")
                 + ("; x: invalid runs" if any_invalid else ""), fontsize=10)
    return fig


def _ticks_inside(ax) -> None:
    from .risk_map import _ticks_inside as inside  # one rule for the ticks of a panel with fixed limits

    inside(ax)


def _heatmaps(sweep, rows: list[dict], cases: list[str], others, out: Path) -> dict:
    """Peak force over the first two non-case axes, one map per case on one colour scale, each cell the
    mean of its valid runs over the other axes, its value written in it; a cell with invalid runs says
    how many, a cell without a valid run is hatched grey and marked "invalid" (never a blank)."""
    ax_x, ax_y = others[0], others[1]
    written = {}
    grids = {}
    for case in cases:
        sub = [r for r in rows if r.get("case", "") == case]
        xs = sorted({_axis_value(r, ax_x) for r in sub}, key=lambda v: (_num(v), v))
        ys = sorted({_axis_value(r, ax_y) for r in sub}, key=lambda v: (_num(v), v))
        cells: dict[tuple[int, int], list[float]] = {}
        bad: dict[tuple[int, int], int] = {}
        for r in sub:
            ij = (ys.index(_axis_value(r, ax_y)), xs.index(_axis_value(r, ax_x)))
            if tables.is_valid(r):
                cells.setdefault(ij, []).append(_num(r["peak_contact_force_N"]))
            else:
                bad[ij] = bad.get(ij, 0) + 1
        grid = np.full((len(ys), len(xs)), np.nan)
        for (i, j), values in cells.items():
            grid[i, j] = float(np.mean(values))
        grids[case] = (xs, ys, grid, bad)
    finite = np.concatenate([g[np.isfinite(g)] for _, _, g, _ in grids.values()] or [np.zeros(0)])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    averaged = len(others) > 2
    for case, (xs, ys, grid, bad) in grids.items():
        fig, axh = new_figure((7.5, 5.3))
        im = axh.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=vmin, vmax=vmax)
        for i in range(grid.shape[0]):
            for j in range(grid.shape[1]):
                n_bad = bad.get((i, j), 0)
                if np.isfinite(grid[i, j]):
                    dark = (grid[i, j] - vmin) < 0.6 * (vmax - vmin)
                    axh.text(j, i, f"{grid[i, j]:.0f}" + (f"\n({n_bad} invalid)" if n_bad else ""), ha="center",
                             va="center", fontsize=8 if not n_bad else 7, color="white" if dark else "black")
                elif n_bad:
                    axh.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="0.85", edgecolor="0.35",
                                            hatch="xx", lw=0))
                    axh.text(j, i, f"invalid ({n_bad})", ha="center", va="center", fontsize=7,
                             bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0})
        axh.set_xticks(range(len(xs)), [_tick(x) for x in xs], rotation=30, fontsize=8)
        axh.set_yticks(range(len(ys)), [_tick(y) for y in ys], fontsize=8)
        axh.set_xlabel(_axis_label(ax_x))
        axh.set_ylabel(_axis_label(ax_y))
        fig.colorbar(im, ax=axh, label="peak contact force [N], valid runs" + ("\nmean over the other axes"
                     if averaged else "") + (", one scale for every case" if len(grids) > 1 else ""))
        if bad:
            fig.legend(handles=[Patch(facecolor="0.85", edgecolor="0.35", hatch="xx",
                                      label="no valid run in the cell: invalid (count), no verdict")],
                       loc="outside lower center", fontsize=8, frameon=False)
        axh.set_title(f"sweep {sweep.name}, case {case}: peak contact force [N]" if case else
                      f"sweep {sweep.name}: peak contact force [N]", fontsize=10)
        written[f"heatmap_{case}"] = _save(fig, out / f"heatmap_peak_{case or 'all'}.png")
    return written


def _slot(e: dict) -> str:
    return e["body_region"] + (f" ({e['mount']})" if e["mount"] else "")


def envelope_figure(env: list[dict], name: str):
    """The envelope of one robot as bars per body region (and mount) and case: the highest safe TCP speed
    at contact [mm/s] over valid runs; a plain bar where the next speed tried is unsafe or invalid; a
    hatched bar with an up-arrow and "at least" where every speed tried is safe (a lower bound); no bar
    and "none" where not even the slowest is; each invalid run an x at its TCP speed at contact; the
    ISO/TS 15066 PFL formula's speed (this robot's M and payload, like with like) as a black line
    across each region's group."""
    slots = sorted({_slot(e) for e in env})
    case_names = sorted({e["case"] for e in env})
    group = 0.8  # the bars of a region fill 80 % of its slot: a gap of 0.2 between regions
    width = group / max(len(case_names), 1)
    x = np.arange(len(slots))
    fig, axe = new_figure((max(9.5, 1.6 * len(slots) + 2), 5.6))
    top = _top(env)
    used: set[str] = set()
    for k, case in enumerate(case_names):
        for i, slot in enumerate(slots):
            e = next((e for e in env if e["case"] == case and _slot(e) == slot), None)
            if e is not None:
                used |= _bar(axe, e, x[i] - group / 2 + (k + 0.5) * width, width, top, 7.5)
    for i, slot in enumerate(slots):
        pfl = next((e["iso_pfl_speed_mm_s"] for e in env if _slot(e) == slot and e["iso_pfl_speed_mm_s"]), None)
        if pfl is not None:
            axe.hlines(pfl, x[i] - group / 2, x[i] + group / 2, color="k", lw=2)
    axe.set_xticks(x, slots)
    axe.set_xlim(-0.5, len(slots) - 0.5)
    axe.set_ylim(0, 1.35 * top)
    axe.set_xlabel("wall.body_region (category) and mount: ISO/TS 15066 body region, its stiffness and force limits")
    axe.set_ylabel("highest safe TCP speed at contact [mm/s]")
    axe.grid(alpha=0.3, axis="y")
    robot = env[0]["robot"] if env else ""
    handles = _legend_handles(axe, case_names, used, f"ISO/TS 15066 PFL formula speed ({_mass_words(env)})")
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=7.5, frameon=False)
    axe.set_title(f"safe-speed envelope ({name}{', ' + robot if robot else ''}): TCP speed at contact, valid runs "
                  "only", fontsize=10)
    return fig


def _mass_words(env: list[dict]) -> str:
    masses = {(e["robot_moving_mass_kg"], e["payload_kg"]) for e in env if e["robot_moving_mass_kg"] is not None}
    if len(masses) == 1:
        m, pl = masses.pop()
        return f"M = {m:.2f} kg, payload {pl:g} kg; transient limit free, quasi-static clamped"
    return "each robot's M and payload; transient limit free, quasi-static clamped"


def _top(env: list[dict]) -> float:
    values = [e["safe_tcp_speed_mm_s"] or 0 for e in env] + [e["iso_pfl_speed_mm_s"] or 0 for e in env]
    values += [v for e in env for v, _ in e["invalid_points"] if math.isfinite(v)]
    values += [e["lowest_tcp_speed_mm_s"] or 0 for e in env]
    return max(values + [1.0])


def _bar(axe, e: dict, xc: float, width: float, top: float, fontsize: float) -> set[str]:
    """One envelope entry at xc in its case's colour (BOUNDS: hatch, arrow, words), its invalid runs as
    INVALID marks; returns the kinds drawn (for the legend)."""
    colour = palette.colour(e["case"])
    v = e["safe_tcp_speed_mm_s"]
    kind = e["bound"]
    hatch, direction, words = BOUNDS[kind]
    drawn = {kind}
    if kind == "none":
        low = e["lowest_tcp_speed_mm_s"]
        if low is not None:  # where the slowest tried was: not safe
            axe.plot(xc, low, marker="v", color=colour, ms=7, ls="none")
        text = "none" + (f" (lowest {low:.0f})" if low is not None else "")
    else:
        v = v or 0.0
        axe.bar(xc, v, width * 0.92, color=colour, alpha=0.45 if hatch else 1.0, hatch=hatch, edgecolor=colour,
                lw=1.2)
        if direction:  # the arrow above a lower bound
            axe.annotate("", xy=(xc, v + 0.12 * top), xytext=(xc, v),
                         arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.4})
        text = f"{words} {v:.0f}".strip()
    for speed, _ in e["invalid_points"]:
        axe.plot(xc, speed if math.isfinite(speed) else 0.0, clip_on=False, zorder=4, **INVALID)
        drawn.add("invalid")
    # The value (and the kind of bound) inside the bar, from its foot: clear of the ISO lines.
    axe.text(xc, 0.02 * top, text, rotation=90, ha="center", va="bottom", fontsize=fontsize,
             bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0, "alpha": 0.85})
    return drawn


def _legend_handles(axe, case_names, used: set, pfl_label: str) -> list:
    from matplotlib.lines import Line2D

    handles = [Patch(facecolor=palette.colour(c), edgecolor=palette.colour(c), label=f"case {c}") for c in case_names]
    explained = {"between": Patch(facecolor="0.6", edgecolor="0.3",
                                  label="the next speed tried is over a limit or invalid (label: mm/s)"),
                 "at least": Patch(facecolor="0.85", edgecolor="0.3", hatch="//",
                                   label="at least (arrow up): every speed tried is valid and safe"),
                 "none": Line2D([], [], marker="v", color="0.3", ls="none",
                                label="none: not even the slowest speed tried (marked) is safe"),
                 "invalid": Line2D([], [], label=INVALID_LABEL + ", at its TCP speed at contact", **INVALID)}
    handles += [h for kind, h in explained.items() if kind in used]
    handles.append(axe.plot([], [], color="k", lw=2, label=pfl_label)[0])
    return handles


def robot_order(env: list[dict]) -> list[str]:
    """The robots of an envelope, lightest moving mass first (then by name)."""
    mass = {e["robot"]: e["robot_moving_mass_kg"] or 0.0 for e in env}
    return sorted(mass, key=lambda r: (mass[r], r))


def envelope_robots_figure(env: list[dict], name: str):
    """The envelope of several robots: one panel per body region (and mount; one speed scale for all), in
    each a group of bars per robot (lightest first), one bar per case in its palette colour, drawn as in
    ``envelope_figure``; each robot's ISO/TS 15066 PFL speed (its own moving mass and payload) as a
    black line across its group."""
    slots = sorted({_slot(e) for e in env})
    robots = robot_order(env)
    case_names = sorted({e["case"] for e in env})
    group = 0.8
    width = group / max(len(case_names), 1)
    x = np.arange(len(robots))
    fig, axes = new_figure((max(9.5, 0.75 * len(robots) * len(slots) + 2.5), 6.2), 1, len(slots),
                           sharey=True, squeeze=False)
    axes = axes[0]
    top = _top(env)
    used: set[str] = set()
    for axe, slot in zip(axes, slots, strict=True):
        for i, robot in enumerate(robots):
            for k, case in enumerate(case_names):
                e = next((e for e in env if (e["robot"], e["case"], _slot(e)) == (robot, case, slot)), None)
                if e is not None:
                    used |= _bar(axe, e, x[i] - group / 2 + (k + 0.5) * width, width, top, 6.0)
            pfl = next((e["iso_pfl_speed_mm_s"] for e in env if (e["robot"], _slot(e)) == (robot, slot)), None)
            if pfl is not None:
                axe.hlines(pfl, x[i] - group / 2, x[i] + group / 2, color="k", lw=2)
        e0 = next(e for e in env if _slot(e) == slot)
        axe.set_title(f"{slot}: limits {_num(e0['transient_limit_N']):g} / {_num(e0['quasi_static_limit_N']):g} N",
                      fontsize=9)
        axe.set_xticks(x, robots, rotation=30, fontsize=8)
        axe.set_xlim(-0.5, len(robots) - 0.5)
        axe.set_xlabel("robot (category)")
        axe.grid(alpha=0.3, axis="y")
    axes[0].set_ylim(0, 1.35 * top)
    axes[0].set_ylabel("highest safe TCP speed at contact [mm/s]")
    handles = _legend_handles(axes[0], case_names, used, f"ISO/TS 15066 PFL speed ({_mass_words(env)})")
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=7.5, frameon=False)
    fig.suptitle(f"safe-speed envelope per robot ({name}): TCP speed at contact, valid runs only", fontsize=10)
    return fig

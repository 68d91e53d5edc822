"""A finished sweep's report: plots of peak and final force against each axis, a heat map of two
axes, and, where the sweep has case, body region and speed, the ISO/TS 15066 safe-speed envelope.

With the robot as an axis (a sweep over the base scenario, whose table has a ``robot`` column), the
envelope is per robot, case and body region, each robot's ISO/TS 15066 PFL speed computed with its
own moving mass (the table's ``robot_moving_mass_kg``) and payload 0 (the sweeps carry none), and
one figure compares the robots (``envelope_robots.png``) instead of ``envelope.png``.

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
from matplotlib.patches import Patch

from . import iso, palette
from .figures import new_figure, save_png
from .outputs import atomic_write_text

#: The robot's moving mass for the ISO/TS 15066 formula [kg] (UR3 datasheet: the six moving links), for
#: a table without a robot_moving_mass_kg column (a sweep without a base axis: the paper's UR3).
ROBOT_MASS_KG = 8.63
#: The payload in the PFL formula [kg]: no sweep carries one.
PAYLOAD_KG = 0.0
#: Envelope bars by kind of bound: (hatch, arrow direction, words).
BOUNDS = {"at least": ("//", 1, "at least"), "below": ("xx", -1, "below"), "non-monotonic": ("..", 0, "non-monotonic")}


def _num(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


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


def envelope(rows: list[dict]) -> list[dict]:
    """Per (robot, case, body region): the highest approach speed whose peak stays within the transient
    limit, interpolated between the fastest passing and the slowest failing run; the ISO/TS 15066 PFL
    speed beside it, with the robot's moving mass (``robot_moving_mass_kg``; the UR3's ROBOT_MASS_KG
    for a table without it) and payload PAYLOAD_KG. `robot` is "" for a table without a robot column;
    a robot that two bases of the sweep drive is told apart by base: "BASE (ROBOT)"."""
    groups: dict[tuple[str, str, str], list[tuple[float, float, float]]] = {}
    masses: dict[str, float] = {}
    bases: dict[str, set[str]] = {}
    for r in rows:
        bases.setdefault(r.get("robot") or "", set()).add(r.get("base") or "")
    for r in rows:
        if r.get("status") != "ok":
            continue
        v, peak, limit = _num(r.get("impact_normal_speed_m_s")), _num(r.get("peak_contact_force_N")), \
            _num(r.get("iso_transient_limit_N"))
        if math.isfinite(v) and math.isfinite(peak):
            robot = r.get("robot") or ""
            if len(bases[robot]) > 1:
                robot = f"{r.get('base')} ({robot})"
            mass = _num(r.get("robot_moving_mass_kg"))
            masses[robot] = mass if math.isfinite(mass) else ROBOT_MASS_KG
            groups.setdefault((robot, r.get("case", ""), r.get("body_region", "")), []).append((v, peak, limit))
    out = []
    for (robot, case, region), pts in sorted(groups.items()):
        pts.sort()
        limit = pts[0][2]
        safe, note = None, ""
        for (v0, f0, _), (v1, f1, _) in zip(pts, pts[1:], strict=False):
            if f0 <= limit < f1:
                safe = v0 + (limit - f0) * (v1 - v0) / (f1 - f0)
                break
        if safe is None:
            if all(f <= limit for _, f, _ in pts):
                safe, note = pts[-1][0], "at least (every speed tried was within the limit)"
            elif all(f > limit for _, f, _ in pts):
                safe, note = pts[0][0], "below (every speed tried exceeded the limit)"
            else:
                safe, note = max(v for v, f, _ in pts if f <= limit), "non-monotonic"
        mass = masses[robot]
        out.append({"robot": robot, "robot_moving_mass_kg": mass, "payload_kg": PAYLOAD_KG, "case": case,
                    "body_region": region, "transient_limit_N": limit, "safe_speed_m_s": safe, "note": note,
                    "iso_pfl_speed_m_s": iso.pfl_speed(region, mass, PAYLOAD_KG) if region else None,
                    "speeds_tried": len(pts), "distinct_speeds": len({round(v, 3) for v, _, _ in pts})})
    return out


def report(sweep, rows: list[dict], out: Path) -> dict:
    out = Path(out)
    written: dict[str, str] = {}
    ok = [r for r in rows if r.get("status") == "ok"]
    cases = sorted({r.get("case", "") for r in ok}) or [""]
    grid = any(getattr(ax, "grid", ()) for ax in sweep.axes)
    # A position grid (risk_map) is reported as the risk map, not as an axis to plot force against.
    others = [ax for ax in sweep.axes if ax.keys != ("case",) and not getattr(ax, "grid", ())]
    for ax in others:
        name = _axis_name(ax)
        fig, axes = new_figure((10, 4.4), 1, 2)
        for case in cases:
            sub = [r for r in ok if r.get("case", "") == case]
            xs = [_axis_value(r, ax) for r in sub]
            numeric = all(math.isfinite(_num(x)) for x in xs)
            keys = sorted(set(xs), key=(_num if numeric else str))
            for k, metric in enumerate(("peak_contact_force_N", "final_contact_force_N")):
                ys = [np.mean([_num(r[metric]) for r, x in zip(sub, xs, strict=True) if x == key]) for key in keys]
                xplot = [_num(x) for x in keys] if numeric else list(range(len(keys)))
                axes[k].plot(xplot, ys, "o-", color=palette.colour(case), label=f"case {case}" if case else "all")
                if not numeric:
                    axes[k].set_xticks(range(len(keys)), [_tick(x) for x in keys], rotation=30, fontsize=7)
        averaged = " (mean over the other axes)" if len(others) > 1 else ""
        for k, metric in enumerate(("peak contact force [N]", "final contact force [N]")):
            axes[k].set_xlabel(_axis_label(ax))
            axes[k].set_ylabel(metric)
            axes[k].set_title(metric.split(" [")[0] + averaged, fontsize=9)
            axes[k].grid(alpha=0.3)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside right upper", fontsize=8, frameon=False)
        fig.suptitle(f"sweep {sweep.name}: force against {name}")
        written[f"force_vs_{name}"] = _save(fig, out / f"force_vs_{name.replace('.', '_').replace('+', '_')}.png")
    if len(others) >= 2:
        written.update(_heatmaps(sweep, ok, cases, others, out))
    if grid:  # the map takes the envelope's place: an envelope over every position would mix places
        from . import risk_map

        written.update(risk_map.write(sweep, rows, out, _save))
    elif ok and all(k in ok[0] for k in ("case", "body_region")):
        env = envelope(rows)
        if any(e["distinct_speeds"] > 1 for e in env):  # an envelope needs speeds to compare
            robots = "robot" in ok[0]
            head = "robot,robot_moving_mass_kg,payload_kg," if robots else ""
            lines = [head + "case,body_region,transient_limit_N,safe_speed_m_s,iso_pfl_speed_m_s,speeds_tried,note"]
            lines += [(f"{e['robot']},{e['robot_moving_mass_kg']},{e['payload_kg']}," if robots else "")
                      + f"{e['case']},{e['body_region']},{e['transient_limit_N']},{e['safe_speed_m_s']:.4f},"
                      f"{e['iso_pfl_speed_m_s']:.4f},{e['speeds_tried']},{e['note']}" for e in env]
            atomic_write_text(out / "envelope.csv", "\n".join(lines) + "\n")
            written["envelope.csv"] = str(out / "envelope.csv")
            if robots:
                written["envelope_robots.png"] = _save(envelope_robots_figure(env, sweep.name),
                                                       out / "envelope_robots.png")
            else:
                written["envelope.png"] = _save(envelope_figure(env, sweep.name), out / "envelope.png")
            atomic_write_text(out / "envelope.json", json.dumps(env, indent=2) + "\n")
    return written


def _heatmaps(sweep, ok: list[dict], cases: list[str], others, out: Path) -> dict:
    """Peak force over the first two non-case axes, one map per case on one colour scale, each
    cell the mean over the other axes, its value written in it."""
    ax_x, ax_y = others[0], others[1]
    written = {}
    grids = {}
    for case in cases:
        sub = [r for r in ok if r.get("case", "") == case]
        xs = sorted({_axis_value(r, ax_x) for r in sub}, key=lambda v: (_num(v), v))
        ys = sorted({_axis_value(r, ax_y) for r in sub}, key=lambda v: (_num(v), v))
        cells: dict[tuple[int, int], list[float]] = {}
        for r in sub:
            i, j = ys.index(_axis_value(r, ax_y)), xs.index(_axis_value(r, ax_x))
            cells.setdefault((i, j), []).append(_num(r["peak_contact_force_N"]))
        grid = np.full((len(ys), len(xs)), np.nan)
        for (i, j), values in cells.items():
            grid[i, j] = float(np.mean(values))
        grids[case] = (xs, ys, grid)
    finite = np.concatenate([g[np.isfinite(g)] for _, _, g in grids.values()] or [np.zeros(0)])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    averaged = len(others) > 2
    for case, (xs, ys, grid) in grids.items():
        fig, axh = new_figure((7.5, 5))
        im = axh.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=vmin, vmax=vmax)
        for i in range(grid.shape[0]):
            for j in range(grid.shape[1]):
                if np.isfinite(grid[i, j]):
                    dark = (grid[i, j] - vmin) < 0.6 * (vmax - vmin)
                    axh.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=8,
                             color="white" if dark else "black")
        axh.set_xticks(range(len(xs)), [_tick(x) for x in xs], rotation=30, fontsize=8)
        axh.set_yticks(range(len(ys)), [_tick(y) for y in ys], fontsize=8)
        axh.set_xlabel(_axis_label(ax_x))
        axh.set_ylabel(_axis_label(ax_y))
        fig.colorbar(im, ax=axh, label="peak contact force [N]" + (", mean over the other axes" if averaged else "")
                     + (", one scale for every case" if len(grids) > 1 else ""))
        axh.set_title(f"sweep {sweep.name}, case {case}: peak contact force [N]" if case else
                      f"sweep {sweep.name}: peak contact force [N]", fontsize=10)
        written[f"heatmap_{case}"] = _save(fig, out / f"heatmap_peak_{case or 'all'}.png")
    return written


def envelope_figure(env: list[dict], name: str):
    """The safe-speed envelope as bars per body region and case: a plain bar where the limit is
    crossed between two speeds tried (interpolated); a hatched bar with an up-arrow and "at least"
    where every speed tried passed (the bar is the fastest tried: a lower bound); a cross-hatched bar
    with a down-arrow and "below" where every speed failed (the bar is the slowest tried: an upper
    bound); the ISO/TS 15066 PFL speed as a black line across each region's group."""
    regions = sorted({e["body_region"] for e in env})
    case_names = sorted({e["case"] for e in env})
    n = len(case_names)
    group = 0.8  # the bars of a region fill 80 % of its slot: a gap of 0.2 between regions
    width = group / max(n, 1)
    x = np.arange(len(regions))
    fig, axe = new_figure((9.5, 5.2))
    top = max([e["safe_speed_m_s"] for e in env] + [e["iso_pfl_speed_m_s"] or 0 for e in env])
    used: set[str | None] = set()
    for k, case in enumerate(case_names):
        for i, region in enumerate(regions):
            e = next((e for e in env if e["case"] == case and e["body_region"] == region), None)
            if e is not None:
                used.add(_bar(axe, e, x[i] - group / 2 + (k + 0.5) * width, width, top, 7.5))
    for i, region in enumerate(regions):
        pfl = next(e["iso_pfl_speed_m_s"] for e in env if e["body_region"] == region)
        axe.hlines(pfl, x[i] - group / 2, x[i] + group / 2, color="k", lw=2)
    axe.set_xticks(x, regions)
    axe.set_xlim(-0.5, len(regions) - 0.5)
    axe.set_ylim(0, 1.35 * top)
    axe.set_xlabel("wall.body_region (category): ISO/TS 15066 body region, its stiffness and force limits")
    axe.set_ylabel("highest approach speed within the transient limit [m/s]")
    axe.grid(alpha=0.3, axis="y")
    handles = _legend_handles(axe, case_names, used, "ISO/TS 15066 PFL formula speed (transient)")
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=7.5, frameon=False)
    axe.set_title(f"safe-speed envelope ({name}): approach speed at contact, measured", fontsize=10)
    return fig


def _bar(axe, e: dict, xc: float, width: float, top: float, fontsize: float) -> str | None:
    """One envelope bar at xc in its case's colour, as a bound where it is one (BOUNDS: hatch, arrow,
    words); returns its kind of bound (None: interpolated)."""
    colour = palette.colour(e["case"])
    v = e["safe_speed_m_s"]
    kind = next((b for b in BOUNDS if e["note"].startswith(b)), None)
    hatch, direction, words = BOUNDS.get(kind, (None, 0, ""))
    axe.bar(xc, v, width * 0.92, color=colour, alpha=0.45 if hatch else 1.0, hatch=hatch, edgecolor=colour, lw=1.2)
    if direction:  # the arrow above (at least) or inside the top of (below) the bar
        y0, y1 = (v, v + 0.12 * top) if direction > 0 else (v, v - 0.12 * top)
        axe.annotate("", xy=(xc, y1), xytext=(xc, y0), arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.4})
    # The value (and the kind of bound) inside the bar, from its foot: clear of the ISO lines.
    axe.text(xc, 0.02 * top, f"{words} {v:.2f}".strip(), rotation=90, ha="center", va="bottom",
             fontsize=fontsize, bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0, "alpha": 0.85})
    return kind


def _legend_handles(axe, case_names, used: set, pfl_label: str) -> list:
    handles = [Patch(facecolor=palette.colour(c), edgecolor=palette.colour(c), label=f"case {c}") for c in case_names]
    explained = {None: ("", "limit crossed between two speeds tried (interpolated)"),
                 "at least": ("//", "at least (arrow up): every speed tried was within the limit"),
                 "below": ("xx", "below (arrow down): every speed tried exceeded the limit"),
                 "non-monotonic": ("..", "non-monotonic: the fastest speed within the limit")}
    handles += [Patch(facecolor="0.85", edgecolor="0.3", hatch=hatch, label=label)
                for kind, (hatch, label) in explained.items() if kind in used]
    handles.append(axe.plot([], [], color="k", lw=2, label=pfl_label)[0])
    return handles


def robot_order(env: list[dict]) -> list[str]:
    """The robots of an envelope, lightest moving mass first (then by name)."""
    mass = {e["robot"]: e["robot_moving_mass_kg"] for e in env}
    return sorted(mass, key=lambda r: (mass[r], r))


def envelope_robots_figure(env: list[dict], name: str):
    """The envelope of several robots: one panel per body region (one speed scale for all), in each a
    group of bars per robot (lightest first), one bar per case in its palette colour, drawn as in
    ``envelope_figure`` (plain: interpolated; hatched with an arrow: a lower or an upper bound); each
    robot's ISO/TS 15066 PFL speed (its own moving mass, payload 0) as a black line across its group."""
    regions = sorted({e["body_region"] for e in env})
    robots = robot_order(env)
    case_names = sorted({e["case"] for e in env})
    group = 0.8
    width = group / max(len(case_names), 1)
    x = np.arange(len(robots))
    fig, axes = new_figure((max(9.5, 0.75 * len(robots) * len(regions) + 2.5), 5.8), 1, len(regions),
                           sharey=True, squeeze=False)
    axes = axes[0]
    top = max([e["safe_speed_m_s"] for e in env] + [e["iso_pfl_speed_m_s"] or 0 for e in env])
    used: set[str | None] = set()
    for axe, region in zip(axes, regions, strict=True):
        for i, robot in enumerate(robots):
            for k, case in enumerate(case_names):
                e = next((e for e in env if (e["robot"], e["case"], e["body_region"]) == (robot, case, region)), None)
                if e is not None:
                    used.add(_bar(axe, e, x[i] - group / 2 + (k + 0.5) * width, width, top, 6.0))
            pfl = next((e["iso_pfl_speed_m_s"] for e in env if (e["robot"], e["body_region"]) == (robot, region)), None)
            if pfl is not None:
                axe.hlines(pfl, x[i] - group / 2, x[i] + group / 2, color="k", lw=2)
        limit = next(e["transient_limit_N"] for e in env if e["body_region"] == region)
        axe.set_title(f"{region}: transient limit {_num(limit):g} N", fontsize=9)
        axe.set_xticks(x, robots, rotation=30, fontsize=8)
        axe.set_xlim(-0.5, len(robots) - 0.5)
        axe.set_xlabel("robot (category)")
        axe.grid(alpha=0.3, axis="y")
    axes[0].set_ylim(0, 1.35 * top)
    axes[0].set_ylabel("highest approach speed within the transient limit [m/s]")
    handles = _legend_handles(axes[0], case_names, used,
                              "ISO/TS 15066 PFL speed (transient; the robot's moving mass, payload 0)")
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=7.5, frameon=False)
    fig.suptitle(f"safe-speed envelope per robot ({name}): approach speed at contact, measured", fontsize=10)
    return fig

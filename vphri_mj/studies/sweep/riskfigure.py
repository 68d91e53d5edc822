"""The risk map's figure: the task's flange path seen from above and from the side, each grid position
marked by the highest safe speed found there (a bound where the sweep could not bracket it), invalid and
failed runs marked apart.
"""

from __future__ import annotations

import math

import numpy as np

from ...report import palette
from ...report.canvas import new_figure, ticks_inside
from ...robots.path import Path3

# --- the figure --------------------------------------------------------------------------------------

CASE_ORDER = ("A", "B", "B-physical")
#: The colour scale of the map (highest safe speed scaling): one sequential map for every panel.
CMAP = "viridis"


#: Positions drawn closer than this fraction of a panel's span are one mark (the worst of them): a
#: mark is about 1 % of a panel wide, so nearer ones would hide each other.
STACK = 0.015


def _marks(entries: list[dict], where, span: float) -> list[dict]:
    """The marks of one view: each entry at `where(entry)` (x, y), entries drawn within STACK x `span`
    of each other merged into one mark (a projection stacks them: the worst shows): the lowest highest
    safe speed scaling (nothing safe is the lowest), a failure shown only where nothing ran, a
    non-monotone column or a lower bound kept."""
    marks: list[dict] = []
    for e in entries:
        x, y = where(e)
        m = next((m for m in marks if math.hypot(m["x"] - x, m["y"] - y) < STACK * span), None)
        if m is None:
            m = {"x": x, "y": y, "value": math.inf, "ran": False, "failed": False, "none": False,
                 "non_monotone": False, "bound": True, "invalid": False, "capped": False}
            marks.append(m)
        if e["status"] != "ok":
            m["failed"] = True
            continue
        m["ran"] = True
        v = e["highest_safe_speed_scale"]
        invalid_cap = str(e.get("capped_by") or "").startswith("invalid")
        if v is None and invalid_cap:
            m["invalid"] = True  # no verdict at the slowest speed: neither safe nor unsafe
        elif v is None:
            m["none"] = True
        else:
            m["capped"] |= invalid_cap
            if v < m["value"]:
                m["bound"] = e["note"].startswith("at least")
            elif v == m["value"]:
                m["bound"] &= e["note"].startswith("at least")
            m["value"] = min(m["value"], v)
        m["non_monotone"] |= bool(e["non_monotone"])
    return marks


def figure(entries: list[dict], path_xyz: np.ndarray, name: str, base: str, vmax: float):
    """The map of one base: per body region a row of top views (x-y) and a row of side views (height
    against the distance along the path: the path developed, so that the outward and return strokes of
    a cycle do not hide each other), one column per case (A, B, B-physical, those present). Each
    position is a dot coloured by its highest safe speed scaling (one scale, 0 to `vmax`, for every
    panel); positions a view stacks (``_marks``) show the worst of them; a black cross: nothing tried is
    safe; a grey x: the runs failed (e.g. the arm starts inside the body part); a black ring: a
    non-monotone column; a white centre: every speed tried was safe (a lower bound)."""
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D


    parts = list(dict.fromkeys((e["body_region"], e.get("mount", "clamped")) for e in entries))
    mounts = {m for _, m in parts}
    cases = [c for c in CASE_ORDER if any(e["case"] == c for e in entries)]
    cases += sorted({e["case"] for e in entries} - set(cases))
    nrow, ncol = 2 * len(parts), len(cases)
    fig, axes = new_figure((4.1 * ncol + 1.6, 3.3 * nrow + 1.2), nrow, ncol, squeeze=False)
    norm = Normalize(vmin=0.0, vmax=vmax)
    p3 = Path3(path_xyz)
    pts = np.array([[e["x_m"], e["y_m"], e["z_m"]] for e in entries] or np.zeros((0, 3)))
    both = np.vstack([path_xyz, pts, [[0.0, 0.0, path_xyz[0, 2]]]])  # the robot base is drawn too
    span_top = float(max(np.ptp(both[:, 0]), np.ptp(both[:, 1]), 1e-3))
    span_side = float(max(p3.length, np.ptp(both[:, 2]), 1e-3))
    lo, hi = both[:, :2].min(axis=0), both[:, :2].max(axis=0)
    half = 0.5 * span_top * 1.12  # a square view of the path and every position, 6 % margin each side
    (cx, cy) = 0.5 * (lo + hi)
    xlim, ylim = (cx - half, cx + half), (cy - half, cy + half)
    views = (("top view", lambda e: (e["x_m"], e["y_m"]), span_top),
             ("side view (developed)", lambda e: (e["along_fraction"] * p3.length, e["z_m"]), span_side))
    scatter = None
    for i, (region_name, mount) in enumerate(parts):
        # A map with both mounts says which each row is; with one, the region alone (the title is short).
        region = f"{region_name}, {mount}" if len(mounts) > 1 else region_name
        for j, case in enumerate(cases):
            sub = [e for e in entries if e["body_region"] == region_name and e.get("mount", "clamped") == mount
                   and e["case"] == case]
            top, side = axes[2 * i, j], axes[2 * i + 1, j]
            top.plot(path_xyz[:, 0], path_xyz[:, 1], color=palette.CONTACT, lw=1.5)
            top.plot(*path_xyz[0, :2], marker="s", color=palette.CONTACT, ms=6, ls="none")
            top.plot(0.0, 0.0, marker="P", color=palette.REFERENCE, ms=8, ls="none")
            side.plot(p3.s, path_xyz[:, 2], color=palette.CONTACT, lw=1.5)
            side.plot(0.0, path_xyz[0, 2], marker="s", color=palette.CONTACT, ms=6, ls="none")
            for ax, (view, where, span) in zip((top, side), views, strict=True):
                for m in _marks(sub, where, span):
                    if not m["ran"]:
                        ax.plot(m["x"], m["y"], marker="x", color="0.55", ms=8, mew=2, ls="none")
                    elif m["invalid"] and not m["none"]:
                        ax.plot(m["x"], m["y"], marker="s", mfc="white", mec="0.35", ms=9, ls="none", zorder=3)
                        ax.plot(m["x"], m["y"], marker="x", color="0.35", ms=7, mew=1.8, ls="none", zorder=4)
                    elif m["none"]:
                        ax.plot(m["x"], m["y"], marker="X", color="k", ms=9, ls="none")
                    else:
                        scatter = ax.scatter([m["x"]], [m["y"]], c=[m["value"]], cmap=CMAP, norm=norm, s=90,
                                             edgecolors="k" if m["non_monotone"] else "none",
                                             linewidths=2.0 if m["non_monotone"] else 0, zorder=3)
                        if m["bound"]:
                            ax.plot(m["x"], m["y"], marker="o", color="white", ms=3, ls="none", zorder=4)
                        if m["capped"]:
                            ax.plot(m["x"], m["y"], marker="x", color="white", ms=5, mew=1.5, ls="none", zorder=4)
                ax.set_title(f"case {case}, {region}: {view}", fontsize=9, color=palette.colour(case))
                ax.grid(alpha=0.3)
            top.set_xlim(*xlim)
            top.set_ylim(*ylim)
            top.set_aspect("equal", adjustable="box")  # limits fixed before drawing: no tick outside them
            top.set_xlabel("x [m]")
            top.set_ylabel("y [m]")
            side.set_xlabel("distance along the flange path [m]")
            side.set_ylabel("height z [m]")
            for ax in (top, side):
                ticks_inside(ax)
    if scatter is None:  # nothing to colour: a colour bar still gives the scale
        from matplotlib.cm import ScalarMappable

        scatter = ScalarMappable(norm=norm, cmap=CMAP)
    fig.colorbar(scatter, ax=axes, label="highest safe speed scaling [1], valid runs only (ISO/TS 15066: every "
                 "contact episode within its limits)", shrink=0.6)
    handles = [Line2D([], [], color=palette.CONTACT, lw=1.5, label="flange path of the task"),
               Line2D([], [], color=palette.CONTACT, marker="s", ls="none", label="task start"),
               Line2D([], [], color=palette.REFERENCE, marker="P", ls="none",
                      label="x = y = 0: the world origin (a built-in robot's base)"),
               Line2D([], [], color="k", marker="X", ls="none", label="nothing tried is safe"),
               Line2D([], [], color="0.55", marker="x", mew=2, ls="none",
                      label="runs failed (e.g. the arm starts inside the body part)"),
               Line2D([], [], color="0.35", marker="x", mew=1.8, ms=7, ls="none", mfc="white",
                      label="no verdict: the slowest run is invalid (vphri_mj.analysis.validity)"),
               Line2D([], [], color="0.6", marker="o", ms=9, ls="none", label="white x: an invalid run caps it"),
               Line2D([], [], color="0.6", marker="o", mec="k", mew=2, ms=9, ls="none", label="non-monotone column"),
               Line2D([], [], color="0.6", marker="o", mfc="white", ms=5, ls="none",
                      label="white centre: every speed tried is safe (a lower bound)")]
    # As many legend columns as fit the figure's width (about 3.4 in per entry at 7.5 pt: the longest
    # label), so that the legend is never wider than the figure (it was clipped at both edges).
    fig.legend(handles=handles, loc="outside lower center", ncol=max(1, int(fig.get_figwidth() // 3.4)),
               fontsize=7.5, frameon=False)
    fig.suptitle(f"risk map ({name}{', base ' + base if base else ''}): highest safe speed scaling per body-part "
                 "position\n(where a view stacks positions, e.g. offsets up in the top view, the worst of them "
                 "shows)", fontsize=10)
    return fig

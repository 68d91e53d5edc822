"""The figures of the ``vphri assess`` report: the task's flange path with the body parts on it (from above and
from the side, the segments numbered), the risk map at the recommended speeds (every body part's margin to its
governing limit, by position along the task, region and mount, one panel per case) and the worst episode's
contact force and pressure over time with both limits drawn (transient and quasi-static), the episode named.
"""

from __future__ import annotations

import math
import textwrap

import mujoco
import numpy as np

from ...human import iso
from ...human.episodes import TRANSIENT_S
from ...human.pressure import pressure_limits
from ...report import palette
from ...report.canvas import new_figure
from ...robots.motion import flange_path, segments
from ...run.scene import euler_to_quat
from .assessment import Assessment, Series, WorstEpisode
from .program import move_spans

TITLE_CHARS = 100  # [characters] a figure title's line at fontsize 9 on a 7 in wide figure (about 110 fit)

#: The margin's colour scale [-]: 1 - worst value / its limit, from -1 (twice the limit) to 1 (no force);
#: red below 0 (over the limit), green above.
MARGIN_RANGE = (-1.0, 1.0)
CMAP = "RdYlGn"
#: A cell's fills where it has no margin: an invalid run (no verdict), a part that was not run there, a part
#: whose valid run never touched it (untested: no margin, never green).
INVALID, ABSENT, UNTOUCHED = "0.55", "white", "0.85"


def margin_of(entry: WorstEpisode) -> float | None:
    """A body part's margin at the recommended speeds: 1 - its worst episode's ratio to the governing limit
    (below 0 for any contact with a free skull or face, whose ratio is iso.forbidden_ratio), None where its run
    is invalid or never touched it (no contact tests nothing: no margin)."""
    if not entry.valid or entry.episode is None:
        return None
    return 1.0 - float(entry.episode["ratio"])


def risk_map(a: Assessment):
    """The risk map: per case a grid of cells, one row per (region, mount), one column per position (the
    generated positions along the task, or the scenario's own body parts), coloured by margin_of."""
    from matplotlib.colors import Normalize
    from matplotlib.patches import Patch

    cases = list(a.finals)
    entries = {c: a.finals[c].worst_episodes for c in cases}
    rows = list(dict.fromkeys((e.body_region, e.mount) for c in cases for e in entries[c]))
    cols = list(dict.fromkeys(e.position for c in cases for e in entries[c]))
    width = min(16.0, max(7.0, 1.6 + len(cases) * (1.4 + 0.55 * len(cols))))
    fig, axes = new_figure((width, max(2.8, 1.6 + 0.24 * len(rows))), 1, len(cases), squeeze=False, sharey=True)
    norm = Normalize(*MARGIN_RANGE)
    image = None
    for ax, case in zip(axes[0], cases, strict=True):
        grid = np.full((len(rows), len(cols)), np.nan)
        invalid = np.zeros_like(grid, bool)
        untouched = np.zeros_like(grid, bool)
        for e in entries[case]:
            r, k = rows.index((e.body_region, e.mount)), cols.index(e.position)
            m = margin_of(e)
            if m is None:
                (invalid if not e.valid else untouched)[r, k] = True
            else:
                grid[r, k] = max(MARGIN_RANGE[0], m) if math.isnan(grid[r, k]) else min(grid[r, k], m)
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=CMAP, norm=norm, aspect="auto", interpolation="nearest")
        for r, k in zip(*np.nonzero(invalid), strict=True):
            ax.add_patch(_cell(k, r, INVALID))
        for r, k in zip(*np.nonzero(np.isnan(grid) & untouched & ~invalid), strict=True):
            ax.add_patch(_cell(k, r, UNTOUCHED))
        for r, k in zip(*np.nonzero(np.isnan(grid) & ~invalid & ~untouched), strict=True):
            ax.add_patch(_cell(k, r, ABSENT, edge="0.85"))
        for r, k in zip(*np.nonzero(np.isfinite(grid)), strict=True):
            ax.text(k, r, ("x " if grid[r, k] < 0 else "") + f"{grid[r, k]:.0%}", ha="center", va="center",
                    fontsize=6, color="k")
        ax.set_xticks(range(len(cols)), [str(c).replace(" along", "") for c in cols], rotation=60, fontsize=7)
        ax.set_yticks(range(len(rows)), [f"{g}, {m}" for g, m in rows], fontsize=7)
        ax.set_title(f"case {case}", fontsize=9, color=palette.colour(case))
        ax.set_xlabel("along the flange path [-]" if a.parts is not None else "body part", fontsize=8)
    fig.colorbar(image, ax=axes, label="margin 1 - worst / limit [-]", shrink=0.8)
    fig.legend(handles=[Patch(color=INVALID, label="invalid run: no verdict"),
                        Patch(color=UNTOUCHED, label="not touched: untested"),
                        Patch(facecolor=ABSENT, edgecolor="0.6", label="not run"),
                        Patch(color="#d73027", label="x: over its limit (the margin in %)")],
               loc="outside lower center", ncol=4, fontsize=7, frameon=False)
    fig.suptitle("risk map at the recommended speeds: every body part's margin to its governing limit", fontsize=9)
    return fig


def _cell(x: float, y: float, colour: str, edge: str | None = None):
    from matplotlib.patches import Rectangle

    return Rectangle((x - 0.5, y - 0.5), 1.0, 1.0, facecolor=colour, edgecolor=edge or colour, lw=0.5)


def episode_title(case: str, ep: dict, label: str, index: int | None = None) -> str:
    """The worst episode named: case, body part, episode number (where known) and its time span [s]."""
    end = ep.get("end_s")
    span = f"{ep['start_s']:.2f}-{end:.2f} s" if end is not None else f"from {ep['start_s']:.2f} s"
    return f"case {case}: {label}, episode {'' if index is None else f'{index} '}({span})"


def worst_figure(case: str, series: Series, ep: dict, label: str, region: str | None = None,
                 mount: str | None = None, index: int | None = None):
    """The worst episode `ep` (as the run's summary gives it; its number `index` in the run): the contact force
    [N] and peak pressure [N/cm^2] over time of its run's `series` on the body part `label` (of `region` held
    as `mount`), each with both of
    its limits: the transient one over the first TRANSIENT_S of the contact, the quasi-static one after it
    (human.episodes), each drawn as a line of its own and named in the legend with its value; a free skull or
    face has no transient contact permitted (its transient limit 0)."""
    t = np.asarray(series.t)
    # [s]: the episode and 0.2-0.3 s round it
    a, b = ep["start_s"] - 0.2, (ep.get("end_s") or ep["start_s"] + 1.0) + 0.3
    m = (t >= a) & (t <= b)
    fig, (top, low) = new_figure((7.0, 4.8), 2, 1, sharex=True)
    top.plot(t[m], np.asarray(series.force_N)[m], color="#1f4e79", lw=1.4, label=f"contact force on {label}")
    banned = ep.get("contact_permitted") is False  # a free skull or face: no contact permitted (iso.forbidden)
    qs_force = ep.get("quasi_static_limit_N")
    if qs_force is None and region is not None:
        qs_force = iso.region(region).quasi_static_N
    if qs_force is None and ep.get("kind") == "quasi-static":
        qs_force = ep.get("limit_N")
    qs_pressure = ep.get("pressure_limit_N_per_cm2") if ep.get("kind") == "quasi-static" else None
    if qs_pressure is None and region is not None:
        qs_pressure = pressure_limits(region).quasi_static_N_per_cm2
    for ax, transient, quasi, unit in ((top, ep.get("transient_limit_N"), qs_force, "N"),
                                       (low, ep.get("transient_pressure_limit_N_per_cm2"), qs_pressure, "N/cm²")):
        if transient is not None:
            said = "0, no contact permitted" if banned else f"{transient:g} {unit}"
            ax.axhline(transient, color="#b03030", ls="--", lw=1.0,
                       label=f"transient limit ({said}; first {TRANSIENT_S:g} s of contact)")
        if quasi is not None and not banned:
            ax.axhline(quasi, color="#d08020", ls=":", lw=1.4,
                       label=f"quasi-static limit ({quasi:g} {unit}; after {TRANSIENT_S:g} s)")
        ax.axvline(ep["start_s"] + TRANSIENT_S, color="0.6", lw=0.8)
    top.set_ylabel("force [N]")
    why = (f"{ep['reason']}" if banned and ep.get("reason") else
           f"{ep.get('governing_limit')} governs, at {ep['ratio']:.2f} x its limit")
    where = f" ({region}, {mount})" if region else ""
    # the reason folded at TITLE_CHARS so that a long one (a free face: no transient contact permitted) stays
    # inside the figure's width instead of running off it
    said = textwrap.fill(f"{why}; grey line: end of the transient phase", TITLE_CHARS)
    top.set_title(f"{episode_title(case, ep, label + where, index)}\n{said}", fontsize=9)
    top.legend(fontsize=7, loc="upper right")
    low.plot(t[m], np.asarray(series.pressure_N_per_cm2)[m], color="#2a7f62", lw=1.4, label="peak pressure")
    low.set_ylabel("pressure [N/cm²]")
    low.set_xlabel("time [s]")
    low.legend(fontsize=7, loc="upper right")
    return fig


def _box_outline(pos, euler, size, axes: tuple[int, int]) -> np.ndarray:
    """The outline (the convex hull of its 8 corners) of a box at `pos` [m], rotated by `euler` [rad] (MuJoCo's
    "xyz"), of half extents `size` [m], projected on the plane of the two world `axes` (0 x, 1 y, 2 z)."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, euler_to_quat(euler))
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    corners = np.asarray(pos, float) + (signs * np.asarray(size, float)) @ rot.reshape(3, 3).T
    pts = corners[:, list(axes)]
    return pts[_hull(pts)]


def _hull(pts: np.ndarray) -> list[int]:
    """Indices of the convex hull of 2-D points, counter-clockwise (Andrew's monotone chain)."""
    order = sorted(range(len(pts)), key=lambda i: (pts[i][0], pts[i][1]))

    def cross(o, a, b):
        return (pts[a][0] - pts[o][0]) * (pts[b][1] - pts[o][1]) - (pts[a][1] - pts[o][1]) * (pts[b][0] - pts[o][0])

    lower: list[int] = []
    upper: list[int] = []
    for seq, out in ((order, lower), (order[::-1], upper)):
        for i in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], i) <= 0:
                out.pop()
            out.append(i)
    return lower[:-1] + upper[:-1]


def flange_figure(cfg, parts: tuple[tuple[str, tuple, tuple, tuple, str], ...]):
    """The task's flange path [mm] from above (x-y) and from the side (x-z), its segments numbered at their
    middles (the numbering of the report's tables), its waypoints marked, and every body part as the outline of
    its box: `parts` (label, pos [m], euler [rad], half extents [m], mount)."""
    from matplotlib.patches import Polygon

    times, xyz = flange_path(cfg, 800)
    xyz = 1e3 * xyz
    spans = move_spans(cfg)  # a program: its moves; else the waypoint segments
    seg = segments(cfg)
    starts, durations = ((seg.starts, seg.durations) if spans is None else
                         ([t0 for _, t0, _ in spans], [d for _, _, d in spans]))
    fig, axes = new_figure((7.6, 3.9), 1, 2)
    for ax, (i, j), view in zip(axes, ((0, 1), (0, 2)), ("from above", "from the side"), strict=True):
        ax.plot(xyz[:, i], xyz[:, j], color="#1f4e79", lw=1.2, label="flange path")
        for _, pos, euler, size, mount in parts:
            outline = 1e3 * _box_outline(pos, euler, size, (i, j))
            clamped = mount == "clamped"
            ax.add_patch(Polygon(outline, closed=True, facecolor="#d73027" if clamped else "#fc8d59", alpha=0.35,
                                 edgecolor="#7f0000", lw=0.6))
        if len(parts) <= 6:
            for label, pos, *_ in parts:
                ax.annotate(label, (1e3 * pos[i], 1e3 * pos[j]), fontsize=6, color="#7f0000",
                            xytext=(4, -8), textcoords="offset points")
        span = float(np.ptp(xyz[:, [i, j]], axis=0).max()) or 1.0
        for k, (start, dur) in enumerate(zip(starts, durations, strict=True)):
            a, mid, b = (int(np.clip(np.searchsorted(times, x), 0, len(times) - 1))
                         for x in (start, start + dur / 2, start + dur))
            # A segment seen end-on in this view (a move straight down from above): its number beside the path,
            # left for even segments and right for odd, so a move down and the move back up both show.
            still = float(np.hypot(*(xyz[b, [i, j]] - xyz[a, [i, j]]))) < 0.03 * span
            ax.annotate(str(k), (xyz[mid, i], xyz[mid, j]), xytext=((12 if k % 2 else -12) if still else 0, 0),
                        textcoords="offset points", fontsize=7, ha="center", va="center", color="white",
                        bbox={"boxstyle": "circle,pad=0.2", "fc": "#1f4e79", "ec": "none"})
        ends = [int(np.clip(np.searchsorted(times, s), 0, len(times) - 1)) for s in starts]
        ax.plot(xyz[ends, i], xyz[ends, j], "o", ms=3, color="k", label="segment start")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]" if j == 1 else "z [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(view, fontsize=9)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle("the task's flange path (segments numbered) and the body parts (red: clamped, orange: free)",
                 fontsize=9)
    return fig

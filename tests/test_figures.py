"""Figures and reports a reader can trust: one colour per case, nothing hidden, units everywhere,
bounds shown as bounds, no global matplotlib state, and a benchmark that says what it measured."""

import itertools
import math
import os
import re
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import to_rgb

import vphri_mj
from vphri_mj.human import iso
from vphri_mj.report import figures, palette
from vphri_mj.studies import bench
from vphri_mj.studies.sweep import envelope
from vphri_mj.studies.sweep import labels as sweep_labels
from vphri_mj.studies.sweep import report as sweep_report
from vphri_mj.studies.sweep.spec import Axis

# --- the palette -------------------------------------------------------------------------------


def _lab(colour: str) -> np.ndarray:
    """CIELAB (D65) of an sRGB colour: Euclidean distances in it approximate perceived differences."""
    rgb = np.array(to_rgb(colour))
    lin = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    m = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = m @ lin / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


#: Two colours closer than this (CIE76 delta E) could be taken for one another in a line plot; a
#: just-noticeable difference is about 2.3, so 20 asks for colours told apart at a glance.
MIN_DELTA_E = 20.0


def test_every_case_and_preset_has_its_own_colour():
    presets = vphri_mj.preset_names()
    for name in presets:  # a new preset without a colour fails here
        assert palette.known(name), f"preset {name!r} has no colour in vphri_mj/report/palette.py"
    for name, case in palette.CASE_PRESETS.items():  # a preset that is a case is drawn as that case
        assert vphri_mj.preset(name).case == case
        assert palette.colour(name) == palette.colour(case) == palette.colour(f"case {case}")
    entities = list(palette.CASES) + [p for p in presets if p not in palette.CASE_PRESETS]
    colours = {name: palette.colour(name) for name in entities}
    for a, b in itertools.combinations(entities, 2):
        d = float(np.linalg.norm(_lab(colours[a]) - _lab(colours[b])))
        assert d > MIN_DELTA_E, f"{a} ({colours[a]}) and {b} ({colours[b]}) look alike (delta E {d:.1f})"
    # Quantities that are not cases never take a case's colour.
    for other in (palette.STIFFNESS, palette.REFERENCE, palette.CONTACT, *palette.JOINTS):
        for case in palette.CASES:
            assert float(np.linalg.norm(_lab(other) - _lab(palette.colour(case)))) > MIN_DELTA_E
    # An unknown scenario takes its case's colour, or a fallback that is the same in every process.
    assert palette.colour("mine", "B") == palette.colour("B")
    assert palette.colour("mine") == palette.colour("mine") in palette.FALLBACK


# --- layout checks shared by the figure tests -----------------------------------------------------


def _all_axes(fig):
    """The figure's axes and their insets (an inset is a child of its parent axes)."""
    return fig.axes + [child for parent in fig.axes for child in parent.child_axes]


def _texts(fig):
    """(kind, bbox) of every visible label-like text of a drawn figure, and the axes' boxes."""
    renderer = fig.canvas.get_renderer()
    labels, ticks, axes = [], [], []
    if fig._suptitle is not None and fig._suptitle.get_text():
        labels.append(("suptitle", fig._suptitle.get_window_extent(renderer)))
    for leg in fig.legends:
        labels.append(("figure legend", leg.get_window_extent(renderer)))
    for i, ax in enumerate(_all_axes(fig)):
        if not ax.axison:
            continue
        axes.append((i, ax.get_window_extent(renderer)))
        for kind, text in (("title", ax.title), ("title", ax._left_title), ("title", ax._right_title),
                           ("xlabel", ax.xaxis.label), ("ylabel", ax.yaxis.label)):
            if text.get_visible() and text.get_text():
                labels.append((f"{kind} of axes {i}", text.get_window_extent(renderer)))
        if ax.get_legend() is not None:
            labels.append((f"legend of axes {i}", ax.get_legend().get_window_extent(renderer)))
        for t in ax.get_xticklabels() + ax.get_yticklabels():
            if t.get_visible() and t.get_text():
                ticks.append((f"tick {t.get_text()!r} of axes {i}", t.get_window_extent(renderer)))
    return labels, ticks, axes


def _overlap(a, b, slack: float = 1.0) -> bool:
    """Boxes that share more than `slack` pixels each way (anti-aliased edges may touch)."""
    return min(a.x1, b.x1) - max(a.x0, b.x0) > slack and min(a.y1, b.y1) - max(a.y0, b.y0) > slack


def check_layout(fig, name: str, twins: bool = False):
    """No legend or axes lies on another axes (nothing hides data); no title, axis label or legend
    overlaps another text; every axis that shows tick labels is named with a unit."""
    fig.canvas.draw()
    labels, ticks, axes = _texts(fig)
    for (i, a), (j, b) in itertools.combinations(axes, 2):
        same = abs(a.x0 - b.x0) < 1 and abs(a.x1 - b.x1) < 1 and abs(a.y0 - b.y0) < 1 and abs(a.y1 - b.y1) < 1
        assert not _overlap(a, b) or (twins and same), f"{name}: axes {i} and {j} overlap (an inset hides data)"
    for kind, box in labels:
        if "legend" in kind:
            for i, a in axes:
                assert not _overlap(box, a), f"{name}: the {kind} lies on axes {i}"
    for (k1, b1), (k2, b2) in itertools.combinations(labels + ticks, 2):
        if (k1, b1) in ticks and (k2, b2) in ticks:
            continue
        assert not _overlap(b1, b2), f"{name}: {k1} collides with {k2}"
    unit = r"\[.+\]|\(category\)"
    for ax in _all_axes(fig):
        if not ax.axison:
            continue
        if any(t.get_visible() and t.get_text() for t in ax.get_xticklabels()):
            assert re.search(unit, ax.get_xlabel()), f"{name}: x axis {ax.get_xlabel()!r} has no unit"
        if any(t.get_visible() and t.get_text() for t in ax.get_yticklabels()):
            assert re.search(unit, ax.get_ylabel()), f"{name}: y axis {ax.get_ylabel()!r} has no unit"


# --- the paper's figures ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def results(preset_run):
    return {"A": preset_run("paper-A"), "B": preset_run("paper-B")}


@pytest.mark.parametrize("filename", [f for f in figures.ALL if f != "fig10_final_configurations.png"])
def test_paper_figures_hide_nothing_and_carry_units(results, captured, filename, tmp_path):
    figures.ALL[filename](results, tmp_path / filename)
    (fig,) = captured
    check_layout(fig, filename)
    for ax in fig.axes:  # every case's curve in its palette colour
        for line in ax.get_lines():
            for case in ("A", "B"):
                if line.get_label().endswith(f"case {case}") or line.get_label().startswith(f"case {case}:"):
                    assert line.get_color() == palette.colour(case)


def test_fig9_shows_the_rebound_and_zooms_on_the_impact_beside_it(results, captured, tmp_path):
    figures.fig9_force(results, tmp_path / "f.png")
    (fig,) = captured
    main, zoom = [ax for ax in fig.axes if ax.axison]
    b = results["B"]
    t, f = b.t, b["contact_force_norm"]
    # The rebound the README discusses: case B's largest force after the impact window.
    t_c = min(r.summary_record.first_contact_time_s for r in results.values())
    after = t > t_c + figures.ZOOM_AFTER
    k = np.flatnonzero(after)[np.argmax(f[after])]
    assert 1.2 < t[k] < 1.35 and 35 < f[k] < 50  # the 43.5 N rebound near 1.26 s (docs/design-notes.md)
    x_lo, x_hi = main.get_xlim()
    assert x_lo <= t[0] and x_hi >= t[-1]  # the whole run on the main axes ...
    y_lo, y_hi = main.get_ylim()
    assert y_lo <= 0 and y_hi >= max(f.max(), results["A"]["contact_force_norm"].max(), figures.PAPER["A"]["peak"])
    assert zoom.get_xlim() == pytest.approx((t_c - figures.ZOOM_BEFORE, t_c + figures.ZOOM_AFTER))
    # ... and the zoom in axes of its own, beside it (check_layout: no overlap with the main axes).
    check_layout(fig, "fig9")


def test_fig9_legend_shows_the_papers_values_in_their_cases_colours(results, captured, tmp_path):
    """The paper's peak and final of a case are drawn in that case's colour; the legend entry must be
    the drawn line itself (not a black stand-in), so a reader matches it to its curve."""
    figures.fig9_force(results, tmp_path / "f.png")
    (fig,) = captured
    (legend,) = fig.legends
    entries = dict(zip([t.get_text() for t in legend.get_texts()], legend.legend_handles, strict=True))
    drawn = [line for ax in fig.axes for line in ax.get_lines() if len(line.get_xdata())]
    for case in ("A", "B"):
        for what, style in (("peak", "--"), ("final", ":")):
            label = f"paper's {what}, case {case}: {figures.PAPER[case][what]:.0f} N"
            handle = entries[label]
            assert handle.get_color() == palette.colour(case) and handle.get_linestyle() == style
            assert any(line.get_label() == label and line.get_color() == palette.colour(case) for line in drawn)
    for label, handle in entries.items():  # no legend entry in a colour that no drawn line of it has
        if hasattr(handle, "get_xdata") and label.startswith("paper's"):
            assert any(line.get_color() == handle.get_color() and line.get_label() == label for line in drawn), label


def test_extensions_figure_gives_every_variant_its_colour(results, captured, tmp_path):
    runs = {"paper-A": results["A"], "paper-B": results["B"]}
    short = {name: vphri_mj.simulate(vphri_mj.preset(name)) for name in ("paper-B-physical", "paper-A-stop")}
    figures.extensions_force({**runs, **short}, tmp_path / "e.png")
    (fig,) = captured
    check_layout(fig, "extensions")
    colours = {line.get_label(): line.get_color() for line in fig.axes[0].get_lines()}
    assert colours == {name: palette.colour(name) for name in {**runs, **short}}


# a fresh Python process (the package imported anew, about 1-3 s of CPU): the slow tier, like other subprocess runs
@pytest.mark.slow
def test_importing_the_plotting_modules_changes_no_global_state():
    # A notebook's backend survives importing vphri_mj's figure, report and video modules and
    # drawing a report: no matplotlib.use, and the figures do not go through pyplot (mediapy, which
    # the video module imports, imports pyplot itself; that does not change the backend).
    code = """
import sys, matplotlib
before = matplotlib.get_backend()
import vphri_mj.report.figures, vphri_mj.studies.sweep.report
from vphri_mj.studies.sweep.envelope import envelope_figure
env = [{"case": "A", "body_region": "hand", "mount": "transient", "robot": "ur3", "robot_moving_mass_kg": 8.63,
        "payload_kg": 0.0, "bound": "between", "safe_tcp_speed_mm_s": 500.0, "lowest_tcp_speed_mm_s": 300.0,
        "iso_pfl_speed_mm_s": 1400.0, "invalid_points": []}]
envelope_figure(env, "x").savefig(__import__("io").BytesIO(), format="png")
assert "matplotlib.pyplot" not in sys.modules
import vphri_mj.report.video
assert matplotlib.get_backend() == before == "svg", matplotlib.get_backend()
import mediapy
mediapy.compress_video([__import__("numpy").zeros((16, 16, 3), "uint8")] * 2, fps=2)  # ffmpeg found
"""
    env = {**os.environ, "MPLBACKEND": "svg"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]


# --- sweep reports ----------------------------------------------------------------------------------

#: Synthetic sweep rows: a peak force linear in the TCP speed at contact, F = c v, with c per case and
#: region, so that the highest safe tested speed is known (the fastest with c v within the limit) and
#: every kind of bound occurs; case B's fastest hand run is invalid (joint speed over its rating).
SPEEDS = (0.3, 0.5, 0.7, 0.9)
SLOPE = {("A", "hand"): 700.0, ("A", "chest"): 200.0, ("A", "abdomen"): 1000.0,
         ("B", "hand"): 200.0, ("B", "chest"): 250.0, ("B", "abdomen"): 200.0,
         ("B-physical", "hand"): 600.0, ("B-physical", "chest"): 300.0, ("B-physical", "abdomen"): 900.0}


def _rows():
    rows = []
    for (case, region), c in SLOPE.items():
        for tf, v in zip((3.0, 2.0, 1.5, 1.0), SPEEDS, strict=True):
            invalid = (case, region, v) == ("B", "hand", SPEEDS[-1])
            rows.append({"status": "ok", "case": case, "body_region": region, "wall.body_region": region,
                         "trajectory.t_final": str(tf), "duration": str(tf), "robot": "ur3",
                         "robot_moving_mass_kg": "8.63", "payload_kg": "0.0", "wall.mount": "transient",
                         "tcp_speed_at_contact_mm_s": str(1000 * v), "peak_tcp_speed_mm_s": str(1100 * v),
                         "peak_contact_force_N": str(c * v), "final_contact_force_N": str(0.1 * c),
                         "peak_within_transient_limit": str(c * v <= iso.REGIONS[region].transient_N),
                         "final_within_quasi_static_limit": str(0.1 * c <= iso.REGIONS[region].quasi_static_N),
                         "valid": str(not invalid), "invalid_reason": "joint speed: wrist_3_joint 2x" if invalid
                         else "", "iso_transient_limit_N": str(iso.REGIONS[region].transient_N)})
    return rows


SWEEP = SimpleNamespace(name="synthetic", axes=(Axis(("case",)), Axis(("wall.body_region",)),
                                                 Axis(("trajectory.t_final", "duration"))))


def test_envelope_values_and_kinds_of_bound():
    env = {(e["case"], e["body_region"]): e for e in envelope.envelope(_rows())}
    for key, c in SLOPE.items():
        limit = iso.REGIONS[key[1]].transient_N
        e = env[key]
        safe = [v for v in SPEEDS if c * v <= limit]
        if key == ("B", "hand"):  # safe at every valid speed; the invalid fastest caps it: not "at least"
            assert e["bound"] == "between" and e["capped_by"].startswith("invalid at speed scale 1")
            assert e["safe_tcp_speed_mm_s"] == pytest.approx(1000 * SPEEDS[-2]) and e["invalid_runs"] == 1
        elif len(safe) == len(SPEEDS):  # every speed passed: the fastest tried, as a lower bound
            assert e["bound"] == "at least" and e["safe_tcp_speed_mm_s"] == pytest.approx(1000 * SPEEDS[-1])
        elif not safe:  # not even the slowest: none, never "below 0.00"
            assert e["bound"] == "none" and e["safe_tcp_speed_mm_s"] is None
            assert e["note"].startswith("none of the tested speeds (lowest 300 mm/s")
        else:
            assert e["bound"] == "between" and e["safe_tcp_speed_mm_s"] == pytest.approx(1000 * max(safe))
    assert {e["bound"] for e in env.values()} == {"between", "at least", "none"}


def test_sweep_report_uses_the_palette_and_shows_bounds_as_bounds(captured, tmp_path):
    written = sweep_report.report(SWEEP, _rows(), tmp_path)
    assert {"envelope.png", "envelope.csv", "envelope.txt", "heatmap_A", "heatmap_B-physical"} <= set(written)
    names = [k for k in written if not k.endswith((".csv", ".txt"))]
    assert len(captured) == len(names)
    for fig, name in zip(captured, names, strict=True):
        check_layout(fig, name)
    # Force against T_f: a row of panels per body region (never averaged across regions), a line per
    # case in its colour, the region's transient limit on the peak panel, its quasi-static one on the final.
    force = captured[names.index("force_vs_trajectory.t_final+duration")]
    regions = sorted({r for _, r in SLOPE})
    assert len(force.axes) == 2 * len(regions)
    for i, region in enumerate(regions):
        peak_ax, final_ax = force.axes[2 * i], force.axes[2 * i + 1]
        assert peak_ax.get_title().startswith(region) and final_ax.get_title().startswith(region)
        cases = [line for line in peak_ax.get_lines() if line.get_label().startswith("case")]
        assert [line.get_color() for line in cases] == [palette.colour(c) for c in ("A", "B", "B-physical")]
        limits = [line for line in peak_ax.get_lines() if "limit" in line.get_label()]
        assert [line.get_ydata()[0] for line in limits] == [iso.REGIONS[region].transient_N]
        limits = [line for line in final_ax.get_lines() if "limit" in line.get_label()]
        assert [line.get_ydata()[0] for line in limits] == [iso.REGIONS[region].quasi_static_N]
        marks = [line for line in peak_ax.get_lines() if line.get_marker() == "x"]
        assert len(marks) == (region == "hand")  # the invalid run: its own mark, in the hand's row only
    # Case B's mean at T_f = 1 s on the hand is not drawn: its one run there is invalid.
    (hand_b,) = [line for line in force.axes[2 * regions.index("hand")].get_lines() if line.get_label() == "case B"]
    assert sorted(hand_b.get_xdata()) == [1.5, 2.0, 3.0]
    legend = [t.get_text() for t in force.legends[0].get_texts()]
    assert legend[:3] == ["case A", "case B", "case B-physical"] and any("invalid" in t for t in legend)
    env_fig = captured[-1]
    ax = env_fig.axes[0]
    env = envelope.envelope(_rows())
    drawn = [e for e in env if e["bound"] != "none"]
    bars = ax.patches
    assert len(bars) == len(drawn)
    slots = sorted({f"{e['body_region']} (transient)" for e in env})
    assert [t.get_text() for t in ax.get_xticklabels()] == slots
    for bar, e in zip(bars, sorted(drawn, key=lambda e: (e["case"], e["body_region"])), strict=True):
        assert bar.get_height() == pytest.approx(e["safe_tcp_speed_mm_s"])
        assert to_rgb(bar.get_edgecolor()) == pytest.approx(to_rgb(palette.colour(e["case"])))
        assert bar.get_hatch() == {"between": None, "at least": "//"}[e["bound"]]
    # Gaps between regions: the last bar of a region ends well before the first of the next.
    by_x = sorted(bars, key=lambda p: p.get_x())
    for r in range(len(slots) - 1):
        left = [p for p in by_x if r - 0.5 < p.get_x() + p.get_width() / 2 < r + 0.5]
        right = [p for p in by_x if r + 0.5 < p.get_x() + p.get_width() / 2 < r + 1.5]
        if left and right:
            assert min(p.get_x() for p in right) - max(p.get_x() + p.get_width() for p in left) > 0.15
    # Every lower bound is said in words next to its arrow; every "none" in words.
    words = [t.get_text() for t in ax.texts]
    n_bounds = sum(e["bound"] == "at least" for e in env)
    assert sum(w.startswith("at least") for w in words) == n_bounds
    assert sum(w.startswith("none") for w in words) == sum(e["bound"] == "none" for e in env)
    assert not any("below 0.00" in w for w in words)
    arrows = [c for c in ax.get_children() if type(c).__name__ == "Annotation"]
    assert len(arrows) == n_bounds
    legend_text = " ".join(t.get_text() for t in env_fig.legends[0].get_texts())
    assert "at least" in legend_text and "none" in legend_text and "invalid run" in legend_text


def test_heat_map_axes_name_their_keys_and_units(captured, tmp_path):
    sweep = SimpleNamespace(name="sd", axes=(Axis(("case",)), Axis(("wall.stiffness",)), Axis(("wall.damping",))))
    rows = [{"status": "ok", "case": case, "wall.stiffness": str(ks), "wall.damping": str(d),
             "peak_contact_force_N": str(math.sqrt(ks) * (1 + (case == "B"))), "final_contact_force_N": "1",
             "valid": str(not (case == "B" and ks == 4e4 and d == 40.0)), "invalid_reason": ""}
            for case in ("A", "B") for ks in (1e4, 4e4) for d in (0.0, 40.0)]
    written = sweep_report.report(sweep, rows, tmp_path)
    assert "envelope.png" not in written  # no case x region x speed: no envelope
    heat = captured[-2:]
    for fig in heat:
        check_layout(fig, "heatmap")
        ax = fig.axes[0]
        assert ax.get_xlabel() == "wall.stiffness [N/m]" and ax.get_ylabel() == "wall.damping [N s/m]"
        assert fig.axes[1].get_ylabel().startswith("peak contact force [N]")  # the colour bar
    # One colour scale for both cases, so that A's and B's maps compare.
    assert heat[0].axes[0].images[0].get_clim() == heat[1].axes[0].images[0].get_clim()
    # B's invalid run (40 N/mm, 40 N s/m) is a hatched cell marked invalid, never a blank or a value.
    ax = heat[1].axes[0]
    assert np.ma.is_masked(ax.images[0].get_array()[1, 1])  # no value drawn for it
    (cell,) = [p for p in ax.patches if p.get_hatch() == "xx"]
    assert cell.get_xy() == (0.5, 0.5)
    assert [t.get_text() for t in ax.texts if t.get_position() == (1, 1)] == ["invalid (1)"]
    assert sweep_labels.key_unit("trajectory.t_final") == "s" and sweep_labels.key_unit("case") is None


# --- the benchmark's words -------------------------------------------------------------------------


def _bench_out(**kw):
    out = {"ratio": 1.25, "ratio_case_a": 1.2, "ratio_of_minima": 1.24, "ratio_case_a_of_minima": 1.19,
           "parallel_runs": 8, "parallel_workers": 2, "parallel_speedup": 1.7, "serial_s": 3.4, "parallel_s": 2.0,
           "raw_spread": 1.1, "full_spread": 1.1, "full_case_a_spread": 1.1, "busy": False}
    out.update(kw)
    out["busy"] = out["raw_spread"] > bench.BUSY_SPREAD
    return out


def test_bench_says_a_slow_down_is_a_slow_down():
    v = bench.verdicts(_bench_out(parallel_speedup=0.44, serial_s=1.0, parallel_s=1 / 0.44))
    assert "SLOWER" in v["parallel"] and "2.27x" in v["parallel"] and "faster" not in v["parallel"]
    assert "1.70x faster" in bench.verdicts(_bench_out())["parallel"]


def test_bench_calls_a_ratio_below_one_noise_and_a_wide_spread_busy():
    v = bench.verdicts(_bench_out(ratio_of_minima=0.97))
    assert "noise" in v["ratio_of_minima"] and "noise" not in v["ratio"]
    assert "25 % added" in v["ratio"]
    busy = bench.verdicts(_bench_out(raw_spread=2.3))
    assert "busy" in busy["spread"] and "unreliable" in busy["spread"]
    assert "agree" in bench.verdicts(_bench_out())["spread"]


def test_bench_times_each_round_by_both_clocks_from_the_clock_it_is_given():
    ticks = iter([(10.0, 5.0), (10.5, 5.2)])  # (wall, CPU) before and after: 0.5 s wall, 0.2 s CPU
    done = []
    assert bench._timed(lambda: done.append(1), 100, clock=lambda: next(ticks)) == pytest.approx((0.005, 0.002))
    assert done == [1]


def test_bench_ratios_are_the_medians_of_paired_alternating_rounds():
    """A fake clock: raw's CPU time drifts from round to round (a busy machine) and B takes 1.3x the raw time of
    its own round in three rounds of five, so the paired ratio is 1.3 where the ratio of the medians is 1.2; each
    timer's wall and CPU figures are kept apart, and the order reverses every other round."""
    calls = []
    raw_cpu = [1.0, 3.0, 1.1, 2.9, 1.2]
    b_over_raw = [1.3, 1.3, 1.3, 1.4, 1.2]

    def timer(name, cpu, wall):
        def t():
            k = len(calls) // 3  # the round: three timers a round
            calls.append(name)
            return wall, cpu(k)
        return t

    times = bench.paired_rounds({"raw": timer("raw", lambda k: raw_cpu[k], 2.0),
                                 "B": timer("B", lambda k: b_over_raw[k] * raw_cpu[k], 2.6),
                                 "A": timer("A", lambda k: 1.25 * raw_cpu[k], 2.5)}, rounds=5)
    assert calls[:6] == ["raw", "B", "A", "A", "B", "raw"] and len(calls) == 15
    cpu, wall = bench.figures(times, 1, "_cpu"), bench.figures(times, 0)
    assert cpu["ratio_cpu"] == pytest.approx(1.3) and cpu["ratio_case_a_cpu"] == pytest.approx(1.25)
    assert cpu["ratio_of_medians_cpu"] == pytest.approx(1.2)
    assert cpu["raw_us_per_step_cpu"] == pytest.approx(1.2e6) and cpu["raw_spread_cpu"] == pytest.approx(3.0)
    assert wall["ratio"] == pytest.approx(1.3) and wall["raw_spread"] == 1.0  # the wall clock's own figures
    assert set(wall) == {k.removesuffix("_cpu") for k in cpu}

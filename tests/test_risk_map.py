"""The risk map: the position grid against an independent forward kinematics of the task's path, the
highest-safe-speed rule on hand-made rows, a tiny map end to end (local and Dask give the same
files), the figure's layout, and the same sweep on a second robot through --base."""

import csv
import dataclasses
import math

import numpy as np
import pytest
from dask_cluster import local_cluster
from test_figures import check_layout

from vphri_mj.core.errors import ConfigError
from vphri_mj.robots import path as robot_path
from vphri_mj.studies.sweep import grid as sweep_grid
from vphri_mj.studies.sweep import riskfigure, tables
from vphri_mj.studies.sweep import riskmap as risk_map
from vphri_mj.studies.sweep.directory import sweep_to_toml
from vphri_mj.studies.sweep.expand import validate
from vphri_mj.studies.sweep.session import run_sweep
from vphri_mj.studies.sweep.spec import load_sweep, sweep_from_dict, with_base

# --- an independent flange path: UR's published standard DH and the paper's sixth-order scaling -----

#: UR's standard DH (d, a, alpha) from Universal Robots' "DH parameters for calculations of kinematics
#: and dynamics" (UR3, UR5e tables); the world frame is UR's base frame (models/*/README.md).
UR_DH = {
    "ur3": [(0.1519, 0, math.pi / 2), (0, -0.24365, 0), (0, -0.21325, 0), (0.11235, 0, math.pi / 2),
            (0.08535, 0, -math.pi / 2), (0.0819, 0, 0)],
    "ur5e": [(0.1625, 0, math.pi / 2), (0, -0.425, 0), (0, -0.3922, 0), (0.1333, 0, math.pi / 2),
             (0.0997, 0, -math.pi / 2), (0.0996, 0, 0)],
}


def flange_dh(dh, q) -> np.ndarray:
    """The flange position [m] by standard DH: T = prod Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)."""
    t = np.eye(4)
    for (d, a, alpha), th in zip(dh, q, strict=True):
        c, s, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
        t = t @ np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s], [0, sa, ca, d], [0, 0, 0, 1]])
    return t[:3, 3]


def independent_path(cfg, n: int = 20001) -> np.ndarray:
    """The flange path of a joint-space motion q0 + s(tau) (qf - q0), s the paper's sixth order
    15 tau^4 - 24 tau^5 + 10 tau^6 (trajectory.order = 6), sampled 50 times finer than the grid's."""
    assert cfg.trajectory.order == 6
    tau = np.linspace(0, 1, n)
    s = 15 * tau**4 - 24 * tau**5 + 10 * tau**6
    q0, qf = np.array(cfg.trajectory.q0), np.array(cfg.trajectory.qf)
    return np.array([flange_dh(UR_DH[cfg.robot.model], q0 + si * (qf - q0)) for si in s])


def measured_back(path: np.ndarray, along: float, pos, yaw: float):
    """(along-track offset, across, up [m], |cos| of the face normal to the travel) of a body part at `pos`
    measured from the path point at `along` of its length, in that point's horizontal travel frame (the
    direction of a chord 0.5 mm long centred on the point, one-sided at the ends)."""
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])

    def at(x):
        return np.array([np.interp(x, s, path[:, i]) for i in range(3)])

    target = along * s[-1]
    point = at(target)
    chord = at(min(target + CHORD_M / 2, s[-1])) - at(max(target - CHORD_M / 2, 0.0))
    h = chord[:2] / np.linalg.norm(chord[:2])
    left = np.array([-h[1], h[0]])
    d = np.asarray(pos) - point
    normal = np.array([-math.sin(yaw), math.cos(yaw)])  # the box's local y: its thinner half extent here
    return float(d[:2] @ h), float(d[:2] @ left), float(d[2]), abs(float(normal @ h))


#: The chord giving the independent travel direction [m]: off the tangent by at most kappa x 0.25 mm
#: = 0.8 mrad at the path's ends (radius 0.3 m; centred chords elsewhere are off by far less).
CHORD_M = 5e-4


GRID_DOC = {
    "name": "grid-geometry",
    "base": "paper-B",
    "axis": [{"key": "wall.pos", "grid": {"along": [0.0, 0.35, 0.8, 1.0], "across": [-0.1, 0.0, 0.07],
                                          "up": [-0.05, 0.0, 0.1]}},
             {"keys": ["trajectory.t_final", "duration"], "values": [[2.0, 2.0], [1.0, 1.0]]}],
}

# Tolerances. Positions are rounded to 1 um. The grid samples the path at 401 points (about 1-2 mm apart
# on these 0.4-0.7 m paths, whose flange turns on radii of 0.3 m and more): a point interpolated on a
# chord lies within the sagitta (1.7 mm)^2 / (8 x 0.3 m) = 1.2 um of the curve, and the chords' arc
# length is short by (1.7 mm / 0.3 m)^2 / 24 = 1.3e-6 of it (1 um). The grid's travel direction is the
# mean of two chords (the tangent to second order); this test's own chord (CHORD_M) is off the tangent by
# up to 0.8 mrad at the ends. So: the point on the path to 5 um; an offset of length r to 5 um + 1 mrad x r
# (1 mrad: the test's 0.8 plus the grid's second-order error); the face normal along the travel to 1 mrad.
TOL_POINT_M = 5e-6
TOL_DIRECTION_RAD = 1e-3


@pytest.mark.parametrize("base", ["paper-B", "ur5e-B"])
def test_the_grid_lies_where_the_forward_kinematics_of_the_path_says(base):
    sweep = sweep_from_dict(GRID_DOC)
    if base != "paper-B":
        sweep = with_base(sweep, base)  # the same file on another robot: its own path
    plan = validate(sweep)
    assert len(plan) == 4 * 3 * 3 * 2
    cfg = plan[0][2]
    path = independent_path(cfg)
    seen = set()
    for _, params, run_cfg in plan:
        along, across, up = (params[c] for c in sweep_grid.COLUMNS)
        pos, euler = params["wall.pos"], params["wall.euler"]
        assert list(run_cfg.wall.pos) == pos and list(run_cfg.wall.euler) == euler  # the run gets them
        assert euler[:2] == [0.0, 0.0]  # upright
        track, across_m, up_m, facing = measured_back(path, along, pos, euler[2])
        bound = TOL_POINT_M + TOL_DIRECTION_RAD * math.hypot(across, up)
        assert abs(track) < bound, (along, across, up, track)
        assert across_m == pytest.approx(across, abs=bound)
        assert up_m == pytest.approx(up, abs=TOL_POINT_M)
        assert facing == pytest.approx(1.0, abs=1 - math.cos(TOL_DIRECTION_RAD))
        seen.add((along, across, up, tuple(pos)))
    assert len(seen) == 4 * 3 * 3  # the speed does not move the body part (fractions of the length, not time)
    # The ends of the grid are the ends of the path.
    start = next(p for _, p, _ in plan if p["wall.pos.along"] == 0.0 and p["wall.pos.across"] == 0.0
                 and p["wall.pos.up"] == 0.0)
    np.testing.assert_allclose(start["wall.pos"], path[0], atol=TOL_POINT_M)


def test_a_path_in_a_vertical_stretch_borrows_the_nearest_horizontal_direction():
    # A pick: 0.1 m down, then 0.2 m along +x. On the descent the travel direction is +x (the next
    # horizontal stretch), so "across" is +y there too.
    down = np.column_stack([np.zeros(101), np.zeros(101), np.linspace(0.3, 0.2, 101)])
    along = np.column_stack([np.linspace(0, 0.2, 201), np.zeros(201), np.full(201, 0.2)])
    p = robot_path.Path3(np.vstack([down, along[1:]]))
    assert p.length == pytest.approx(0.3, abs=1e-12)
    pos, euler = robot_path.place(p, (0.2, 0.05, 0.3), 1 / 6, 0.04, 0.01)  # half way down
    np.testing.assert_allclose(pos, [0.0, 0.04, 0.26], atol=1e-9)
    assert euler == [0.0, 0.0, pytest.approx(-math.pi / 2)]  # local y (the thin side) along +x
    _, euler_x = robot_path.place(p, (0.05, 0.2, 0.3), 0.9, 0.0, 0.0)
    assert euler_x == [0.0, 0.0, 0.0]  # local x thinner: it turns to the travel instead
    with pytest.raises(ConfigError, match="only vertically"):
        robot_path.Path3(down)


def test_a_base_axis_places_each_base_on_its_own_path():
    doc = {"name": "two", "axis": [{"key": "base", "values": ["paper-B", "ur5e-B"]}, *GRID_DOC["axis"][:1]]}
    both = validate(sweep_from_dict(doc))
    for base in ("paper-B", "ur5e-B"):
        alone = validate(with_base(sweep_from_dict(GRID_DOC), base))
        mine = [p for _, p, _ in both if p["base"] == base]
        assert [p["wall.pos"] for p in mine] == [p["wall.pos"] for _, p, _ in alone[::2]]  # alone: x 2 speeds
        assert [p["wall.euler"] for p in mine] == [p["wall.euler"] for _, p, _ in alone[::2]]


def test_base_refusals():
    with pytest.raises(ConfigError, match="--base: sweep 'robots-envelope' has an axis over its base scenarios"):
        with_base(load_sweep("robots-envelope"), "ur5e-B")
    doc = {"name": "s", "base": "paper-B", "axis": [{"key": "joint.kmax", "values": [[1, 2, 3, 4, 5, 6]]}]}
    assert with_base(sweep_from_dict(doc), "ur5e-B").base == "ur5e-B"
    with pytest.raises(ConfigError, match="--base: unknown preset 'ur5-B'"):
        with_base(sweep_from_dict(doc), "ur5-B")
    # The built-in map's speed axis is the task's: a joint-space base has none, and is told what to choose.
    with pytest.raises(ConfigError, match="sets 'task.speed_scale', which this base does not have .*pick-place"):
        with_base(load_sweep("risk-map"), "ur5e-B")


@pytest.mark.parametrize("grid, match", [
    ({"along": [1.5]}, "grid.along value 1.5"),
    ({"across": [0.0]}, "needs along"),
    ({"along": [0.5], "sideways": [0.1]}, "unknown key"),
    ({"along": [0.5, 0.5]}, "twice"),
    ({"along": [0.5], "up": ["high"]}, "grid.up value 'high'"),
])
def test_a_bad_grid_is_refused_naming_the_axis_and_value(grid, match):
    doc = {"name": "bad", "base": "paper-B", "axis": [{"key": "wall.pos", "grid": grid}]}
    with pytest.raises(ConfigError, match=f"axis 1: .*{match}"):
        sweep_from_dict(doc)


def test_the_grid_owns_the_body_parts_pose():
    doc = {"name": "bad", "base": "paper-B", "axis": [{"key": "wall.pos", "grid": {"along": [0.5]}},
                                                     {"key": "wall.euler", "values": [[0, 0, 0]]}]}
    with pytest.raises(ConfigError, match="axis 2: wall.euler is set by the position grid of axis 1"):
        sweep_from_dict(doc)


def test_the_sweep_file_reads_back_with_its_grid():
    sweep = sweep_from_dict(GRID_DOC)
    import tomllib

    doc = tomllib.loads(sweep_to_toml(sweep))
    doc["base"] = "paper-B"
    back = sweep_from_dict(doc)
    assert back.axes == sweep.axes
    assert doc["axis"][0] == {"key": "wall.pos", "grid": GRID_DOC["axis"][0]["grid"]}


# --- the highest safe speed scaling -------------------------------------------------------------------


def _pts(*pairs):
    """(speed, row) pairs: safe True/False (a valid run within or over its limits), None (an invalid run)."""
    def row(safe):
        return {"status": "ok", "valid": str(safe is not None), "invalid_reason": "" if safe is not None else
                "joint speed: wrist_3_joint 3x rated", "peak_within_transient_limit": str(bool(safe)),
                "final_within_quasi_static_limit": "True"}
    return [(s, row(safe)) for s, safe in pairs]


def test_highest_safe_rule():
    hs = tables.highest_safe
    # Safe up to 1.5, unsafe at 2: 1.5, capped by the unsafe run.
    b = hs(_pts((2.0, False), (0.5, True), (1.0, True), (1.5, True)))
    assert (b.speed, b.kind, b.capped_by) == (1.5, "between", "unsafe at 2")
    # Every speed safe: the fastest, as a lower bound.
    b = hs(_pts((0.5, True), (1.0, True)))
    assert (b.speed, b.kind, b.non_monotone) == (1.0, "at least", False)
    # Unsafe at the slowest: nothing is safe, whatever is above.
    b = hs(_pts((0.5, False), (1.0, True)))
    assert b.speed is None and b.kind == "none" and b.non_monotone and b.lowest == 0.5
    # Non-monotone: unsafe at 1, safe again at 1.5: the chain ends at 0.5, flagged.
    b = hs(_pts((0.5, True), (1.0, False), (1.5, True), (2.0, False)))
    assert (b.speed, b.non_monotone) == (0.5, True)
    # An invalid run is not known to be safe: it caps the bound below it, named with its reason.
    b = hs(_pts((0.5, True), (1.0, None), (1.5, True)))
    assert (b.speed, b.non_monotone) == (0.5, True) and b.capped_by.startswith("invalid at 1 (joint speed")
    # Two runs at one speed: both must be valid and safe.
    b = hs(_pts((0.5, True), (1.0, True), (1.0, None)))
    assert b.speed == 0.5
    # A table without a valid column: no run is a measurement (SPEC), so nothing is safe.
    b = hs([(0.5, {"status": "ok", "peak_within_transient_limit": "True", "final_within_quasi_static_limit": "True"})])
    assert b.speed is None and "no valid column" in b.capped_by


HAND = {"iso_transient_limit_N": "280.0", "iso_quasi_static_limit_N": "140.0"}


def _row(rid, along, case, t_final, peak, final, status="ok", error=""):
    ok = status == "ok"
    return {"run_id": rid, "wall.pos.along": str(along), "wall.pos.across": "0.0", "wall.pos.up": "0.0",
            "wall.pos": f"[{0.2 * along}, -0.3, 0.25]", "wall.euler": "[0.0, 0.0, -1.0]", "wall.body_region": "hand",
            "case": case, "trajectory.t_final": str(t_final), "duration": str(t_final), "status": status,
            "error": error, "body_region": "hand" if ok else "", "valid": str(ok),
            "invalid_reason": "" if ok else f"diverged: {error}",
            # The TCP speed at contact [mm/s]: 400 mm/s at the base's own speed (T_f = 2 s), scaling as 1/T_f.
            "tcp_speed_at_contact_mm_s": str(800.0 / t_final), "peak_tcp_speed_mm_s": str(1000.0 / t_final),
            "robot": "ur3", "robot_moving_mass_kg": "8.63", "payload_kg": "0.0",
            **({**HAND, "peak_contact_force_N": str(peak), "final_contact_force_N": str(final),
                "peak_over_transient_limit": str(peak / 280.0),
                "peak_within_transient_limit": str(peak <= 280.0),
                "final_within_quasi_static_limit": str(final <= 140.0)} if ok else {})}


TABLE_DOC = {"name": "hand-made", "base": "paper-B",
             "axis": [{"key": "wall.pos", "grid": {"along": [0.5, 0.9]}}, {"key": "case", "values": ["A", "B"]},
                      {"keys": ["trajectory.t_final", "duration"],
                       "values": [[4.0, 4.0], [2.0, 2.0], [1.3333333333, 1.3333333333], [1.0, 1.0]]}]}


def test_the_table_on_hand_made_rows():
    sweep = sweep_from_dict(TABLE_DOC)
    # paper-B's T_f is 2 s: T_f 4, 2, 1.333, 1 s are speed scalings 0.5, 1, 1.5, 2.
    rows = [
        # along 0.5, A: safe to 1.5 (the final force breaks it at 2, the peak stays within).
        _row("00000", 0.5, "A", 4.0, 100, 10), _row("00001", 0.5, "A", 2.0, 150, 20),
        _row("00002", 0.5, "A", 1.3333333333, 200, 30), _row("00003", 0.5, "A", 1.0, 250, 150),
        # along 0.5, B: non-monotone (unsafe at 1, safe at 1.5).
        _row("00004", 0.5, "B", 4.0, 100, 0), _row("00005", 0.5, "B", 2.0, 300, 0),
        _row("00006", 0.5, "B", 1.3333333333, 270, 0), _row("00007", 0.5, "B", 1.0, 400, 0),
    ] + [_row(f"{8 + i:05d}", 0.9, case, t, None, None, status="failed", error="ConfigError: the arm starts inside")
         for i, (case, t) in enumerate((c, t) for c in "AB" for t in (4.0, 2.0, 1.3333333333, 1.0))]
    entries = risk_map.table(sweep, rows)
    assert [(e["along_fraction"], e["case"]) for e in entries] == [(0.5, "A"), (0.5, "B"), (0.9, "A"), (0.9, "B")]
    a, b, fa, _ = entries
    assert a["highest_safe_speed_scale"] == 1.5 and a["non_monotone"] is False
    assert a["speed_scales_tried"] == "0.5 1 1.5 2"
    # The verdict is the run at the task's own speed (scaling 1, T_f = 2 s); the worst over all beside it.
    assert a["verdict_speed_scale"] == 1.0 and a["peak_contact_force_N"] == 150.0
    assert a["peak_over_transient_limit"] == pytest.approx(150 / 280)
    assert a["max_peak_over_transient_limit"] == pytest.approx(250 / 280)
    assert b["highest_safe_speed_scale"] == 0.5 and b["non_monotone"] is True and "non-monotone" in b["note"]
    assert b["peak_within_transient_limit"] is False
    assert fa["status"] == "failed" and fa["highest_safe_speed_scale"] is None and "inside" in fa["note"]
    assert (a["base"], a["robot"], a["x_m"], a["yaw_rad"]) == ("paper-B", "ur3", 0.1, -1.0)  # x = 0.2 along
    text = risk_map.csv_text(entries)
    head, *lines = list(csv.reader(text.splitlines()))
    assert tuple(head) == risk_map.CSV_COLUMNS and len(lines) == 4
    assert dict(zip(head, lines[0], strict=True))["highest_safe_speed_scale"] == "1.5"
    assert dict(zip(head, lines[2], strict=True))["highest_safe_speed_scale"] == ""


def test_the_table_counts_invalid_runs_apart_and_answers_in_mm_per_s():
    sweep = sweep_from_dict(TABLE_DOC)
    rows = [_row("00000", 0.5, "A", 4.0, 100, 10), _row("00001", 0.5, "A", 2.0, 150, 20),
            _row("00002", 0.5, "A", 1.3333333333, 200, 30), _row("00003", 0.5, "A", 1.0, 250, 20),
            # B: invalid at its own speed (scaling 1), valid and safe above it.
            _row("00004", 0.5, "B", 4.0, 100, 0), _row("00005", 0.5, "B", 2.0, 100, 0),
            _row("00006", 0.5, "B", 1.3333333333, 100, 0), _row("00007", 0.5, "B", 1.0, 100, 0)]
    rows[5] = {**rows[5], "valid": "False", "invalid_reason": "joint speed: wrist_3_joint 17.3x rated"}
    a, b = risk_map.table(sweep, rows)
    # A: every run valid and safe: at least scaling 2, at 800 / 1 = 800 mm/s at contact (1000 mm/s peak).
    assert (a["highest_safe_speed_scale"], a["highest_safe_tcp_speed_mm_s"]) == (2.0, 800.0)
    assert a["highest_safe_peak_tcp_speed_mm_s"] == 1000.0 and a["note"].startswith("at least")
    assert (a["runs"], a["valid_runs"], a["invalid_runs"], a["valid"]) == (4, 4, 0, True)
    # The formula's speed for the UR3 (8.63 kg, no payload), a clamped hand: the quasi-static 140 N,
    # mu = m_R = 4.315 kg (a clamped hand cannot recoil), k = 75 N/mm: 140 / sqrt(4.315 x 75000) = 0.2461 m/s.
    assert a["iso_pfl_contact"] == "quasi-static"
    assert a["iso_pfl_speed_mm_s"] == pytest.approx(246.1, abs=0.5)
    # B: the invalid run at scaling 1 (400 mm/s at contact) caps it at 0.5 (200 mm/s), though 1.5 and 2 pass.
    assert (b["highest_safe_speed_scale"], b["highest_safe_tcp_speed_mm_s"]) == (0.5, 200.0)
    assert b["capped_by"].startswith("invalid at speed scale 1 (400 mm/s at contact) (joint speed: wrist_3_joint")
    assert (b["valid_runs"], b["invalid_runs"], b["invalid_reasons"]) == (3, 1, "joint speed 1")
    assert b["non_monotone"] is True
    # Its verdict at its own speed is no verdict: valid False, no forces, no within/over.
    assert b["valid"] is False and b["invalid_reason"].startswith("joint speed")
    assert b["peak_contact_force_N"] is None and b["peak_within_transient_limit"] is None
    # Nothing valid at the slowest speed: "none of the tested speeds (lowest ...)", never "below 0.00".
    rows[4] = {**rows[4], "valid": "False", "invalid_reason": "penetration: 35 mm"}
    _, b = risk_map.table(sweep, rows)
    assert b["highest_safe_speed_scale"] is None
    assert b["note"].startswith("none of the tested speeds (lowest 200 mm/s at contact, speed scale 0.5)")
    assert "below 0.00" not in risk_map.csv_text([b])


def test_the_figure_hides_nothing_and_colours_by_the_highest_safe_speed(captured, tmp_path):
    doc = {**TABLE_DOC, "axis": [*TABLE_DOC["axis"][:1], {"key": "wall.body_region", "values": ["hand", "lower_arm"]},
                                 {"key": "case", "values": ["A", "B", "B-physical"]}, TABLE_DOC["axis"][2]]}
    sweep = sweep_from_dict(doc)
    rows = []
    for along in (0.5, 0.9):
        for region in ("hand", "lower_arm"):
            for case in ("A", "B", "B-physical"):
                for t, peak in ((4.0, 100), (2.0, 200 if case == "A" else 300), (1.3333333333, 260), (1.0, 300)):
                    failed = along == 0.9 and case == "A"
                    row = _row(f"{len(rows):05d}", along, case, t, None if failed else peak, 10,
                               status="failed" if failed else "ok", error="inside")
                    rows.append({**row, "wall.body_region": region})
    written = risk_map.write(sweep, rows, tmp_path, lambda fig, path: captured.append(fig) or str(path))
    assert set(written) == {"risk_map.csv", "risk_map.png"}
    (fig,) = captured
    check_layout(fig, "risk_map.png")
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == 2 * 2 * 3  # per region a row of top views and one of side views, a column per case
    titles = [ax.get_title() for ax in panels]
    assert titles[:3] == ["case A, hand: top view", "case B, hand: top view", "case B-physical, hand: top view"]
    assert titles[3] == "case A, hand: side view (developed)" and titles[6] == "case A, lower_arm: top view"
    # Case A: safe to 1.5 at along 0.5 (a dot coloured 1.5), failed at 0.9 (a grey x, no colour).
    dots = [c for c in panels[0].collections if c.get_array() is not None]
    assert [float(v) for c in dots for v in c.get_array()] == [1.5]
    # Case B: 0.5 at both positions (its peak passes 280 N at scaling 1).
    dots = [c for c in panels[1].collections if c.get_array() is not None]
    assert [float(v) for c in dots for v in c.get_array()] == [0.5, 0.5]
    # Every panel's path is the base's flange path.
    path = robot_path.flange_path(validate(sweep)[0][2])
    np.testing.assert_allclose(panels[0].get_lines()[0].get_xydata(), path[:, :2])


def test_a_view_stacks_positions_into_their_worst():
    def entry(x, y, value, note="", status="ok"):
        return {"x_m": x, "y_m": y, "status": status, "highest_safe_speed_scale": value, "note": note,
                "non_monotone": False}

    marks = riskfigure._marks([entry(0, 0, 1.0, "at least"), entry(0.001, 0, 0.5), entry(0.5, 0, None),
                             entry(1.0, 0, None, status="failed")], lambda e: (e["x_m"], e["y_m"]), span=1.0)
    assert [(m["x"], m["value"], m["bound"], m["none"], m["ran"]) for m in marks] == [
        (0, 0.5, False, False, True), (0.5, math.inf, True, True, True), (1.0, math.inf, True, False, False)]


# --- end to end ---------------------------------------------------------------------------------------

TINY = {
    "name": "tiny-risk-map",
    "base": "paper-B",
    "axis": [{"key": "wall.pos", "grid": {"along": [0.1, 0.5], "across": [0.0], "up": [0.0]}},
             {"key": "wall.body_region", "values": ["hand"]},
             {"key": "case", "values": ["B"]},
             {"keys": ["trajectory.t_final", "duration"], "values": [[2.0, 2.0], [1.0, 1.0]]}],
}


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _by_hand(scales, runs):
    """The highest speed scaling whose run and every slower one are valid and within both limits."""
    best = None
    for s, r in zip(scales, runs, strict=True):
        if not (r["status"] == "ok" and r["valid"] == "True" and r["peak_within_transient_limit"] == "True"
                and r["final_within_quasi_static_limit"] == "True"):
            break
        best = s
    return best


def _check_entry(entry, scales, runs, verdict: int):
    """A risk map entry against its position's runs (in `scales` order): its highest safe scaling is the one found
    by hand, and its forces are the verdict run's, runs[verdict] (blank for an invalid one)."""
    expected = _by_hand(scales, runs)
    assert entry["highest_safe_speed_scale"] == ("" if expected is None else repr(expected))
    if runs[verdict]["valid"] == "True":
        assert float(entry["peak_contact_force_N"]) == float(runs[verdict]["peak_contact_force_N"])
    else:
        assert entry["peak_contact_force_N"] == "" and entry["valid"] == "False"


@pytest.mark.slow
def test_a_tiny_risk_map_end_to_end_locally_and_on_dask(tmp_path):
    pytest.importorskip("distributed")
    sweep = sweep_from_dict(TINY)
    local = run_sweep(sweep, tmp_path / "local", workers=2, log=lambda *_: None)
    assert local["complete"] and local["runs"] == 4
    for name in ("risk_map.csv", "risk_map.png"):
        assert (tmp_path / "local" / name).is_file()
    entries = _read(tmp_path / "local" / "risk_map.csv")
    assert len(entries) == 2
    start, mid = entries
    # 10 % of the way (41 mm) the arm's wrist is already inside the 0.1 m thick box: a finding, not an error.
    assert start["status"] == "failed" and "starts inside" in start["note"]
    assert mid["status"] == "ok" and mid["speed_scales_tried"] == "1 2"
    runs = [r for r in _read(tmp_path / "local" / "results.csv") if r["wall.pos.along"] == "0.5"]
    _check_entry(mid, [1.0, 2.0], runs, verdict=0)  # the verdict run: scaling 1, T_f 2 s
    with local_cluster() as cluster:
        dask = run_sweep(sweep, tmp_path / "dask", scheduler=cluster.scheduler_address, log=lambda *_: None)
    assert dask["complete"]
    for name in ("results.csv", "risk_map.csv"):
        assert (tmp_path / "dask" / name).read_text() == (tmp_path / "local" / name).read_text()


@pytest.mark.slow
def test_the_built_in_risk_map_on_another_robot_by_base(tmp_path, capsys):
    from vphri_mj.cli.main import main

    sweep = load_sweep("risk-map")
    other = with_base(sweep, "ur5e-pick-place-B")  # every axis, task.speed_scale too, exists there
    assert other.axes == sweep.axes and other.base == "ur5e-pick-place-B"
    # The positions alone (the grid axis; the other axes only multiply them), on each robot's own path.
    ur3, ur5e = (validate(dataclasses.replace(s, axes=s.axes[:1])) for s in (sweep, other))
    assert len(ur3) == len(ur5e) == 6 * 3 * 2
    assert {cfg.robot.model for _, _, cfg in ur5e} == {"ur5e"}
    assert not {tuple(p["wall.pos"]) for _, p, _ in ur3} & {tuple(p["wall.pos"]) for _, p, _ in ur5e}
    # The CLI on a tiny file: --base is recorded, resumes, and another base is refused in its directory.
    path = tmp_path / "tiny.toml"
    path.write_text('name = "tiny"\nbase = "paper-B"\n[[axis]]\nkey = "wall.pos"\n'
                    'grid = { along = [0.6], across = [0.0], up = [0.0] }\n[[axis]]\nkey = "case"\n'
                    'values = ["A"]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--base", "ur5e-B", "--out", str(out), "--workers", "1"]) == 0
    assert "ur5e-B" in (out / "sweep.toml").read_text() and 'model = "ur5e"' in (out / "base.toml").read_text()
    (entry,) = _read(out / "risk_map.csv")
    assert entry["robot"] == "ur5e" and entry["base"] == "ur5e-B"
    assert main(["sweep", str(path), "--base", "ur5e-B", "--out", str(out)]) == 0  # nothing left to do
    capsys.readouterr()
    assert main(["sweep", str(path), "--base", "panda-B", "--out", str(out)]) == 2  # bad input, no traceback
    assert "another sweep's results" in capsys.readouterr().err
    assert main(["sweep", str(path), "--base", "no-such-robot", "--out", str(tmp_path / "other")]) == 2
    assert "--base: unknown" in capsys.readouterr().err and not (tmp_path / "other").exists()


# --- a task base: the pick and place, its speed scaling as the speed axis -----------------------------


@pytest.mark.slow
def test_a_task_base_with_its_speed_scale_axis(tmp_path):
    from vphri_mj.robots.motion import flange_path

    doc = {"name": "tiny-task", "base": "ur3-pick-place-B",
           "axis": [{"key": "wall.pos", "grid": {"along": [0.0, 0.45]}}, {"key": "case", "values": ["A"]},
                    {"key": "task.speed_scale", "values": [0.3, 0.5]}]}
    sweep = sweep_from_dict(doc)
    plan = validate(sweep)
    assert [p["task.speed_scale"] for _, p, _ in plan] == [0.3, 0.5, 0.3, 0.5]
    assert plan[0][2].duration > plan[1][2].duration  # a slower task is retimed, its run lasts longer
    # On the task's own flange path, sampled here 10 times finer than the grid (0.4 mm apart on its 1.6 m):
    # the start at home's flange (to the grid's 1 um rounding), the other within half a sample of a sample.
    _, path = flange_path(plan[0][2], 4001)
    spacing = float(np.max(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    np.testing.assert_allclose(plan[0][1]["wall.pos"], path[0], atol=1e-6)
    assert np.min(np.linalg.norm(path - plan[2][1]["wall.pos"], axis=1)) <= spacing / 2 + 1e-6
    run_sweep(sweep, tmp_path / "out", workers=2, log=lambda *_: None)
    start, mid = _read(tmp_path / "out" / "risk_map.csv")
    assert start["status"] == "failed" and "starts inside" in start["note"]  # at home, the flange is in it
    assert mid["status"] == "ok" and mid["speed_scales_tried"] == "0.3 0.5"
    assert mid["verdict_speed_scale"] == "0.5"  # the preset's own speed scaling
    runs = [r for r in _read(tmp_path / "out" / "results.csv") if r["wall.pos.along"] == "0.45"]
    _check_entry(mid, [0.3, 0.5], runs, verdict=1)  # the verdict run: the preset's own scaling


def test_a_mount_axis_keeps_the_mounts_apart():
    """With wall.mount as an axis, the same position, region and case is two entries, one per mount,
    each judged on its own runs (a clamped hand unsafe where the free one is safe)."""
    doc = {**TABLE_DOC, "axis": [TABLE_DOC["axis"][0], {"key": "wall.mount", "values": ["transient", "clamped"]},
                                 {"key": "case", "values": ["A"]}, TABLE_DOC["axis"][2]]}
    sweep = sweep_from_dict(doc)
    rows = []
    for mount, peaks in (("transient", (60, 80, 100, 120)), ("clamped", (200, 260, 300, 340))):
        for t, peak in zip((4.0, 2.0, 1.3333333333, 1.0), peaks, strict=True):
            rows.append({**_row(f"{len(rows):05d}", 0.5, "A", t, peak, 10), "wall.mount": mount})
    entries = risk_map.table(sweep, rows)
    assert [(e["mount"], e["highest_safe_speed_scale"]) for e in entries] == [("transient", 2.0), ("clamped", 1.0)]
    head, *lines = list(csv.reader(risk_map.csv_text(entries).splitlines()))
    assert [dict(zip(head, line, strict=True))["mount"] for line in lines] == ["transient", "clamped"]


def test_the_safe_speed_of_the_envelope_and_the_risk_map_is_one_rule():
    """tables.safe_speed, what envelope.py and riskmap.py both read: the highest scale at which every run is valid
    and within its limits, its runs' lowest TCP speed at contact and highest peak, and the lowest TCP speed at
    contact over every run at the lowest scale tried (two runs at one scale: both count, none replaces the
    other); a run without contact (no TCP speed at contact) leaves the safe TCP speed unknown, never 0."""
    def row(tcp, peak, within=True, valid=True):
        return {"status": "ok", "valid": str(valid), "within_limits": str(within),
                "tcp_speed_at_contact_mm_s": "" if tcp is None else str(tcp), "peak_tcp_speed_mm_s": str(peak)}

    pts = [(0.1, row(90.0, 120.0)), (0.1, row(80.0, 130.0)), (0.2, row(160.0, 250.0)), (0.2, row(150.0, 240.0)),
           (0.3, row(230.0, 330.0, within=False))]
    s = tables.safe_speed(pts)
    assert (s.bound.speed, s.bound.kind) == (0.2, "between")
    assert (s.tcp_mm_s, s.peak_tcp_mm_s, s.lowest_tcp_mm_s) == (150.0, 250.0, 80.0)
    assert s.bound.capped_by == "unsafe at speed scale 0.3 (230 mm/s at contact)"
    none = tables.safe_speed([(0.1, row(None, 100.0))])
    assert none.bound.kind == "at least" and none.tcp_mm_s is None and none.lowest_tcp_mm_s is None
    assert tables.mm_s(None) == tables.mm_s(math.nan) == "no contact" and tables.mm_s(149.6) == "150 mm/s"

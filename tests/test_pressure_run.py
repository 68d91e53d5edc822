"""Pressure in the run: the recorded contact geom, [[surface]] in the scenario, the pressure
after the run against hand computations, and the verdicts on force and pressure."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

import vphri_mj
from vphri_mj import cli
from vphri_mj.analysis.contact_pressure import NORMAL_FREE, deepest_arm_geom, line_limit_mm, series
from vphri_mj.core.errors import ConfigError
from vphri_mj.human import episodes
from vphri_mj.human import pressure as P
from vphri_mj.human.covers import covered_surface
from vphri_mj.human.pressure import contact_pressure
from vphri_mj.human.surfaces import Edge, Flat, SurfaceOverride, geom_surface
from vphri_mj.run.simulate import Scenario, simulate
from vphri_mj.scenario.toml import load_scenario_file, preset_path, scenario_from_dict
from vphri_mj.scenario.write import flatten, scenario_to_toml, unflatten

#: paper-A to just past its impact (first contact 1.08 s, peak 1.097 s): a short real run.
SHORT_S = 1.2


def _short(**changes):
    cfg = vphri_mj.preset("paper-A")
    return dataclasses.replace(cfg, duration=SHORT_S, **changes)


@pytest.fixture(scope="module")
def bare():
    return vphri_mj.simulate(_short())


def test_the_record_names_the_geom_of_the_deepest_contact(bare):
    force, geom = bare["wall_force_norm"], bare["wall_geom"]
    assert np.all(geom[force == 0] == -1) and np.all(geom[force > 0] >= 0)
    m = Scenario(_short()).plant.model
    # the geom is on the body the record names (the wall's <part>_body)
    touching = force > 0
    assert np.array_equal(m.geom_bodyid[geom[touching].astype(int)], bare["wall_body"][touching].astype(int))
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(bare["wall_body"][touching][0])) == "wrist_1_link"


def test_curved_contact_the_capsule_cap_is_hertz_sphere_by_hand(bare):
    """paper-A's wall (abdomen, k = 10 N/mm) is met by the wrist 1 capsule's end cap (radius 34 mm:
    models/ur3/ur3.xml). Hertz (Johnson 1985, ch. 4): a = (3 F R / (4 E*))^(1/3), p0 = 3 F / (2 pi a^2),
    area pi a^2; E* = k / (2 a0) with pi a0^2 = 1 cm^2 (human/pressure.py): a0 = 5.642 mm,
    E* = 10000 / 0.011284 = 886.2 kPa. Worked at the peak, F = 65.93 N: a = (3 x 65.93 x 0.034 /
    (4 x 886226))^(1/3) = 12.38 mm, area 4.816 cm^2, p0 = 1.5 x 65.93 / 4.816 = 20.53 N/cm^2. The test
    does this at every contact step from the recorded force; float rounding only (1e-12)."""
    force = bare["wall_force_norm"]
    k = force > 0
    e_star = 10_000.0 / (2.0 * math.sqrt(1e-4 / math.pi))
    a = (3.0 * force[k] * 0.034 / (4.0 * e_star)) ** (1.0 / 3.0)
    np.testing.assert_allclose(bare["wall_contact_area"][k], math.pi * a ** 2 * 1e4, rtol=1e-12)
    np.testing.assert_allclose(bare["wall_peak_pressure"][k], 3.0 * force[k] / (2.0 * math.pi * a ** 2) * 1e-4,
                               rtol=1e-12)
    assert np.all(bare["wall_peak_pressure"][~k] == 0) and np.all(bare["wall_contact_model"][~k] == -1)
    part = bare.summary_record.body_parts[0]
    assert part.contact_model == "hertz sphere" and part.contact_surface == "sphere r 34 mm"
    f = part.peak_contact_force_N
    a_peak = (3.0 * f * 0.034 / (4.0 * e_star)) ** (1.0 / 3.0)
    assert part.peak_pressure_N_per_cm2 == pytest.approx(1.5 * f / (math.pi * a_peak ** 2 * 1e4), rel=1e-12)
    assert 20.4 < part.peak_pressure_N_per_cm2 < 20.7  # the worked value above, 20.53
    assert part.pressure_limit_transient_N_per_cm2 == 280 and part.pressure_limit_quasi_static_N_per_cm2 == 140
    assert part.governing_limit == "force transient"  # a 34 mm cap: a tenth of the pressure limit


def test_flat_contact_by_hand():
    """A 0.5 cm^2 flat face on the wrist 1 link ([[surface]] by body): the standard's rule p = F / A with
    A = min(0.5, A_r), A_r = 140 N / 140 N/cm^2 = 1.0 cm^2 for the abdomen: p = F / 0.5 cm^2 (at the
    peak 65.93 N: 131.9 N/cm^2). The force is the bare run's: a surface does not act on the dynamics."""
    face = SurfaceOverride(None, "wrist_1_link", Flat(0.5))
    r = vphri_mj.simulate(_short(surface=(face,)))
    force = r["wall_force_norm"]
    k = force > 0
    np.testing.assert_allclose(r["wall_peak_pressure"][k], force[k] / 0.5, rtol=1e-12)
    assert np.all(r["wall_contact_area"][k] == 0.5)
    part = r.summary_record.body_parts[0]
    assert part.contact_model == "flat" and part.contact_surface == "flat 0.5 cm^2"
    # transient: pressure ratio (F / 0.5) / 280 = F / 140 beats the force ratio F / 220
    assert part.governing_limit == "pressure transient"


def test_surface_does_not_move_the_dynamics(bare):
    edge = SurfaceOverride(None, "wrist_1_link", Edge(0.5, 22.0))
    r = vphri_mj.simulate(_short(surface=(edge,)))
    np.testing.assert_array_equal(r.recording.array, bare.recording.array)  # every column, NaN where NaN
    assert not np.array_equal(r["wall_peak_pressure"], bare["wall_peak_pressure"])


# --- the four outcomes of governing_limit, on hand-made records --------------------------------

DT = 1e-3


def _record(force_first, force_after, pressure_first, pressure_after, seconds):
    """A contact from t = 0.1 s of `seconds`, constant force and pressure in its first 0.5 s and after."""
    n = int(round(1.5 / DT))
    t = np.arange(n) * DT
    f, p, depth = np.zeros(n), np.zeros(n), np.zeros(n)
    a, b, m = 100, 100 + int(round(seconds / DT)), 100 + 500
    f[a:b], p[a:b] = force_first, pressure_first
    f[m:b], p[m:b] = force_after, pressure_after
    depth[a:b] = 1e-3
    return t, f, depth, p


# The hand: force 280 N transient / 140 N quasi-static; pressure 380 / 190 N/cm^2 (Table A.2's back of
# the non-dominant hand, 190, doubled for transient contact).
@pytest.mark.parametrize("record, limit, within, ratio", [
    ((250.0, 0.0, 100.0, 0.0, 0.2), "force transient", True, 250 / 280),
    ((100.0, 130.0, 50.0, 60.0, 1.0), "force quasi-static", True, 130 / 140),
    ((50.0, 0.0, 500.0, 0.0, 0.2), "pressure transient", False, 500 / 380),
    ((50.0, 50.0, 100.0, 180.0, 1.0), "pressure quasi-static", True, 180 / 190),
])
def test_governing_limit_of_each_outcome(record, limit, within, ratio):
    t, f, depth, p = _record(*record)
    eps = episodes.episodes(t, f, depth, "hand", DT, p, mount="transient")
    assert len(eps) == 1
    e = eps[0]
    assert e["governing_limit"] == limit
    assert e["within"] is within
    assert e["ratio"] == pytest.approx(ratio, rel=1e-12)
    text = episodes.describe("hand", eps, 0)
    if limit.startswith("pressure"):
        assert f"({limit} limit" in text and "N/cm^2 against" in text
    else:
        assert "N/cm^2" not in text
    # without pressure the same record is judged on force alone (as before pressure was judged)
    force_only = episodes.episodes(t, f, depth, "hand", DT, mount="transient")[0]
    assert force_only["governing_limit"].startswith("force") and "peak_pressure_N_per_cm2" not in force_only


def test_a_tie_goes_to_force():
    # 190 N/cm^2 on a flat face at the region's area is the same ratio as 140 N: force governs
    t, f, depth, p = _record(100.0, 140.0, 50.0, 140.0 / (140.0 / 190.0), 1.0)
    (e,) = episodes.episodes(t, f, depth, "hand", DT, p, mount="transient")
    assert e["governing_limit"] == "force quasi-static"


# --- [[surface]] in the scenario file ---------------------------------------------------------

SURFACES = '''
[[surface]]
body = "wrist_3_link"
shape = "edge"
radius_mm = 0.5
length_mm = 22.0

[[surface]]
geom = "my_finger"
shape = "flat"
area_cm2 = 1.5

[[surface]]
body = "forearm_link"
shape = "sphere"
radius_mm = 10.0

[[surface]]
body = "upper_arm_link"
shape = "cylinder"
radius_mm = 48.0
length_mm = 200.0
'''


def _file(tmp_path, extra: str):
    text = preset_path("paper-A").read_text()
    path = tmp_path / "s.toml"
    path.write_text(text + extra)
    return path


def test_surface_round_trip(tmp_path):
    cfg = load_scenario_file(_file(tmp_path, SURFACES))
    assert [type(o.surface).__name__ for o in cfg.surface] == ["Edge", "Flat", "Sphere", "Cylinder"]
    assert cfg.surface[0] == SurfaceOverride(None, "wrist_3_link", Edge(0.5, 22.0))
    assert cfg.surface[1] == SurfaceOverride("my_finger", None, Flat(1.5))
    again = tmp_path / "again.toml"
    again.write_text(scenario_to_toml(cfg))
    assert load_scenario_file(again) == cfg
    assert scenario_from_dict(unflatten(flatten(cfg))).surface == cfg.surface  # what a sweep carries
    assert "surface" not in flatten(vphri_mj.preset("paper-A"))  # no key where there is none


@pytest.mark.parametrize("table, where", [
    ('shape = "edge"\nradius_mm = 0.5\nlength_mm = 22.0', "surface.1.geom"),  # neither geom nor body
    ('geom = "a"\nbody = "b"\nshape = "sphere"\nradius_mm = 1.0', "surface.1.geom"),  # both
    ('body = ""\nshape = "sphere"\nradius_mm = 1.0', "surface.1.body"),  # an empty name
    ('body = 3\nshape = "sphere"\nradius_mm = 1.0', "surface.1.body"),  # not a name
    ('body = "wrist_3_link"\nradius_mm = 1.0', "surface.1.shape"),  # no shape
    ('body = "wrist_3_link"\nshape = "cone"\nradius_mm = 1.0', "surface.1.shape"),  # an unknown shape
    ('body = "wrist_3_link"\nshape = "sphere"\nradius_mm = 1.0\ncolour = "red"', "surface.1.colour"),  # unknown key
    ('body = "wrist_3_link"\nshape = "sphere"', "surface.1.radius_mm"),  # a dimension missing
    ('body = "wrist_3_link"\nshape = "sphere"\nradius_mm = 1.0\narea_cm2 = 2.0', "surface.1.area_cm2"),  # not its
    ('body = "wrist_3_link"\nshape = "edge"\nradius_mm = 0.5\nlength_mm = 0.0', "surface.1.length_mm"),  # <= 0
    ('body = "wrist_3_link"\nshape = "flat"\narea_cm2 = -1.0', "surface.1.area_cm2"),
    ('body = "wrist_3_link"\nshape = "sphere"\nradius_mm = "big"', "surface.1.radius_mm"),  # not a number
    ('body = "wrist_3_link"\nshape = "sphere"\nradius_mm = inf', "surface.1.radius_mm"),  # not finite
])
def test_every_surface_config_error(tmp_path, table, where):
    with pytest.raises(ConfigError, match=rf"s[.]toml: {where.replace('.', '[.]')}\b"):
        load_scenario_file(_file(tmp_path, "\n[[surface]]\n" + table + "\n"))


def test_a_second_table_for_one_body_and_its_number(tmp_path):
    two = '\n[[surface]]\nbody = "forearm_link"\nshape = "sphere"\nradius_mm = 5.0\n'
    with pytest.raises(ConfigError, match=r"s[.]toml: surface[.]5[.]body: 'forearm_link' already has"):
        load_scenario_file(_file(tmp_path, SURFACES + two))


def test_not_an_array_of_tables():
    doc = {"trajectory": {"q0": [0.0] * 6, "qf": [0.0] * 6}, "surface": {"body": "x"}}
    with pytest.raises(ConfigError, match=r"^surface: expected \[\[surface\]\] tables"):
        scenario_from_dict(doc)
    with pytest.raises(ConfigError, match=r"^surface: expected \[\[surface\]\] tables"):
        dataclasses.replace(vphri_mj.preset("paper-A"), surface=({"body": "x"},))


@pytest.mark.parametrize("override, where, closest", [
    (SurfaceOverride(None, "wrist_3", Flat(1.0)), "surface.1.body", "wrist_3_link"),
    (SurfaceOverride("wrist_3_link", None, Flat(1.0)), "surface.1.geom", None),  # the UR3's geoms have no names
])
def test_an_override_must_name_what_the_robot_has(override, where, closest):
    with pytest.raises(ConfigError, match=rf"^{where.replace('.', '[.]')}: unknown robot") as info:
        vphri_mj.simulate(_short(surface=(override,)))
    if closest:
        assert f"Did you mean {closest!r}" in str(info.value)


# --- the edge preset ------------------------------------------------------------------------------

def test_paper_a_edge_is_valid_and_governed_by_pressure():
    """The 0.5 mm x 22 mm edge on the flange: a line contact as wide as the edge (b = R, saturated), so
    p0 = 2 F / (pi R L) = F / 0.01728 cm^2 (at the run's peak 53.0 N: 307 N/cm^2, over 280); the force
    itself (53.0 N) is within the abdomen's 220 N."""
    s = vphri_mj.simulate(vphri_mj.preset("paper-A-edge")).summary()
    assert s["valid"] and s["within_limits"] is False and s["governing_limit"] == "pressure transient"
    part = s["body_parts"][0]
    assert part["peak_contact_force_N"] < 220.0
    f = part["peak_contact_force_N"]
    assert part["peak_pressure_N_per_cm2"] == pytest.approx(2.0 * f / (math.pi * 0.05 * 2.2), rel=1e-12)
    assert part["contact_model"] == "hertz line" and part["contact_surface"] == "edge r 0.5 mm x 22 mm"
    assert "pressure" in s["verdict"] and "280 N/cm^2" in s["verdict"]


def test_vphri_run_prints_the_pressure_and_its_verdict(tmp_path, capsys):
    assert cli.main(["run", "paper-A-edge", "--out", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert "governed by pressure transient" in out
    assert "peak pressure" in out and "(hertz line on edge r 0.5 mm x 22 mm)" in out
    verdict = next(line for line in out.splitlines() if line.strip().startswith("verdict"))
    assert "OVER" in verdict and "pressure" in verdict and "against 280 N/cm^2" in verdict
    header = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[-5:] == ["wall_device_force [N]", "wall_tissue_depth [m]", "wall_contact_area [cm^2]",
                           "wall_peak_pressure [N/cm^2]", "wall_contact_model [index]"]


def test_pressure_speed_beside_the_force_speed():
    """paper-A-edge's clamped abdomen: like with like, the quasi-static limits (110 N, 140 N/cm^2). The
    edge saturates (b = R) at the limit, so F_p = p pi R L / 2 = 1.4e6 Pa x pi x 0.5 mm x 22 mm / 2 =
    24.19 N, and v_P = v_F F_p / F_qs (the same mu and k): 0.22 x v_F, the edge governs. On paper-A's
    34 mm cap, Hertz's p0 = 140 N/cm^2 would need 20.9 kN (F = pi^3 R^2 p^3 / (6 E*^2)), where a = 84 mm
    > R: the contact is as wide as the cap (a = R) first, so F_p = p pi R^2 / 1.5 = 3389 N: v_P >> v_F."""
    edge = vphri_mj.simulate(vphri_mj.preset("paper-A-edge")).summary()["body_parts"][0]
    f_p = 1.4e6 * math.pi * 0.5e-3 * 0.022 / 2.0
    assert edge["pfl_pressure_speed_m_s"] == pytest.approx(edge["pfl_speed_m_s"] * f_p / 110.0, rel=1e-12)
    assert edge["pfl_speed_governed_by"] == "pressure"
    assert edge["pfl_safe_speed_m_s"] == edge["pfl_pressure_speed_m_s"]
    e_star = 10_000.0 / (2.0 * math.sqrt(1e-4 / math.pi))
    hertz = math.pi ** 3 * 0.034 ** 2 * 1.4e6 ** 3 / (6.0 * e_star ** 2)
    assert (3.0 * hertz * 0.034 / (4.0 * e_star)) ** (1.0 / 3.0) > 0.034  # saturated
    f_cap = 1.4e6 * math.pi * 0.034 ** 2 / 1.5
    cap = vphri_mj.simulate(_short()).summary()["body_parts"][0]
    assert cap["pfl_pressure_speed_m_s"] == pytest.approx(cap["pfl_speed_m_s"] * f_cap / 110.0, rel=1e-12)
    assert cap["pfl_speed_governed_by"] == "force" and cap["pfl_safe_speed_m_s"] == cap["pfl_speed_m_s"]


def test_native_contact_finds_its_geom_after_the_run():
    """MuJoCo's native contact records no geom (-1): analysis.contact_pressure finds the deepest arm geom itself
    (mj_geomDistance), here the same wrist 1 cap as Eq. 13's: Hertz sphere, R = 34 mm, at every step."""
    cfg = _short()
    r = vphri_mj.simulate(dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, contact_model="native")))
    force = r["wall_force_norm"]
    k = force > 0
    assert k.any() and np.all(r["wall_geom"] == -1)
    e_star = 10_000.0 / (2.0 * math.sqrt(1e-4 / math.pi))
    a = (3.0 * force[k] * 0.034 / (4.0 * e_star)) ** (1.0 / 3.0)
    np.testing.assert_allclose(r["wall_peak_pressure"][k], 1.5 * force[k] / (math.pi * a ** 2) * 1e-4, rtol=1e-12)
    assert np.all(r["wall_contact_model"][k] == 1)  # "hertz sphere"


def test_line_limit_is_the_smaller_extent_across_the_normal():
    from_half = np.array([0.2, 0.05, 0.3])  # paper-A's wall: 400 x 100 x 600 mm
    assert line_limit_mm(from_half, np.array([0.0, -1.0, 0.0])) == pytest.approx(400.0)  # its face: 400 x 600
    assert line_limit_mm(from_half, np.array([0.9, 0.1, 0.0])) == pytest.approx(100.0)  # its end: 100 x 600
    assert line_limit_mm(from_half, np.array([0.0, 0.2, -0.98])) == pytest.approx(100.0)  # its top: 400 x 100


def _step_by_step(model, qpos_idx, wall, rec, name):
    """The series the plain way: per contact step, pose the arm, the geom's surface from the normal
    (surfaces.geom_surface), the cover, the line limit and the contact model, one step at a time."""
    part = next(p for p in wall.parts if p.name == name)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    part_rot = data.geom_xmat[part.geom].reshape(3, 3).copy()
    override = {int(g): s for g, s in zip(wall.arm_geoms, wall.surfaces, strict=True)}
    cover = {int(g): 1000.0 * float(wall.cover[i, 0]) for i, g in enumerate(wall.arm_geoms) if wall.cover[i, 0] > 0}
    force, out = rec[f"{name}_force_norm"], {}
    for k in np.flatnonzero(force > 0):
        g, normal = int(rec[f"{name}_geom"][k]), rec[f"{name}_normal"][k]
        posed = g < 0 or override.get(g) is None and int(model.geom_type[g]) not in NORMAL_FREE
        if posed:
            data.qpos[qpos_idx] = rec["q"][k]
            mujoco.mj_kinematics(model, data)
        if g < 0:
            g = deepest_arm_geom(model, data, wall.arm_geoms, part.geom)
            if g < 0:
                continue
        surface = override.get(g)
        if surface is None:
            local = data.geom_xmat[g].reshape(3, 3).T @ normal if posed else None
            surface = geom_surface(model.geom_type[g], model.geom_size[g],
                                   local if local is not None and np.any(local) else None)
        if g in cover:
            surface = covered_surface(surface, cover[g])
        c = contact_pressure(surface, float(force[k]), part.cfg.body_region,
                             max_length_mm=line_limit_mm(np.asarray(part.cfg.size), part_rot.T @ normal))
        out[int(k)] = (c.area_cm2, c.peak_pressure_N_per_cm2, c.model, surface)
    return out


@pytest.mark.parametrize("name", ["paper-A-edge", "paper-B-padded", "ur3-pick-place-B", "paper-A-hand-chest"])
def test_the_series_is_the_contact_model_at_every_step(name):
    """analysis.contact_pressure.series takes the contact steps together (features per geom, the model per surface
    and line length); step by step with the scalar functions, which the hand computations above pin, it is
    the same to the bit: an edge override, a soft cover, a posed capsule arm, two parts."""
    cfg = vphri_mj.preset(name)
    sc = Scenario(cfg)
    rec = simulate(cfg).recording
    got = series(sc.plant.model, sc.plant.qpos_idx, sc.wall, rec)
    touched = 0
    for part in sc.wall.parts:
        want, have = _step_by_step(sc.plant.model, sc.plant.qpos_idx, sc.wall, rec, part.name), got[part.name]
        touched += len(want)
        assert sorted(want) == np.flatnonzero(have.model >= 0).tolist()
        for k, (area, peak, model, surface) in want.items():
            assert (have.area_cm2[k], have.peak_pressure_N_per_cm2[k]) == (area, peak)
            assert P.MODELS[have.model[k]] == model and have.shapes[k] == surface
    assert touched > 100  # the arm presses a part for hundreds of steps

"""Scenarios that cannot be right are refused before they run: a wall that
overlaps the robot or that the arm starts inside, an explicitly integrated mode the timestep cannot
carry (wall damping included), an unknown camera; a run beyond the robot's rated speed is flagged."""

import dataclasses

import numpy as np
import pytest

import vphri_mj
from vphri_mj import cli
from vphri_mj.core.errors import ConfigError
from vphri_mj.run import stability
from vphri_mj.run.simulate import Scenario


def test_wall_overlapping_the_base_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    assert cli.main(["run", "paper-B", "--out", str(out), "--set", "wall.pos=[0.0, 0.0, 0.3]"]) == 2
    err = capsys.readouterr().err
    assert "paper-B: wall.pos:" in err and "overlaps the robot's fixed base" in err and "mm deep" in err
    assert "--force" in err and "ZeroDivision" not in err and "Traceback" not in err
    assert not out.exists()


def test_an_arm_inside_the_wall_at_t0_is_refused_with_geom_and_depth():
    cfg = vphri_mj.preset("paper-B")
    cfg = dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, pos=(0.15, -0.2, 0.3)))
    with pytest.raises(ConfigError, match=r"the arm starts inside it: geom .* of \w+ is \d+\.\d mm deep at t = 0"):
        vphri_mj.simulate(cfg)


def test_the_t0_depth_is_the_narrow_phase_depth():
    """Shift the preset's wall towards the nearest arm geom by its gap + 5 mm: that geom is then 5 mm
    deep, and no other deeper (each distance falls by at most the shift), so the check reports 5 mm."""
    import mujoco

    from vphri_mj.run.placement import overlaps

    cfg = vphri_mj.preset("paper-B")
    sc = Scenario(cfg)
    m, d = sc.plant.model, sc.plant.data
    assert overlaps(m, d, sc.wall.geom) == []  # the preset starts out of contact
    best = None
    for g in sc.wall.arm_geoms:
        fromto = np.zeros(6)
        dist = mujoco.mj_geomDistance(m, d, int(g), sc.wall.geom, 10.0, fromto)
        if best is None or dist < best[0]:
            best = (dist, fromto)
    gap, fromto = best
    u = (fromto[:3] - fromto[3:]) / np.linalg.norm(fromto[:3] - fromto[3:])  # wall -> arm
    shifted = tuple(np.array(cfg.wall.pos) + (gap + 0.005) * u)
    sc2 = Scenario(dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, pos=shifted)))
    found = overlaps(sc2.plant.model, sc2.plant.data, sc2.wall.geom)
    assert found and found[0]["depth_m"] == pytest.approx(0.005, abs=1e-6)


def test_a_wall_out_of_reach_prints_no_contact_and_no_none(tmp_path, capsys):
    assert cli.main(["run", "paper-B", "--out", str(tmp_path / "o"), "--set", "wall.pos=[2.0, 2.0, 0.3]",
                     "--set", "duration=0.05"]) == 0
    out = capsys.readouterr().out
    assert "no contact: the arm never touched the wall" in out and "None" not in out


def test_a_part_no_motion_can_reach_is_said_to_be_out_of_reach(tmp_path, capsys):
    """A position typed in mm is refused before anything runs (exit 2, the key, the value and the unit: metres);
    a part in metres but farther from the first joint than twice the arm's reach bound (1.74 m on the UR3: 7.6 m
    here) runs with a warning that no motion of the arm can touch it; one merely beside the path (2.8 m) gets
    none."""
    assert cli.main(["run", "paper-B", "--out", str(tmp_path / "o"), "--set", "wall.pos=[266.5, -366, 300]",
                     "--set", "duration=0.05"]) == 2
    err = capsys.readouterr().err
    assert "wall.pos: [266.5, -366.0, 300.0] has 266.5 m, more than 10 m: the key is in metres (m)" in err
    assert "[0.2665, -0.366, 0.3] m" in err
    assert cli.main(["run", "paper-B", "--out", str(tmp_path / "q"), "--set", "wall.pos=[5.0, -6.0, 0.3]",
                     "--set", "duration=0.05"]) == 0
    err = capsys.readouterr().err
    assert ("wall.pos: the part is 7.6 m from the arm's first joint, more than 2 x a bound on how far any arm point "
            "can be from a joint axis (1.74 m)") in err
    assert cli.main(["run", "paper-B", "--out", str(tmp_path / "p"), "--set", "wall.pos=[2.0, 2.0, 0.3]",
                     "--set", "duration=0.05"]) == 0
    assert "no motion of the arm can touch it" not in capsys.readouterr().err


@pytest.mark.parametrize(("case", "damping"), [("B", 1e5), ("A", 5e4)])
def test_wall_damping_is_in_the_stability_check(tmp_path, capsys, case, damping):
    assert cli.main(["run", f"paper-{case}", "--out", str(tmp_path / "o"), "--set", f"wall.damping={damping}"]) == 2
    err = capsys.readouterr().err
    assert f"paper-{case}: timestep: 0.001 s is too large for the wall" in err and "--force" in err


def test_the_presets_pass_the_check_with_margin():
    for name in ("paper-A", "paper-B", "paper-B-physical"):
        worst = max(stability.modes(Scenario(vphri_mj.preset(name))), key=lambda m: m["omega_dt"])
        assert worst["omega_dt"] < 0.5, (name, worst)


@pytest.mark.parametrize(("omega", "rate"), [(100.0, 0.0), (0.0, 500.0), (80.0, 300.0), (300.0, 50.0)])
def test_the_stability_bound_is_that_of_symplectic_euler(omega, rate):
    """The check's largest stable dt against the scheme itself (v += dt (-w^2 x - c v); x += dt v),
    iterated 3000 steps 2 % below and 2 % above the bound: bounded below, growing above."""

    def amplitude(dt):
        x, v = 1.0, 1.0 / dt
        for _ in range(3000):
            v += dt * (-omega * omega * x - rate * v)
            x += dt * v
        return abs(x) + abs(v) * dt

    dt_max = stability.largest_stable_dt(omega, rate)
    assert amplitude(0.98 * dt_max) < 100.0  # bounded: at most the transient of nearly parallel eigenvectors
    assert not amplitude(1.02 * dt_max) < 1e6  # grows without bound (inf or nan once it overflows)
    if rate == 0.0:
        assert dt_max == pytest.approx(2.0 / omega)  # the undamped limit omega dt = 2


def test_a_run_beyond_the_rated_joint_speed_is_flagged(tmp_path, capsys):
    """paper-B with D = 1e5 N s/m, forced past the check: the wall's damper kicks the arm to 15x the
    UR3's rated speed (3.14 rad/s base, 6.28 wrists) without exploding: flagged, whatever the cause."""
    out = tmp_path / "o"
    assert cli.main(["run", "paper-B", "--out", str(out), "--force", "--set", "wall.damping=1e5",
                     "--set", "duration=1.2"]) == 0
    assert "no verdict: invalid run (joint speed: " in capsys.readouterr().err
    import json

    s = json.loads((out / "summary.json").read_text())
    assert s["joint_speed_exceeded"] and s["peak_speed_over_rated"] > 1.0
    assert s["peak_speed_over_rated"] == pytest.approx(
        max(p / r for p, r in zip(s["peak_joint_speed_rad_s"], s["rated_joint_speed_rad_s"], strict=True)))
    normal = vphri_mj.simulate(dataclasses.replace(vphri_mj.preset("paper-B"), duration=1.2)).summary()
    assert normal["joint_speed_exceeded"] == [] and normal["peak_speed_over_rated"] < 1.0


def test_unknown_camera_is_refused_before_simulating(tmp_path, capsys, monkeypatch):
    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated although the camera is unknown")

    monkeypatch.setattr("vphri_mj.studies.reproduce.simulate", no_simulation)
    assert cli.main(["run", "paper-B", "--video", "--camera", "nosuch", "--out", str(tmp_path / "o")]) == 2
    assert "unknown camera 'nosuch'" in capsys.readouterr().err
    assert cli.main(["reproduce", "--camera", "nosuch", "--out", str(tmp_path / "r")]) == 2
    help_text = cli.build_parser()._subparsers._group_actions[0].choices["run"].format_help()
    assert "overview, contact, side, top" in help_text

"""Sweeps: local processes and a real Dask LocalCluster give identical tables; resume after an
interruption; a failing run is recorded and the sweep goes on; ISO/TS 15066 verdicts by hand."""

import csv
import json
import math

import pytest
from dask_cluster import local_cluster

import vphri_mj
from vphri_mj.core.errors import ConfigError
from vphri_mj.core.outputs import MANIFEST
from vphri_mj.human import iso
from vphri_mj.studies.sweep.session import run_sweep
from vphri_mj.studies.sweep.spec import load_sweep, sweep_from_dict

SMALL = {
    "name": "small",
    "base": "paper-B",
    "axis": [
        {"key": "case", "values": ["A", "B"]},
        {"keys": ["trajectory.t_final", "duration"], "values": [[1.0, 0.8], [2.0, 1.3]]},
        {"key": "wall.body_region", "values": ["hand", "abdomen"]},
    ],
}


def table(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


@pytest.mark.slow
def test_local_and_dask_give_identical_tables(tmp_path):
    pytest.importorskip("distributed")
    sweep = sweep_from_dict(SMALL)
    local = run_sweep(sweep, tmp_path / "local", workers=2, log=lambda *_: None)
    assert local["complete"] and local["failed_total"] == 0
    with local_cluster() as cluster:
        dask = run_sweep(sweep, tmp_path / "dask", scheduler=cluster.scheduler_address, log=lambda *_: None)
    assert dask["complete"]
    rows = table(tmp_path / "local" / "results.csv")
    assert len(rows) == 1 + 8
    assert rows == table(tmp_path / "dask" / "results.csv")


@pytest.mark.slow
def test_resume_after_interruption_gives_the_same_table(tmp_path):
    sweep = sweep_from_dict(SMALL)
    whole = run_sweep(sweep, tmp_path / "whole", workers=1)
    part = run_sweep(sweep, tmp_path / "part", workers=1, max_runs=3)
    assert not part["complete"] and part["done_total"] == 3
    # An interruption mid-write leaves a cut row: it is dropped and redone.
    with open(tmp_path / "part" / "results.csv", "a") as f:
        f.write("00005,B,2.0,1.3,ab")
    rest = run_sweep(sweep, tmp_path / "part", workers=2)
    assert rest["complete"] and rest["done_now"] == 5
    assert table(tmp_path / "part" / "results.csv") == table(tmp_path / "whole" / "results.csv")
    again = run_sweep(sweep, tmp_path / "part", workers=2)
    assert again["done_now"] == 0  # nothing left to do
    assert whole["complete"]


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    # Every value is valid, but a 1e6 Nm/rad virtual spring is unstable at dt = 1 ms (omega dt = 32 on
    # the wrist): the stability check refuses that run when it runs, and the sweep records it and goes on.
    doc = {"name": "failing", "base": "paper-B-free",
           "axis": [{"key": "joint.law", "values": ["constant"]},
                    {"key": "joint.k", "values": [[100.0] * 6, [1e6] * 6]},
                    {"key": "duration", "values": [0.2]}]}
    summary = run_sweep(sweep_from_dict(doc), tmp_path / "out", workers=1)
    rows = list(csv.DictReader(open(tmp_path / "out" / "results.csv")))
    assert summary["complete"] and summary["failed_total"] == 1
    assert [r["status"] for r in rows] == ["ok", "failed"]
    assert "timestep: 0.001 s is too large" in rows[1]["error"] and rows[1]["peak_contact_force_N"] == ""


def test_sweep_files_are_checked():
    with pytest.raises(ConfigError, match="unknown scenario key 'wall.stifness'.*wall.stiffness"):
        sweep_from_dict({"base": "paper-B", "axis": [{"key": "wall.stifness", "values": [1.0]}]})
    with pytest.raises(ConfigError, match="unknown key 'axes'; did you mean 'axis'"):
        sweep_from_dict({"base": "paper-B", "axes": []})
    with pytest.raises(ConfigError, match="each value must list 2 items"):
        sweep_from_dict({"base": "paper-B", "axis": [{"keys": ["duration", "timestep"], "values": [[1.0]]}]})
    assert load_sweep("speed-envelope").axes[0].keys == ("case",)


def test_iso_verdicts_at_and_around_the_limits():
    hand = iso.region("hand")
    assert hand.quasi_static_N == 140 and hand.transient_N == 280 and hand.stiffness_N_per_m == 75000
    at = iso.verdict(280.0, 140.0, "hand", mount="transient")
    assert at["peak_within_transient_limit"] and at["final_within_quasi_static_limit"]
    over = iso.verdict(280.0 + 1e-9, 140.0 + 1e-9, "hand", mount="transient")
    assert not over["peak_within_transient_limit"] and not over["final_within_quasi_static_limit"]
    face = iso.verdict(100.0, 10.0, "face", mount="clamped")  # clamped: no 2x, the limit stays 65 N
    assert face["iso_transient_limit_N"] == 65 and not face["peak_within_transient_limit"]
    # PFL speed by hand for the hand: mu = 1 / (1/0.6 + 1/4.315), v = 280 / sqrt(mu 75000).
    mu = 1.0 / (1.0 / 0.6 + 1.0 / (8.63 / 2))
    assert iso.pfl_speed("hand", 8.63) == pytest.approx(280.0 / math.sqrt(mu * 75000.0))
    with pytest.raises(Exception, match="Did you mean 'hand'"):
        iso.region("hands")


# --- every axis value is checked before the first run ---------------------------------------------

def test_an_invalid_axis_value_is_refused_before_anything_runs(tmp_path, capsys):
    from vphri_mj import cli

    path = tmp_path / "elbow.toml"
    path.write_text('name = "elbow"\nbase = "paper-B"\n[[axis]]\nkey = "case"\nvalues = ["A", "B"]\n'
                    '[[axis]]\nkey = "wall.body_region"\nvalues = ["hand", "elbow"]\n'
                    '[[axis]]\nkey = "duration"\nvalues = [0.5, 1.0]\n')
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "axis 2 (wall.body_region)" in err and "'elbow'" in err
    assert "must be one of" in err and "'hand'" in err and "4 of 8 runs" in err
    assert not (tmp_path / "out").exists()  # nothing was written


def test_random_samples_and_both_range_ends_are_checked(tmp_path):
    low = {"name": "r", "base": "paper-B", "sampling": "random", "samples": 3,
           "axis": [{"key": "wall.damping", "low": -10.0, "high": 10.0}]}
    with pytest.raises(ConfigError, match=r"axis 1 \(wall.damping\): low end wall.damping = -10.0 .*must be >= 0"):
        run_sweep(sweep_from_dict(low), tmp_path / "low")
    drawn = {"name": "r", "base": "paper-B", "sampling": "random", "samples": 5, "seed": 1,
             "axis": [{"key": "wall.body_region", "values": ["hand", "elbow"]}]}
    with pytest.raises(ConfigError, match=r"axis 1 \(wall.body_region\): value .*'elbow' is not allowed"):
        run_sweep(sweep_from_dict(drawn), tmp_path / "drawn")
    assert list(tmp_path.iterdir()) == []


def test_a_combination_refused_only_together_names_the_run(tmp_path):
    # kmin = 300 is fine with kmax = 500 and refused with kmax = 100 (Kmin <= Kmax): no single axis is wrong.
    doc = {"name": "k", "base": "paper-B",
           "axis": [{"key": "joint.kmin", "values": [[10.0] * 6, [300.0] * 6]},
                    {"key": "joint.kmax", "values": [[100.0] * 6, [500.0] * 6]}]}
    with pytest.raises(ConfigError, match=r"run 00002 \(axis 1 joint.kmin = \[300.0.*axis 2 joint.kmax = \[100.0.*"
                                          r"combination.*\(1 of 4 runs are refused\).*kmin = 300.0 > kmax = 100.0"):
        run_sweep(sweep_from_dict(doc), tmp_path / "out")
    assert not (tmp_path / "out").exists()


# --- every result says what produced it ------------------------------------------------------------

@pytest.mark.slow
def test_sweep_toml_reruns_into_the_same_table(tmp_path, capsys):
    from vphri_mj import cli

    path = tmp_path / "s.toml"
    path.write_text('name = "s"\nbase = "paper-A-free"\nsampling = "random"\nsamples = 3\nseed = 7\n'
                    '[[axis]]\nkey = "case"\nvalues = ["A", "B"]\n'
                    '[[axis]]\nkey = "wall.damping"\nlow = 0.0\nhigh = 50.0\n'
                    '[[axis]]\nkey = "duration"\nvalues = [0.1]\n')
    first, second = tmp_path / "first", tmp_path / "second"
    assert cli.main(["sweep", str(path), "--out", str(first), "--workers", "1"]) == 0
    assert (first / "base.toml").is_file() and 'base = "base.toml"' in (first / "sweep.toml").read_text()
    # The base scenario is written out in full: it loads back equal to the preset it came from.
    assert vphri_mj.load_scenario(first / "base.toml") == vphri_mj.preset("paper-A-free")
    assert cli.main(["sweep", str(first / "sweep.toml"), "--out", str(second), "--workers", "1"]) == 0
    assert (second / "results.csv").read_bytes() == (first / "results.csv").read_bytes()
    assert (second / "sweep.toml").read_text().split("\n", 3)[3] == (first / "sweep.toml").read_text().split("\n", 3)[3]
    capsys.readouterr()


def test_run_json_records_every_session(tmp_path):
    sweep = sweep_from_dict({**SMALL, "axis": SMALL["axis"][:2]})
    run_sweep(sweep, tmp_path / "out", workers=1, max_runs=1, command=["vphri", "first"])
    run_sweep(sweep, tmp_path / "out", workers=1, command=["vphri", "second"])
    doc = json.loads((tmp_path / "out" / "run.json").read_text())
    assert doc["sweep"] == "small"
    assert [s["command"] for s in doc["sessions"]] == [["vphri", "first"], ["vphri", "second"]]
    assert [s["status"] for s in doc["sessions"]] == ["partial", "complete"]
    assert [s["runs_done"] for s in doc["sessions"]] == [1, 3]
    for s in doc["sessions"]:
        assert s["vphri_mj_version"] and s["mujoco_version"].startswith("4.") and s["wall_time_s"] > 0
    listed = json.loads((tmp_path / "out" / MANIFEST).read_text())
    assert listed["kind"] == "sweep" and {"results.csv", "sweep.toml", "base.toml", "run.json"} <= set(listed["files"])
    assert set(listed["files"]) == {p.name for p in (tmp_path / "out").iterdir() if p.name != MANIFEST}


# --- a sweep writes only in its own directory --------------------------------------------------------

def test_an_existing_directory_that_is_not_this_sweeps_is_refused(tmp_path, capsys):
    from vphri_mj import cli

    path = tmp_path / "s.toml"
    path.write_text('name = "s"\nbase = "paper-A-free"\n[[axis]]\nkey = "duration"\nvalues = [0.1]\n')
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("my work")
    assert cli.main(["sweep", str(path), "--out", str(mine)]) == 2
    err = capsys.readouterr().err
    assert "not a directory vphri made for a sweep" in err and "thesis.tex" in err
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"] and (mine / "thesis.tex").read_text() == "my work"
    assert cli.main(["run", "paper-A-free", "--out", str(tmp_path / "run")]) == 0
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "run")]) == 2
    assert "of kind 'run', not a sweep directory" in capsys.readouterr().err
    (tmp_path / "link").symlink_to(mine)
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "link")]) == 2
    assert "symbolic link" in capsys.readouterr().err
    # Another sweep's directory: refused, naming what differs.
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "s1")]) == 0
    other = tmp_path / "other.toml"
    other.write_text('name = "s"\nbase = "paper-B-free"\n[[axis]]\nkey = "duration"\nvalues = [0.1]\n')
    assert cli.main(["sweep", str(other), "--out", str(tmp_path / "s1")]) == 2
    assert "holds another sweep's results (base scenario key" in capsys.readouterr().err


def test_cwd_its_parents_and_home_are_refused(tmp_path, monkeypatch, capsys):
    from vphri_mj import cli

    path = tmp_path / "s.toml"
    path.write_text('name = "s"\nbase = "paper-A-free"\n[[axis]]\nkey = "duration"\nvalues = [0.1]\n')
    work, home = tmp_path / "work", tmp_path / "home"
    work.mkdir()
    home.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("HOME", str(home))
    for out, why in ((".", "it is the current directory"), ("..", "it contains the current directory"),
                     (str(home), "it is the home directory")):
        assert cli.main(["sweep", str(path), "--out", out]) == 2
        assert why in capsys.readouterr().err
    assert list(work.iterdir()) == [] and list(home.iterdir()) == []


def test_unsafe_sweep_names_are_refused():
    for name in ("../up", "a/b", "", "."):
        with pytest.raises(ConfigError, match=r"name: .* is not a valid name"):
            sweep_from_dict({"name": name, "base": "paper-B", "axis": [{"key": "case", "values": ["A"]}]})


def test_a_users_file_in_a_sweep_directory_is_never_replaced(tmp_path):
    sweep = sweep_from_dict({**SMALL, "axis": SMALL["axis"][:2]})
    out = tmp_path / "out"
    run_sweep(sweep, out, workers=1, max_runs=2)
    (out / "notes.txt").write_text("mine")
    # A file of the user's with the name of a report file the sweep writes when it completes.
    name = "force_vs_trajectory_t_final_duration.png"
    (out / name).write_text("my plot")
    said = []
    summary = run_sweep(sweep, out, workers=1, log=said.append)
    assert summary["complete"]
    assert (out / "notes.txt").read_text() == "mine" and (out / name).read_text() == "my plot"
    assert any(name in line and "not replacing" in line for line in said)
    listed = json.loads((out / MANIFEST).read_text())["files"]
    assert "notes.txt" not in listed and name not in listed and "envelope.png" in listed


# --- the robot as an axis: an axis over the base scenario --------------------------------------------

def _free_robot_file(tmp_path, capsys, robot: str):
    """The wall-less starting scenario `vphri preset ROBOT` prints, as a scenario file."""
    from vphri_mj import cli

    capsys.readouterr()
    assert cli.main(["preset", robot]) == 0
    path = tmp_path / f"{robot}-free.toml"
    path.write_text(capsys.readouterr().out)
    return path


def _robots_sweep(ur5e_file, **extra):
    return {"name": "robots", **extra, "axis": [
        {"key": "base", "values": ["paper-B", str(ur5e_file)]},
        {"key": "case", "values": ["A", "B"]},
        {"keys": ["trajectory.t_final", "duration"], "values": [[1.0, 0.1]]}]}


@pytest.mark.slow
def test_a_base_axis_runs_each_robot_from_its_own_base_and_reruns_the_same(tmp_path, capsys):
    from vphri_mj import cli

    ur5e = _free_robot_file(tmp_path, capsys, "ur5e")
    sweep = sweep_from_dict(_robots_sweep(ur5e))
    first = tmp_path / "first"
    assert run_sweep(sweep, first, workers=1, log=lambda *_: None)["complete"]
    rows = list(csv.DictReader(open(first / "results.csv")))
    head = table(first / "results.csv")[0]
    assert head[:7] == ["run_id", "base", "case", "trajectory.t_final", "duration", "robot", "robot_moving_mass_kg"]
    assert [(r["base"], r["case"], r["robot"]) for r in rows] == [
        ("paper-B", "A", "ur3"), ("paper-B", "B", "ur3"), ("ur5e-free", "A", "ur5e"), ("ur5e-free", "B", "ur5e")]
    assert all(r["status"] == "ok" for r in rows)
    # Each run is its own base with the other axes on top: the UR3 keeps paper-B's wall (abdomen), the
    # UR5e its file's (hand); both run 0.1 s at T_f = 1 s.
    assert [r["body_region"] for r in rows] == ["abdomen", "abdomen", "hand", "hand"]
    # Moving masses against the sources by hand (to the model's 1 g rounding): UR3 datasheet 8.63 kg
    # (the constant the report used before); UR5e, UR's DH article: 3.761 + 8.058 + 2.846 + 1.37 + 1.3
    # + 0.365 = 17.7 kg.
    masses = [float(r["robot_moving_mass_kg"]) for r in rows]
    assert masses == pytest.approx([8.63, 8.63, 17.7, 17.7], abs=1e-3)
    # Written out in full, one file per base; rerunning sweep.toml gives the same table byte for byte.
    assert sorted(p.name for p in (first / "bases").iterdir()) == ["paper-B.toml", "ur5e-free.toml"]
    assert not (first / "base.toml").exists()
    assert vphri_mj.load_scenario(first / "bases" / "ur5e-free.toml") == vphri_mj.load_scenario(ur5e)
    second = tmp_path / "second"
    assert cli.main(["sweep", str(first / "sweep.toml"), "--out", str(second), "--workers", "1"]) == 0
    assert (second / "results.csv").read_bytes() == (first / "results.csv").read_bytes()
    capsys.readouterr()


@pytest.mark.slow
def test_a_base_axis_sweep_resumes_into_the_same_table(tmp_path, capsys):
    ur5e = _free_robot_file(tmp_path, capsys, "ur5e")
    sweep = sweep_from_dict(_robots_sweep(ur5e))
    whole = run_sweep(sweep, tmp_path / "whole", workers=1, log=lambda *_: None)
    part = run_sweep(sweep, tmp_path / "part", workers=1, max_runs=3, log=lambda *_: None)
    assert whole["complete"] and not part["complete"]
    rest = run_sweep(sweep, tmp_path / "part", workers=1, log=lambda *_: None)
    assert rest["complete"] and rest["done_now"] == 1
    assert table(tmp_path / "part" / "results.csv") == table(tmp_path / "whole" / "results.csv")
    # Another base file in the same directory is another sweep: refused, naming the key that differs.
    other = tmp_path / "ur5e-free.toml"
    other.write_text(other.read_text().replace("kmin = [0.001,", "kmin = [0.002,"))
    with pytest.raises(ConfigError, match="ur5e-free:joint.kmin"):
        run_sweep(sweep_from_dict(_robots_sweep(other)), tmp_path / "whole", workers=1)


def test_a_base_axis_is_checked_before_anything_runs(tmp_path, capsys):
    from vphri_mj.studies.sweep.expand import validate

    ur5e = _free_robot_file(tmp_path, capsys, "ur5e")
    panda = _free_robot_file(tmp_path, capsys, "panda")
    with pytest.raises(ConfigError, match="base: give the base scenario once"):
        sweep_from_dict(_robots_sweep(ur5e, base="paper-B"))
    # Bases are loaded when the runs are built (validate, before the first run), not when the file is read.
    typo = sweep_from_dict({"axis": [{"key": "base", "values": ["paper-B", "paper-Q"]}]})
    with pytest.raises(ConfigError, match=r"axis 1 \(base\): value 'paper-Q' is not allowed.*paper-B.*Nothing was run"):
        validate(typo)
    with pytest.raises(ConfigError, match="unknown scenario key 'wall.stifness'.*wall.stiffness"):
        sweep_from_dict({"axis": [{"key": "base", "values": ["paper-B"]}, {"key": "wall.stifness", "values": [1]}]})
    clash = tmp_path / "paper-B.toml"
    clash.write_text(ur5e.read_text())
    with pytest.raises(ConfigError, match=r"axis 1 \(base\): values 'paper-B' and .* same label 'paper-B'"):
        sweep_from_dict({"axis": [{"key": "base", "values": ["paper-B", str(clash)]}]})
    with pytest.raises(ConfigError, match=r"axis 1 \(base\): an axis over the base scenario takes key"):
        sweep_from_dict({"axis": [{"keys": ["base", "case"], "values": [["paper-B", "A"]]}]})
    # A value every base refuses is blamed on its axis.
    with pytest.raises(ConfigError, match=r"axis 2 \(case\): value case = 'C' is not allowed \(2 of 2 runs have it; "
                                          r"refused by every base, e.g. 'paper-B'\).*case.*Nothing was run"):
        validate(sweep_from_dict({"axis": [{"key": "base", "values": ["paper-B", str(ur5e)]},
                                           {"key": "case", "values": ["C"]}]}))
    # A value only one base refuses (six joint targets for the seven-joint Panda) names the run and its base.
    qf = [0.3, -1.5707963, 1.5707963, -1.5707963, -1.5707963, 0.0]
    with pytest.raises(ConfigError, match=r"run 00001 \(axis 1 base = 'panda-free'; axis 2 trajectory.qf = .*"
                                          r"combination of axis values is not allowed \(1 of 2 runs.*trajectory.qf"):
        validate(sweep_from_dict({"axis": [{"key": "base", "values": [str(ur5e), str(panda)]},
                                           {"key": "trajectory.qf", "values": [qf]}]}))


ROBOT_BASES = ("paper-B", "ur3e-B", "ur5e-B", "ur10e-B", "panda-B")
MISSING = [b for b in ROBOT_BASES if b not in vphri_mj.preset_names()]


def test_the_robots_envelope_preset_reads_without_its_bases():
    sweep = load_sweep("robots-envelope")  # `vphri presets` lists it even before its bases exist
    assert [label for label, _ in sweep.bases] == list(ROBOT_BASES)
    assert [ax.keys for ax in sweep.axes] == [("base",), ("case",), ("wall.body_region",),
                                             ("trajectory.t_final", "duration")]


@pytest.mark.skipif(bool(MISSING), reason=f"robots-envelope's base presets {MISSING} are not in this checkout "
                                          "(they come with the per-robot collision presets)")
def test_the_robots_envelope_preset_builds_every_run():
    from vphri_mj.studies.sweep.expand import validate

    plan = validate(load_sweep("robots-envelope"))
    assert len(plan) == 5 * 3 * 3 * 7
    assert {cfg.robot.model for _, _, cfg in plan} == {"ur3", "ur3e", "ur5e", "ur10e", "panda"}


def test_the_flange_metrics_follow_the_scenarios_flange_site(tmp_path, capsys):
    # settling.py reads the flange at cfg.robot.flange_site: a robot file without one (a copy of the UR5e
    # whose flange site is renamed, given as a user's MJCF) has no flange metrics (None); the UR5e's own
    # scene as a file (its attachment_site is the flange by default, or named), and the built-in robot,
    # have them, and agree (the same model, the same run: the same numbers).
    import shutil
    from pathlib import Path

    from vphri_mj.robots.assets import model_path
    from vphri_mj.studies.sweep.expand import scenario_for

    ur5e = _free_robot_file(tmp_path, capsys, "ur5e")
    arm = str(Path(model_path("ur5e")).resolve())  # the UR5e's scene.xml, given as a file
    copy = tmp_path / "copy"
    shutil.copytree(Path(arm).parent, copy)
    (copy / "ur5e.xml").write_text((copy / "ur5e.xml").read_text().replace('"attachment_site"', '"tool_site"'))
    siteless = str(copy / "scene.xml")
    short = {"duration": 0.3, "trajectory.t_final": 0.3, "robot.joints": None}
    built_in = vphri_mj.simulate(scenario_for(str(ur5e), {"duration": 0.3, "trajectory.t_final": 0.3})).summary()
    no_site = scenario_for(str(ur5e), {**short, "robot.model": siteless, "model": siteless,
                                       "robot.flange_site": None})
    assert no_site.robot.flange_site is None
    default = scenario_for(str(ur5e), {**short, "robot.model": arm, "model": arm, "robot.flange_site": None})
    assert default.robot.flange_site == "attachment_site"
    bare = vphri_mj.simulate(no_site).summary()
    named = vphri_mj.simulate(scenario_for(str(ur5e), {**short, "robot.model": arm, "model": arm,
                                                       "robot.flange_site": "attachment_site"})).summary()
    assert bare["residual_flange_error_mm"] is None and bare["settling_time_s"] is None
    assert bare["residual_tracking_error_rad"] is not None
    assert isinstance(built_in["residual_flange_error_mm"], float)
    assert named["residual_flange_error_mm"] == built_in["residual_flange_error_mm"]

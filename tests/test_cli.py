"""The `vphri` command line end to end, in temporary directories."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

import vphri_mj
from vphri_mj import cli
from vphri_mj.report.video import frame_times

FPS, SPEED, W, H = 10.0, 0.25, 320, 180


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "out"
    code = cli.main(["reproduce", "--out", str(out), "--fps", str(FPS), "--width", str(W), "--height", str(H)])
    assert code == 0
    return out


@pytest.mark.slow
def test_reproduce_writes_every_file(reproduced):
    for case in ("A", "B"):
        assert (reproduced / case / "timeseries.csv").stat().st_size > 0
        summary = json.loads((reproduced / case / "summary.json").read_text())
        assert summary["case"] == case
        # Each case says what produced it: its resolved scenario and run.json.
        assert vphri_mj.load_scenario(reproduced / case / "scenario.toml") == vphri_mj.preset(f"paper-{case}")
        assert json.loads((reproduced / case / "run.json").read_text())["scenario"] == f"paper-{case}"
    assert {"vphri_mj_version", "command", "wall_time_s"} <= set(json.loads((reproduced / "run.json").read_text()))
    combined = json.loads((reproduced / "summary.json").read_text())
    assert set(combined) >= {"A", "B", "ratios"}
    assert combined["ratios"]["B_over_A_peak_contact_force_N"] == pytest.approx(
        combined["B"]["peak_contact_force_N"] / combined["A"]["peak_contact_force_N"])
    table = (reproduced / "summary.md").read_text()
    assert "| peak contact force | 76.00 N |" in table
    assert {"paper-B-physical", "paper-A-momentum", "paper-A-torque-reflex", "paper-B-fig3-gravity-aware"} <= set(
        combined["extensions"])
    assert "| paper-B-physical | B-physical |" in table
    # every run's verdict, from valid runs only: the paper's pair in words, each variant in its row
    assert f"A: {combined['A']['verdict']}; B: {combined['B']['verdict']}." in table
    rows = [line for line in table.splitlines() if line.startswith("| paper-")]
    assert rows and all(line.endswith(("| within |", "| OVER |")) or "| no verdict (invalid: " in line
                        for line in rows)
    for name in ("fig6_trajectory", "fig7_joints", "fig8_stiffness", "fig9_11_contact_force",
                 "fig10_final_configurations", "deflection_and_g", "extensions_contact_force"):
        png = (reproduced / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not [p for p in reproduced.parent.iterdir() if p.name.startswith(".")]  # no staging left


@pytest.mark.slow
def test_compare_video_decodes_and_shows_both_cases(reproduced):
    import imageio_ffmpeg

    # mediapy.read_video passes -vsync, which the ffmpeg 8 of imageio-ffmpeg no longer accepts.
    reader = imageio_ffmpeg.read_frames(str(reproduced / "compare.mp4"))
    meta = next(reader)
    width, height = meta["size"]
    video = np.stack([np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader])
    duration = 2.0 - 0.001  # the last recorded step
    assert len(video) == len(frame_times(duration, FPS, SPEED))
    assert video.shape[2] == 2 * W and video.shape[1] > H  # two cases side by side, a strip chart below
    frames = video.astype(float)
    assert np.abs(frames[-1] - frames[0]).mean() > 1.0  # things move
    top = frames[:, :H]
    left, right = top[:, :, :W], top[:, :, W:]
    assert np.abs(left[-1] - right[-1]).mean() > 1.0  # A and B end differently


def test_run_preset_and_print_presets(tmp_path, capsys):
    assert cli.main(["presets"]) == 0
    listing = capsys.readouterr().out
    assert "paper-A " in listing and "paper-B-free" in listing
    assert cli.main(["preset", "paper-B"]) == 0
    text = capsys.readouterr().out
    path = tmp_path / "edited.toml"
    path.write_text(text.replace("duration = 2.0", "duration = 0.2"))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert "no contact: the arm never touched the wall" in out  # 0.2 s: long before the contact at 1.08 s
    rows = np.loadtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", skiprows=1)
    assert rows.shape[0] == 200


GOOD = """
[trajectory]
q0 = [1.2, -1.2, 1.4, -1.97, -1.5708, 0.0]
qf = [2.2, -1.2, 1.4, -1.57, -1.5708, 0.0]
"""


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (GOOD + "\n[joint]\nkmaxx = [1, 1, 1, 1, 1, 1]\n", "unknown key 'joint.kmaxx'; did you mean 'kmax'"),
        (GOOD + "\nduration = 2.0\n", "unknown key 'trajectory.duration'; 'duration' is a top-level key"),
        ("duration = 'long'\n" + GOOD, "duration: expected a number, got 'long'"),
        (GOOD + "\n[joint]\nkmin = [9, 9, 9, 9, 9, 9]\nkmax = [1, 1, 1, 1, 1, 1]\n", "Kmin must be <= Kmax"),
        (GOOD + "\n[joint]\nrotor_inertia = [0.1, 0, 0.1, 0.1, 0.1, 0.1]\n", "joint.rotor_inertia: values must be > 0"),
        ("duration = -1.0\n" + GOOD, "duration: must be > 0.0, got -1.0"),
        (GOOD.replace("[2.2,", "[9.2,"), "trajectory.qf: joint 1 value 9.2 rad is outside"),
        (GOOD.replace("-1.5708, 0.0]\nqf", "0.0]\nqf"),
         "trajectory.q0: the ur3 has 6 joints; expected 6 numbers, got 5"),
        (GOOD + "\n[joint]\nd_low = 0.7\n", "thresholds must be ordered d_low < d_high"),
        (GOOD + "\n[trajectory2]\n", "unknown key 'trajectory2'; did you mean 'trajectory'"),
        ("this is = not toml [", "not valid TOML"),
    ],
)
def test_bad_scenario_files_exit_2_and_name_the_key(tmp_path, capsys, text, expected):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code = cli.main(["run", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert str(path) in err and expected in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == [path]  # nothing written


def test_missing_file_and_unknown_preset(tmp_path, capsys):
    assert cli.main(["run", str(tmp_path / "nope.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert cli.main(["run", "paper-C"]) == 2
    assert "unknown preset 'paper-C'" in capsys.readouterr().err


@pytest.mark.slow
def test_failure_mid_run_leaves_no_partial_output(tmp_path, monkeypatch, capsys):
    import vphri_mj.report.figures

    def broken(results, path):
        path.write_bytes(b"half")
        raise RuntimeError("disk full")

    monkeypatch.setitem(vphri_mj.report.figures.ALL, "fig8_stiffness.png", broken)
    monkeypatch.setattr("vphri_mj.studies.reproduce.FIGURES", vphri_mj.report.figures.ALL)
    with pytest.raises(RuntimeError, match="disk full"):
        cli.main(["reproduce", "--out", str(tmp_path / "out"), "--no-video"])
    assert list(tmp_path.iterdir()) == []


def test_view_without_display_is_a_clear_error(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["view", "paper-B"]) == 2
    assert "needs a display" in capsys.readouterr().err


# a fresh Python process (the package imported anew, about 1-3 s of CPU): the slow tier, like other subprocess runs
@pytest.mark.slow
def test_module_entry_point():
    proc = subprocess.run([sys.executable, "-m", "vphri_mj", "presets"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0 and "paper-A" in proc.stdout


def test_sweep_command(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text('name = "s"\nbase = "paper-A-free"\n[[axis]]\nkey = "duration"\nvalues = [0.1, 0.2]\n')
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "2/2 done in all, 0 failed; complete" in out
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "paper-A"\n[[axis]]\nkey = "wall.stifness"\nvalues = [1.0]\n')
    assert cli.main(["sweep", str(bad), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "Did you mean 'wall.stiffness'" in err


def test_preset_prints_a_built_in_sweep_that_loads_as_the_same_sweep(tmp_path, capsys):
    from vphri_mj.studies.sweep.spec import load_sweep, sweep_names

    assert "speed-envelope" in sweep_names()
    for name in sweep_names():
        assert cli.main(["preset", name]) == 0
        text = capsys.readouterr().out
        assert f'name = "{name}"' in text and "[[axis]]" in text
        mine = tmp_path / f"{name}.toml"
        mine.write_text(text)
        assert dataclasses.replace(load_sweep(mine), source="") == dataclasses.replace(load_sweep(name), source="")
    assert cli.main(["preset", "speed-envelop"]) == 2
    err = capsys.readouterr().err
    assert "Did you mean 'speed-envelope'?" in err and "Sweeps: " in err


def test_a_warning_of_every_run_is_printed_once_with_its_count(tmp_path, capsys):
    """A 4 ms timestep resolves the UR3's wrist PD modes coarsely (stability number 2 dt / dt_max
    above 0.5: stability.check warns in every run); three runs give one line per message."""
    path = tmp_path / "s.toml"
    path.write_text('name = "s"\nbase = "paper-A-free"\n[[axis]]\nkey = "timestep"\nvalues = [0.004]\n'
                    '[[axis]]\nkey = "duration"\nvalues = [0.02, 0.04, 0.06]\n')
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    captured = capsys.readouterr()
    assert "3/3 done in all" in captured.out
    lines = [line for line in captured.err.splitlines() if "warning" in line]
    wrist_3 = [line for line in lines if "PD on wrist_3_joint" in line]
    assert len(wrist_3) == 1 and wrist_3[0].startswith("vphri: warning (3 runs): PD on wrist_3_joint"), lines
    assert lines and all(line.startswith("vphri: warning (3 runs): ") for line in lines), lines


# a fresh Python process (the package imported anew, about 1-3 s of CPU): the slow tier, like other subprocess runs
@pytest.mark.slow
def test_a_closed_pipe_is_not_an_error():
    """`vphri robots | head -0`: the reader is gone before anything is written (its end of the pipe
    closed at once): no BrokenPipeError traceback, exit 0."""
    proc = subprocess.Popen([sys.executable, "-m", "vphri_mj", "robots"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 0 and "Traceback" not in err, err


def test_run_prints_what_a_part_untouched_by_the_arm_is_not_judged_on_and_the_closed_forms_speed(tmp_path, capsys):
    """paper-A-hand-chest: the hand is pushed into the clamped chest; only the arm's contacts are judged, so the
    chest's line says a load passed on by another part is not; the closed form names the normal speed it used."""
    assert cli.main(["run", "paper-A-hand-chest", "--out", str(tmp_path / "hc")]) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "hc" / "summary.json").read_text())
    hand = next(p for p in summary["body_parts"] if p["name"] == "wall")
    assert f"at the first touch's normal speed {1000 * hand['approach_speed_m_s']:.4g} mm/s" in out
    assert ("body part 'chest' (chest, clamped): no contact with the arm (a load another body part passes on to it "
            "is not judged)") in out


# --- exit codes: every one the README lists --------------------------------------------------------------------


@pytest.mark.parametrize("preset, sets, strict, code, says", [
    # within the limits (here: no body part), with and without --strict: 0
    ("paper-B-free", ["duration=0.05"], True, 0, None),
    # OVER the limits: 0 without --strict, 1 with it (the outputs written all the same)
    ("paper-A-edge", ["duration=1.3"], False, 0, None),
    ("paper-A-edge", ["duration=1.3"], True, 1, "vphri: --strict: the run is OVER the limits: exit 1"),
    # invalid (a joint faster than 1 % of its rated speed): no verdict, 1 with --strict
    ("paper-B-free", ["duration=0.3", "validity.speed_over_rated=0.01"], True, 1,
     "vphri: --strict: the run is invalid (no verdict): exit 1"),
])
def test_strict_exits_1_on_a_run_over_the_limits_or_invalid(tmp_path, capsys, preset, sets, strict, code, says):
    out = tmp_path / "out"
    argv = ["run", preset, "--out", str(out)] + [a for s in sets for a in ("--set", s)] + (["--strict"] * strict)
    assert cli.main(argv) == code
    err = capsys.readouterr().err
    assert (says in err) if says else "--strict" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["within_limits"] is (None if "validity.speed_over_rated=0.01" in sets else
                                        preset != "paper-A-edge")


def test_exit_codes_2_3_and_130(tmp_path, monkeypatch, capsys):
    """2: bad input; 3: a simulation that failed (its recording kept); 130: interrupted, nothing left behind."""
    from vphri_mj.core.errors import SimulationError

    assert cli.main(["run", "paper-B", "--set", "wall.euler=[90, 0, 0]", "--out", str(tmp_path / "bad")]) == 2
    assert "wall.euler[0]: 90 rad" in capsys.readouterr().err and not (tmp_path / "bad").exists()

    def failing(cfg, *args, **kwargs):
        exc = SimulationError("diverged")
        exc.step, exc.result = 1, vphri_mj.simulate(dataclasses.replace(cfg, duration=0.002))
        raise exc

    monkeypatch.setattr("vphri_mj.studies.reproduce.run_with_progress", failing)
    assert cli.main(["run", "paper-B-free", "--out", str(tmp_path / "failed"), "--strict"]) == 3
    assert "simulation failed: diverged" in capsys.readouterr().err
    assert (tmp_path / "failed" / "failure.json").exists()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("vphri_mj.studies.reproduce.run_with_progress", interrupted)
    assert cli.main(["run", "paper-B-free", "--out", str(tmp_path / "stopped")]) == 130
    assert "no partial output" in capsys.readouterr().err and not (tmp_path / "stopped").exists()

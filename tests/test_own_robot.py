"""Bring your own robot without traps: a copy of a shipped model runs as it is,
and a file that cannot give a trustworthy run is refused naming the field, the value and what is
allowed. The rated speeds and acceleration limits live in the model files; the model's files are
recorded by their SHA-256 beside every run."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import vphri_mj
from vphri_mj import resolve
from vphri_mj.core.errors import ConfigError
from vphri_mj.robots import assets
from vphri_mj.robots.assets import model_record
from vphri_mj.robots.builtin import BUILTIN
from vphri_mj.scenario.toml import load_scenario, scenario_from_dict
from vphri_mj.scenario.write import scenario_to_toml

ROOT = Path(__file__).resolve().parent.parent

# --- the limits live in the MJCF -------------------------------------------------------------

#: The published ratings, written here from the sources' own units (degrees where they give degrees):
#: UR3 (CB3) datasheet; Universal_Robots_ROS2_Description config/<robot>/joint_limits.yaml for the
#: e-Series; Franka's "Robot and interface specifications" for the Panda. Accelerations: 5 rad/s^2 on
#: every UR joint (Universal_Robots_ROS2_Driver ur_moveit_config joint_limits.yaml); Franka's table.
RATED_DEG_S = {"ur3": (180, 180, 180, 360, 360, 360), "ur3e": (180, 180, 180, 360, 360, 360),
               "ur5e": (180,) * 6, "ur10e": (120, 120, 180, 180, 180, 180)}
PANDA_RAD_S = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
ACCEL_RAD_S2 = {"ur3": (5.0,) * 6, "ur3e": (5.0,) * 6, "ur5e": (5.0,) * 6, "ur10e": (5.0,) * 6,
                "panda": (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)}


@pytest.mark.parametrize("name", ["ur3", "ur3e", "ur5e", "ur10e", "panda"])
def test_every_builtin_reads_its_datasheet_limits_from_its_model_file(name):
    speed = PANDA_RAD_S if name == "panda" else tuple(math.radians(d) for d in RATED_DEG_S[name])
    for spec in (name, f"{name}/{name}"):  # the scene and the arm alone carry the same tables
        r = vphri_mj.robot(spec)
        # The files hold the doubles nearest the ratings (17 significant digits): equal to 1 ulp.
        assert r.speed_limit == pytest.approx(speed, rel=1e-15, abs=0)
        assert r.accel_limit == ACCEL_RAD_S2[name]
    # The numbers are the file's, not code's: the arm's own file has both tables, with their source
    # in a comment beside them and in the folder's README.md and CHANGELOG.md.
    text = (assets.models_dir() / name / f"{name}.xml").read_text()
    assert '<numeric name="max_joint_speed"' in text and '<numeric name="max_joint_acceleration"' in text
    readme = (assets.models_dir() / name / "README.md").read_text()
    assert "max_joint_acceleration" in readme and "max_joint_speed" in readme
    assert "max_joint_acceleration" in (assets.models_dir() / name / "CHANGELOG.md").read_text()
    assert "speed_limit" not in BUILTIN[name] and "accel_limit" not in BUILTIN[name]


# --- a copy of models/ur5e with a 1 kg payload runs as it is ---------------------------------

PAYLOAD = """<site name="attachment_site" size="0.005" rgba="0.9 0.1 0.1 1" group="4"/>
                  <!-- a 1 kg payload 5 cm beyond the flange: a solid cylinder r 0.04 m, h 0.1 m -->
                  <body name="payload" pos="0 0 0.05">
                    <inertial mass="{mass}" pos="0 0 0" diaginertia="0.001233 0.001233 0.0008"/>
                    <geom class="visual" type="cylinder" size="0.04 0.05"/>
                  </body>"""


def _ur5e_copy(folder: Path, mass: str = "1") -> Path:
    """models/ur5e/ copied into `folder` (both files; scene.xml includes ur5e.xml) with a payload body
    under the flange site."""
    shutil.copytree(assets.models_dir() / "ur5e", folder)
    arm = folder / "ur5e.xml"
    text = arm.read_text()
    site = '<site name="attachment_site" size="0.005" rgba="0.9 0.1 0.1 1" group="4"/>'
    assert text.count(site) == 1
    arm.write_text(text.replace(site, PAYLOAD.format(mass=mass)))
    return folder / "scene.xml"


def _scenario(tmp_path: Path, model: str, duration: float = 0.3) -> Path:
    """The ur5e-A preset on another model file, shortened (its wall is met at about 1.4 s: this
    is free motion, the PD and the feed-forward carrying the payload)."""
    text = scenario_to_toml(vphri_mj.preset("ur5e-A")).replace('model = "ur5e"', f'model = "{model}"')
    text = re.sub(r"^duration = [\d.]+", f"duration = {duration}", text, count=1, flags=re.M)
    path = tmp_path / "own.toml"
    path.write_text(text)
    return path


def test_a_copy_of_the_ur5e_with_a_payload_is_described_by_its_file(tmp_path):
    r = vphri_mj.robot(str(_ur5e_copy(tmp_path / "arm")))
    shipped = vphri_mj.robot("ur5e")
    assert not r.builtin and r.flange_site == "attachment_site"  # the file's flange, no robot.flange_site
    assert r.speed_limit == shipped.speed_limit and r.accel_limit == shipped.accel_limit
    assert r.torque_limit == shipped.torque_limit and r.armature == shipped.armature
    # UR's link masses 3.761 + 8.058 + 2.846 + 1.37 + 1.3 + 0.365 = 17.700 kg, and the payload's 1 kg.
    assert r.moving_mass_kg == pytest.approx(17.700 + 1.0, abs=1e-9)


#: What a new user writes for their own file: the model, a motion, no wall (free motion); every
#: per-joint parameter derived from the file (docs/paper-notes.md, "Other robots: derived parameters").
MINIMAL = """duration = 0.5
[robot]
model = "arm/scene.xml"
[trajectory]
q0 = [1.2, -1.2, 1.4, -1.97, -1.5708, 0.0]
qf = [2.2, -1.2, 1.4, -1.57, -1.5708, 0.0]
[wall]
enabled = false
"""


# a whole run through `python -m vphri_mj run` in a fresh process (about 3 s of CPU): the slow tier, like other
# subprocess runs
@pytest.mark.slow
def test_a_copy_of_the_ur5e_with_a_payload_runs_end_to_end_through_the_cli(tmp_path):
    _ur5e_copy(tmp_path / "arm")
    scenario = tmp_path / "own.toml"
    scenario.write_text(MINIMAL)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-m", "vphri_mj", "run", str(scenario), "--out", str(out)], env=env,
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    # The file's rated speeds reached the run's check: UR's 180 deg/s on every joint.
    assert summary["rated_joint_speed_rad_s"] == pytest.approx([math.pi] * 6, rel=1e-15)
    # run.json and scenario.toml record the files' SHA-256, computed here from the files themselves.
    expected = {name: hashlib.sha256((tmp_path / "arm" / name).read_bytes()).hexdigest()
                for name in ("scene.xml", "ur5e.xml")}
    record = json.loads((out / "run.json").read_text())["robot_model"]
    assert record["model_files"] == expected and record["model_sha256"] == expected["scene.xml"]
    assert Path(record["model_file"]) == (tmp_path / "arm" / "scene.xml").resolve()
    header = (out / "scenario.toml").read_text()
    for name, digest in expected.items():
        assert f"#   sha256 {digest}  {name}" in header
    # The record reads back as the same scenario (the hashes are comments).
    assert tomllib.loads(header)["robot"]["model"] == str((tmp_path / "arm" / "scene.xml").resolve())


# --- the model's files by their SHA-256 ------------------------------------------------------

def test_one_byte_of_an_included_file_changes_its_recorded_hash(tmp_path):
    scene = _ur5e_copy(tmp_path / "arm")
    first, again = model_record(str(scene)), model_record(str(scene))
    assert first == again  # the same files, the same record
    arm = tmp_path / "arm" / "ur5e.xml"
    data = bytearray(arm.read_bytes())
    i = data.index(b"ur5e")  # one byte of the comment at the top of the file: Ur5e
    data[i] = ord("U")
    arm.write_bytes(bytes(data))
    changed = model_record(str(scene))
    assert changed["model_files"]["scene.xml"] == first["model_files"]["scene.xml"] == first["model_sha256"]
    assert changed["model_files"]["ur5e.xml"] != first["model_files"]["ur5e.xml"]
    assert changed["model_files"]["ur5e.xml"] == hashlib.sha256(bytes(data)).hexdigest()


def test_meshes_and_nested_includes_are_recorded(tmp_path):
    """MuJoCo resolves an <include> against the top file's folder, then the including file's; a mesh
    under the compiler's meshdir. Each file the model reads is listed once, with its hash."""
    (tmp_path / "parts" / "meshes").mkdir(parents=True)
    # A tetrahedron in Wavefront OBJ: the smallest mesh MuJoCo reads.
    (tmp_path / "parts" / "meshes" / "tet.obj").write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    (tmp_path / "parts" / "tool.xml").write_text(
        '<mujoco><asset><mesh name="tet" file="tet.obj"/></asset></mujoco>')
    (tmp_path / "parts" / "arm.xml").write_text('<mujoco><include file="tool.xml"/></mujoco>')
    (tmp_path / "scene.xml").write_text(
        '<mujoco><compiler meshdir="parts/meshes"/><include file="parts/arm.xml"/>'
        '<worldbody><geom type="mesh" mesh="tet"/></worldbody></mujoco>')
    import mujoco

    assert mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml")).nmesh == 1  # MuJoCo finds them all
    record = model_record(str(tmp_path / "scene.xml"))
    names = ["scene.xml", "parts/arm.xml", "parts/tool.xml", "parts/meshes/tet.obj"]
    assert list(record["model_files"]) == names
    for name in names:
        assert record["model_files"][name] == hashlib.sha256((tmp_path / name).read_bytes()).hexdigest()


# --- what a file cannot be: refusals naming the field, the value and what is allowed ---------

def test_a_payload_with_a_negative_or_zero_mass_is_refused(tmp_path):
    """MuJoCo loads <inertial mass="-1"> on a body welded to a moving link as 0 kg (checked on 4.0.1):
    the payload would vanish from the impact. Refused, naming the body and the value."""
    import mujoco

    for i, mass in enumerate(("-1", "0")):
        scene = _ur5e_copy(tmp_path / f"arm{i}", mass=mass)
        model = mujoco.MjModel.from_xml_path(str(scene))
        assert model.body("payload").mass[0] == 0.0  # what MuJoCo alone would simulate
        with pytest.raises(ConfigError, match=rf"robot.model: body 'payload' of the robot of scene.xml moves with "
                                              rf"the arm and its <inertial> gives mass = {mass} kg; a moving body's "
                                              r"mass must be > 0 kg"):
            vphri_mj.robot(str(scene))


def test_a_negative_inertia_and_a_massless_colliding_payload_are_refused(tmp_path):
    scene = _ur5e_copy(tmp_path / "neg")
    arm = tmp_path / "neg" / "ur5e.xml"
    arm.write_text(arm.read_text().replace('diaginertia="0.001233 0.001233 0.0008"',
                                           'diaginertia="-0.001 0.001233 0.0008"'))
    with pytest.raises(ConfigError, match=r"body 'payload' .* gives diaginertia = -0.001 0.001233 0.0008 kg m\^2; "
                                          r"an inertia must be positive semi-definite"):
        vphri_mj.robot(str(scene))
    # A payload drawn with the model's collision class (density 0) and no <inertial>: 0 kg that hits.
    scene = _ur5e_copy(tmp_path / "massless")
    arm = tmp_path / "massless" / "ur5e.xml"
    text = re.sub(r'<inertial mass="1"[^>]*/>\n\s*<geom class="visual"', '<geom class="collision"', arm.read_text())
    arm.write_text(text)
    with pytest.raises(ConfigError, match="body 'payload' of the robot of scene.xml moves with the arm and takes "
                                          "contacts, but its mass is 0 kg"):
        vphri_mj.robot(str(scene))


def test_a_file_without_armature_says_what_to_set(tmp_path):
    _ur5e_copy(tmp_path / "arm")
    arm = tmp_path / "arm" / "ur5e.xml"
    arm.write_text(arm.read_text().replace('<joint armature="0.1"/>', '<joint armature="0"/>'))
    scenario = _scenario(tmp_path, "arm/scene.xml")
    text = scenario.read_text()
    text = re.sub(r"^armature = .*\n", "", text, count=1, flags=re.M)  # the preset's robot.armature
    scenario.write_text(text)
    with pytest.raises(ConfigError) as err:
        resolve(load_scenario(scenario))
    message = str(err.value)
    assert ("robot.armature: unset, and the robot of scene.xml gives joints wrist_1_joint, wrist_2_joint, "
            "wrist_3_joint armature = 0 kg m^2") in message
    assert "armature = J_rotor x N^2 [kg m^2]" in message and "[robot] armature" in message
    # Given in the scenario, the file's zeros are not used: it loads.
    scenario.write_text(text.replace("[robot]\n", "[robot]\narmature = [0.4, 0.4, 0.4, 0.1, 0.1, 0.1]\n"))
    assert resolve(load_scenario(scenario)).config.robot.armature == (0.4, 0.4, 0.4, 0.1, 0.1, 0.1)


def test_a_zero_armature_given_for_case_b_is_refused_not_floored(tmp_path):
    """Case B's virtual rotor takes robot.armature; a 0 there became a 1e-6 kg m^2 rotor (the floor in
    ScenarioConfig.rotor_inertia) and then a stability refusal that spoke of the gains."""
    doc = {"case": "B", "robot": {"model": "ur5e", "armature": [0.4, 0.4, 0.4, 0.1, 0.1, 0.0]},
           "trajectory": {"q0": [1.2, -1.2, 1.4, -1.97, -1.5708, 0.0], "qf": [1.2, -1.2, 1.4, -1.97, -1.5708, 0.0]},
           "wall": {"enabled": False}}
    with pytest.raises(ConfigError, match=r"robot.armature: \[0.4, 0.4, 0.4, 0.1, 0.1, 0.0\] \[kg m\^2\] is 0 on "
                                          r"wrist_3_joint, and case B's virtual rotor takes its inertia from it; give "
                                          r"a value > 0 \(J_rotor x N\^2\), or joint.rotor_inertia"):
        resolve(scenario_from_dict(doc))
    doc["joint"] = {"rotor_inertia": [0.4, 0.4, 0.4, 0.1, 0.1, 0.1]}  # the rotor given apart: the link keeps 0
    assert resolve(scenario_from_dict(doc)).config.rotor_inertia() == (0.4, 0.4, 0.4, 0.1, 0.1, 0.1)
    doc = {**doc, "case": "A"}
    del doc["joint"]  # case A: no virtual rotor; a zero armature is the user's stated drive
    assert resolve(scenario_from_dict(doc)).config.robot.armature[-1] == 0.0


def test_limit_tables_of_the_wrong_length_or_sign_are_refused(tmp_path):
    scene = _ur5e_copy(tmp_path / "arm")
    arm = tmp_path / "arm" / "ur5e.xml"
    text = arm.read_text()
    arm.write_text(text.replace('<numeric name="max_joint_acceleration" data="5 5 5 5 5 5"/>',
                                '<numeric name="max_joint_acceleration" data="5 5 5 5 5"/>'))
    with pytest.raises(ConfigError, match=r'robot.model: <numeric name="max_joint_acceleration"> of the robot of '
                                          r"scene.xml has 5 values; expected 6 \[rad/s\^2\], one per joint of "
                                          r"robot.joints \(shoulder_pan_joint, "):
        vphri_mj.robot(str(scene))
    arm.write_text(text.replace('<numeric name="max_joint_acceleration" data="5 5 5 5 5 5"/>',
                                '<numeric name="max_joint_acceleration" data="5 5 5 5 5 -5"/>'))
    with pytest.raises(ConfigError, match=r"is \[5.0, 5.0, 5.0, 5.0, 5.0, -5.0\]; every value must be a finite "
                                          r"number > 0 \[rad/s\^2\]"):
        vphri_mj.robot(str(scene))


def test_a_task_on_a_file_without_an_acceleration_table_says_what_to_add(tmp_path):
    scene = _ur5e_copy(tmp_path / "arm")
    arm = tmp_path / "arm" / "ur5e.xml"
    arm.write_text(arm.read_text().replace('<numeric name="max_joint_acceleration" data="5 5 5 5 5 5"/>', ""))
    assert vphri_mj.robot(str(scene)).accel_limit is None
    text = scenario_to_toml(vphri_mj.preset("ur5e-pick-place-A")).replace('model = "ur5e"', 'model = "arm/scene.xml"')
    (tmp_path / "task.toml").write_text(text)
    with pytest.raises(ConfigError, match=r'task: the robot of scene.xml has no max_joint_acceleration table; .* '
                                          r'<numeric name="max_joint_acceleration" data="..."/>, 6 values > 0 each'):
        resolve(load_scenario(tmp_path / "task.toml"))


def test_a_file_with_no_flange_site_still_gets_the_message_that_names_the_field(tmp_path):
    scene = _ur5e_copy(tmp_path / "arm")
    arm = tmp_path / "arm" / "ur5e.xml"
    arm.write_text(arm.read_text().replace('name="attachment_site"', 'name="tool0"'))
    r = vphri_mj.robot(str(scene))
    assert r.flange_site is None  # no attachment_site: no flange unless robot.flange_site names one
    assert vphri_mj.robot(str(scene), flange_site="tool0").flange_site == "tool0"
    with pytest.raises(ConfigError, match=r"robot.flange_site: the robot of scene.xml has no site 'tool1'; did "
                                          r"you mean 'tool0'\?"):
        vphri_mj.robot(str(scene), flange_site="tool1")


# --- a scene needs no wall body and no cameras ----------------------------------------------------------------------


def _bare_ur5e(folder: Path) -> Path:
    """models/ur5e/ copied with no body 'wall', no contact sensor and no camera: an arm on a floor, as a user's own
    scene is."""
    shutil.copytree(assets.models_dir() / "ur5e", folder)
    scene = folder / "scene.xml"
    text = scene.read_text()
    bare = re.sub(r"\s*<camera [^>]*/>", "", re.sub(r'\s*<contact name="wall_contact".*?/>', "",
                                                     re.sub(r'\s*<body name="wall".*?</body>', "", text, flags=re.S),
                                                     flags=re.S))
    assert bare != text and "<camera" not in bare and 'name="wall"' not in bare
    scene.write_text(bare)
    return scene


def test_a_scene_without_a_wall_body_gets_the_wall_added_and_runs_as_the_shipped_scene(tmp_path):
    """A user's scene without a body named 'wall' failed with "unknown body 'wall'" (no file, no key, no remedy): the
    tool adds the [wall] it is given, a mocap box as the bundled scenes have, so the run is the shipped one's, bit for
    bit, through the first contact (2.16 s)."""
    _bare_ur5e(tmp_path / "arm")
    own = load_scenario(_scenario(tmp_path, "arm/scene.xml", duration=2.25))
    shipped = dataclasses.replace(vphri_mj.preset("ur5e-A"), duration=2.25)
    a, b = vphri_mj.simulate(shipped), vphri_mj.simulate(own)
    assert a.summary()["first_contact_time_s"] == pytest.approx(2.16, abs=0.01)
    assert np.array_equal(a.recording.array, b.recording.array, equal_nan=True)


def test_a_transient_wall_and_body_parts_on_a_scene_without_a_wall_body(tmp_path):
    from vphri_mj.run.scene import scenario_model

    _bare_ur5e(tmp_path / "arm")
    cfg = load_scenario(_scenario(tmp_path, "arm/scene.xml"), {"wall.mount": "transient"})
    model, data, _ = scenario_model(cfg)
    wall = model.body("wall")
    assert model.body_jntnum[wall.id] == 3 and model.geom("wall").size.tolist() == list(resolve(cfg).config.wall.size)
    assert vphri_mj.simulate(dataclasses.replace(cfg, duration=0.05)).summary()["valid"]


def test_a_wall_body_without_its_geom_names_the_file_and_what_to_write(tmp_path):
    scene = _bare_ur5e(tmp_path / "arm")
    scene.write_text(scene.read_text().replace("</worldbody>", '<body name="wall" mocap="true"/></worldbody>'))
    cfg = load_scenario(_scenario(tmp_path, "arm/scene.xml"), {"wall.mount": "transient"})
    with pytest.raises(ConfigError, match=r"model: .*scene.xml has a body 'wall' but no geom named 'wall' in it, which "
                                          r"the \[wall\] section places; delete the body \(vphri then adds the wall "
                                          r'itself\) or give it <geom name="wall" type="box"'):
        vphri_mj.simulate(cfg)


def test_preset_robot_prints_a_starting_scenario_for_a_users_file_that_runs(tmp_path, capsys, monkeypatch):
    """`vphri preset --robot my.xml`: the starting scenario for a user's model (derived values written out, the
    model's path resolved), which loads and runs as printed; with a [wall] enabled on a scene that has none."""
    from vphri_mj import cli

    _bare_ur5e(tmp_path / "arm")
    monkeypatch.chdir(tmp_path)
    assert cli.main(["preset", "--robot", "arm/scene.xml"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("# A starting scenario for the robot of arm/scene.xml: case B")
    path = tmp_path / "elsewhere" / "mine.toml"  # saved anywhere: the model's path is written resolved
    path.parent.mkdir()
    path.write_text(text)
    cfg = load_scenario(path, {"duration": 0.05, "wall.enabled": True})
    assert cfg.robot.model == str((tmp_path / "arm" / "scene.xml").resolve()) and cfg.robot.armature is not None
    assert vphri_mj.simulate(cfg).summary()["valid"]
    assert cli.main(["preset", "paper-B", "--robot", "ur5e"]) == 2
    assert "exclude each other" in capsys.readouterr().err
    assert cli.main(["preset", "--robot", "ur5e"]) == 0 and "starting scenario for the ur5e" in capsys.readouterr().out


def test_frame_and_video_of_a_scene_without_cameras_use_the_free_camera(tmp_path, capsys):
    """`vphri frame` and `vphri run --video` on a scene without cameras failed ("unknown camera 'overview'"): the
    default camera there is MuJoCo's free camera (the whole model in view), said once; an unknown name is refused."""
    import imageio_ffmpeg

    from vphri_mj import cli

    _bare_ur5e(tmp_path / "arm")
    scenario = _scenario(tmp_path, "arm/scene.xml", duration=0.1)
    png = tmp_path / "frame.png"
    assert cli.main(["frame", str(scenario), "--out", str(png), "--width", "160", "--height", "90"]) == 0
    captured = capsys.readouterr()
    assert "MuJoCo's free camera" in captured.out and png.stat().st_size > 0
    import matplotlib.image

    image = matplotlib.image.imread(png)
    assert image.shape[:2] == (90, 160) and image[..., :3].std() > 0.01  # a picture, not a blank
    out = tmp_path / "run"
    assert cli.main(["run", str(scenario), "--out", str(out), "--video", "--fps", "10", "--speed", "1",
                     "--width", "160", "--height", "90"]) == 0
    assert next(imageio_ffmpeg.read_frames(str(out / "video.mp4")))["size"][0] == 160
    assert cli.main(["frame", str(scenario), "--camera", "side", "--out", str(tmp_path / "x.png")]) == 2
    assert "unknown camera 'side'. Valid cameras: (none) (or 'free': MuJoCo's free camera)" in capsys.readouterr().err

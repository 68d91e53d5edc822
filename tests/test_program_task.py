"""A robot program as a scenario's task ([task] program = "x.script": robots.program.task, docs/programs.md): the
keys it excludes, the file read relative to the scenario, the engine's reference at its ticks equal to the plan,
the simulated TCP path of a movel straight, and the round trip through the scenario.toml a run writes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import vphri_mj
from vphri_mj import resolve
from vphri_mj.core.errors import ConfigError
from vphri_mj.robots import moves as M
from vphri_mj.robots.motion import build_for, program, reference
from vphri_mj.scenario import toml as scenario_io
from vphri_mj.scenario import write
from vphri_mj.sim import kernels as K

HOME = [0, -1.5708, 1.5708, -1.5708, -1.5708, 0]
#: A straight 0.3 m stroke of the UR5e's tool across its front, at 0.25 m/s (movel's default), from above the
#: point it starts at (a movej there first): the tool pointing down, as at home.
STROKE = """def stroke():
  start = p[-0.45, -0.15, 0.25, 2.2214, 2.2214, 0]
  movej(start, a=1.4, v=1.05)
  movel(p[-0.45, 0.15, 0.25, 2.2214, 2.2214, 0], a=1.2, v=0.25)
end
"""


def scenario(tmp_path: Path, text: str = STROKE, task: str = "", case: str = "A") -> Path:
    (tmp_path / "prog").mkdir(exist_ok=True)
    (tmp_path / "prog" / "stroke.script").write_text(text)
    path = tmp_path / "s.toml"
    path.write_text(f'name = "stroke"\ncase = "{case}"\n[task]\nhome = {HOME}\nprogram = "prog/stroke.script"\n'
                    f'{task}\n[robot]\nmodel = "ur5e"\n[wall]\nenabled = false\n')
    return path


def test_program_read_relative_to_the_scenario_file(tmp_path):
    cfg = scenario_io.load_scenario(scenario(tmp_path))
    assert Path(cfg.task.program) == (tmp_path / "prog" / "stroke.script").resolve()
    assert cfg.task.waypoints is None


@pytest.mark.parametrize("extra, named", [
    ("waypoints = [[0.1, 0.2, 0.3]]", ("task.waypoints", "task.program")),
    ("speed_scale = 0.8", ("task.speed_scale",)),
    ("return_home = false", ("task.return_home",)),
    ("durations = [1.0, 2.0]", ("task.durations",)),
])
def test_waypoint_keys_with_a_program_refused(tmp_path, extra, named):
    with pytest.raises(ConfigError) as e:
        scenario_io.load_scenario(scenario(tmp_path, task=extra))
    assert all(k in str(e.value) for k in named), str(e.value)


def test_missing_and_bad_programs_named(tmp_path):
    path = scenario(tmp_path)
    (tmp_path / "prog" / "stroke.script").unlink()
    with pytest.raises(ConfigError, match="does not exist"):
        resolve(scenario_io.load_scenario(path))
    path = scenario(tmp_path, text="movel(p[0.3, 0, 0.3, 0, 3.14, 0])\nwhile True:\n")
    with pytest.raises(ConfigError, match=r"stroke.script: line 2.*loop"):
        resolve(scenario_io.load_scenario(path))


@pytest.fixture(scope="module")
def stroke(tmp_path_factory):
    return resolve(scenario_io.load_scenario(scenario(tmp_path_factory.mktemp("stroke"))))


def test_engine_reference_at_its_ticks_is_the_plan(stroke):
    """At every tick of the loop the reference is the planned q, qd and qdd (the pieces centred on the samples,
    each with its sample's acceleration: the feedforward's M(q) qdd term); the run lasts the program's run time
    plus the settling time. A waypoint task's engine has no acceleration rows (its time law's s'')."""
    cfg = stroke.config
    traj = program(cfg)
    assert traj.dt == cfg.timestep and cfg.task.durations == (traj.t_final,)
    assert cfg.duration == pytest.approx(traj.t_final + 0.5)
    p, _ = build_for(cfg, cfg.timestep)
    n = traj.q.shape[1]
    q, qd, qdd = np.zeros(n), np.zeros(n), np.zeros(n)
    worst_q = worst_qd = worst_qdd = 0.0
    for k in range(0, len(traj.time) - 1, 7):
        K.sampled(k * cfg.timestep, 1.0, p.starts, p.durations, p.q0, p.delta, p.c, p.c1, p.accel, q, qd, qdd)
        worst_q = max(worst_q, float(np.abs(q - traj.q[k]).max()))
        worst_qd = max(worst_qd, float(np.abs(qd - traj.qd[k]).max()))
        worst_qdd = max(worst_qdd, float(np.abs(qdd - traj.qdd[k]).max()))
    assert worst_q < 1e-12 and worst_qd < 1e-9 and worst_qdd == 0.0
    assert np.abs(traj.qdd).max() > 1.0  # there is an acceleration to carry [rad/s^2]
    K.sampled(100 * cfg.timestep, 0.5, p.starts, p.durations, p.q0, p.delta, p.c, p.c1, p.accel, q, qd, qdd)
    assert np.allclose(qdd, 0.25 * traj.qdd[100]) and np.allclose(qd, 0.5 * traj.qd[100])  # slowed: rate^2, rate
    assert build_for(resolve(vphri_mj.preset("ur5e-pick-place-A")).config, 1e-3)[0].accel.shape == (0, n)
    assert p.n_final == len(traj.time) - 1  # the clocks stop at the last sample, at rest
    # from Python (figures, the derived gains): the samples, accelerations included
    assert np.allclose(reference(cfg, traj.time[::50]), traj.q[::50], atol=1e-12)


def test_simulated_movel_is_straight(stroke):
    """The simulated TCP (case A, the rigid arm on its PD and the inverse-dynamics feedforward, its M(q) qdd term
    from the plan's accelerations) on the movel stays on the straight line to the PD's tracking error: within
    0.05 mm (0.013 mm measured, at the movel's start: what is left of the movej's lag as it ended) and, once that
    has settled (0.15 s: about six time constants of the PD's 40 rad/s mode), within 0.01 mm (0.0035 mm), and on
    the planned TCP path within 0.1 mm (0.030 mm). Without the qdd term (qdd_d = 0): 0.40, 0.14 and 0.76 mm.
    The joint-space move between the same points bows 24 mm away from the line, so the test tells the two apart."""
    cfg = stroke.config
    traj = program(cfg)
    w = [w for w in traj.windows if w.kind == "movel"][0]
    run = vphri_mj.simulate(stroke)
    t, q = np.asarray(run["t"]), np.asarray(run["q"])
    arm = M.Arm(stroke.robot)
    inside = (t >= w.start) & (t <= w.end)
    pts = np.array([arm.tcp(qq, w.tcp)[0] for qq in q[inside]])
    a, b = np.array([-0.45, -0.15, 0.25]), np.array([-0.45, 0.15, 0.25])
    u = (b - a) / np.linalg.norm(b - a)
    rel = pts - a
    off_line = np.linalg.norm(rel - np.outer(rel @ u, u), axis=1)
    settled = t[inside] >= w.start + 0.15
    assert off_line.max() < 0.05e-3, off_line.max()
    assert off_line[settled].max() < 0.01e-3, off_line[settled].max()
    on_plan = traj.tcp_position[np.clip(np.round(t[inside] / traj.dt).astype(int), 0, len(traj.time) - 1)]
    assert np.linalg.norm(pts - on_plan, axis=1).max() < 0.1e-3
    assert np.linalg.norm(pts[-1] - b) < 1e-3  # it arrives (within the PD's settling at the move's end)
    # the same two points joined in joint space
    q0, q1 = traj.q[int(round(w.start / traj.dt))], traj.q[-1]
    bow = max(float(np.linalg.norm(np.cross(arm.tcp(q0 + s * (q1 - q0), w.tcp)[0] - a, u)))
              for s in np.linspace(0, 1, 21))
    assert bow > 10e-3, bow
    assert math.isclose(np.max(traj.tool_speed()[int(w.start / traj.dt):int(w.end / traj.dt)]), 0.25, rel_tol=1e-3)


def test_written_scenario_reproduces_the_program_task(stroke, tmp_path):
    text = write.scenario_to_toml(stroke, provenance=True)
    (tmp_path / "again.toml").write_text(text)
    again = resolve(scenario_io.load_scenario(tmp_path / "again.toml"))
    assert again.config == stroke.config


def test_vphri_run_a_program_alone(tmp_path, capsys):
    """`vphri run x.script --robot ur5e`: the program from the robot's home keyframe, no body part; the written
    scenario.toml runs it again to the same summary. --robot with a scenario file is refused."""
    from vphri_mj import cli

    script = tmp_path / "stroke.script"
    script.write_text(STROKE)
    assert cli.main(["run", str(script), "--robot", "ur5e", "--out", str(tmp_path / "one"), "--set", "case=A"]) == 0
    text = (tmp_path / "one" / "scenario.toml").read_text()
    assert f'program = "{script.resolve()}"' in text and 'model = "ur5e"' in text and 'case = "A"' in text
    import hashlib
    import json

    info = json.loads((tmp_path / "one" / "run.json").read_text())  # the program run, by its bytes
    assert info["program"] == {"program_file": str(script.resolve()),
                               "program_sha256": hashlib.sha256(script.read_bytes()).hexdigest()}
    assert cli.main(["run", str(tmp_path / "one" / "scenario.toml"), "--out", str(tmp_path / "two")]) == 0
    assert (tmp_path / "one" / "summary.json").read_text() == (tmp_path / "two" / "summary.json").read_text()
    assert cli.main(["run", "paper-A", "--robot", "ur5e", "--out", str(tmp_path / "three")]) == 2
    assert "--robot ur5e: only with a robot program" in capsys.readouterr().err


TOOL = STROKE.replace("  movej(start", "  set_tcp(p[0, 0, 0.15, 0, 0, 0])\n  set_payload(2.0, [0.01, 0, 0.08])\n"
                      "  movej([0, -1.5708, 1.5708, -1.5708, -1.0, 0])\n  movej(start")  # wrist 2 swings the tool


@pytest.fixture(scope="module")
def tooled(tmp_path_factory):
    return resolve(scenario_io.load_scenario(scenario(tmp_path_factory.mktemp("tool"), text=TOOL)))


def test_set_payload_is_carried_and_counted(tooled, stroke):
    """set_payload(2 kg, cog): a point mass on the flange at the cog (UR's tool flange frame), carried by the plant
    and by the controller's inverse dynamics (its gravity torque at rest grows by J_cog^T m g, the point mass's own),
    and counted by ISO/TS 15066's formula as m_L."""
    import mujoco

    from vphri_mj.analysis.pfl import robot_mass
    from vphri_mj.run.scene import PAYLOAD_BODY
    from vphri_mj.run.simulate import Scenario

    with_load, without = Scenario(tooled), Scenario(stroke)
    model = with_load.plant.model
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
    assert body >= 0 and model.body_mass[body] == 2.0
    q = np.asarray(tooled.config.task.home, float)
    arm = M.Arm(tooled.robot)
    pos, rot = arm.tool0(q)
    cog_world = pos + rot @ np.array([0.01, 0, 0.08])
    data = mujoco.MjData(model)
    data.qpos[with_load.plant.qpos_idx] = q
    mujoco.mj_kinematics(model, data)
    assert np.allclose(data.xipos[body], cog_world, atol=1e-9)  # its centre of mass
    zero = np.zeros(6)
    extra = with_load.inverse(q, zero, zero, np.zeros(6)) - without.inverse(q, zero, zero, np.zeros(6))
    jac = arm.jacobian(q, cog_world)[:3]
    assert np.allclose(extra, jac.T @ (2.0 * np.array([0, 0, 9.81])), atol=2e-3 * 9.81 * 2.0)
    assert robot_mass(tooled.config).payload_kg == pytest.approx(robot_mass(stroke.config).payload_kg + 2.0)


def test_set_tcp_speeds_are_the_tcps(tooled):
    """The reported TCP speed is set_tcp's point's (the plan's TCP path, differentiated), not the flange's: through
    the movej of wrist 2, which swings the tool, they differ by the 0.15 m lever times its speed."""
    from vphri_mj.analysis.pfl import flange_speeds

    cfg = tooled.config
    traj = program(cfg)
    reported = flange_speeds(cfg, traj.q, traj.qd)
    inner = slice(2, -2)
    assert np.allclose(reported[inner], traj.tool_speed()[inner], atol=2e-3)  # central differences at 1 ms
    pos = np.array([M.Arm(tooled.robot).tool0(q)[0] for q in traj.q])
    flange = np.linalg.norm(np.gradient(pos, traj.dt, axis=0), axis=1)
    assert np.max(np.abs(flange - reported)[inner]) > 0.02


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


# palletise's program is planned in Python at 1 ms (about 12 s of CPU, the fast tier's costliest test): slow tier
@pytest.mark.parametrize("name", ["pick-place", pytest.param("palletise", marks=pytest.mark.slow)])
def test_example_scenarios_resolve_and_pass_their_checks(name):
    """examples/NAME.toml: the program read beside it, the body parts outside the arm at the start (the pre-run
    checks pass), the program's payload on the flange."""
    from vphri_mj.run.simulate import Scenario

    res = resolve(scenario_io.load_scenario(EXAMPLES / f"{name}.toml"))
    assert Path(res.config.task.program) == (EXAMPLES / f"{name}.script").resolve()
    assert [b.body_region for b in res.config.bodies] == ["hand", "lower_arm"]
    sc = Scenario(res)
    sc.check()  # raises where a body part starts inside the arm or the timestep is unstable


@pytest.mark.slow
def test_vphri_run_example_from_a_copy(tmp_path):
    """`vphri run examples/pick-place.toml` from a copy of examples/ (a fresh clone's): valid, both body parts
    touched, within the limits (case A)."""
    import json
    import shutil

    from vphri_mj import cli

    shutil.copytree(EXAMPLES, tmp_path / "examples")
    assert cli.main(["run", str(tmp_path / "examples" / "pick-place.toml"), "--out", str(tmp_path / "out")]) == 0
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["valid"] and s["within_limits"]
    assert all(p["episodes"] for p in s["body_parts"])


def test_segment_speed_scales_scale_each_move(tmp_path, stroke):
    """task.segment_speed_scales on a program: move i's v and a times factor i (assess's search variable): the
    movel at half its v runs its plateau at 0.125 m/s; a wrong count names the program's moves."""
    cfg = resolve(scenario_io.load_scenario(scenario(tmp_path, task="segment_speed_scales = [1.0, 0.5]"))).config
    traj, base = program(cfg), program(stroke.config)
    w = traj.windows[1]
    assert (w.v, w.a) == (0.125, 0.6) and traj.windows[0] == base.windows[0]
    speed = traj.tool_speed()[int(w.start / traj.dt) + 2:int(w.end / traj.dt) - 2]
    assert math.isclose(speed.max(), 0.125, rel_tol=1e-3)
    assert cfg.task.durations[0] > stroke.config.task.durations[0]
    with pytest.raises(ConfigError, match=r"3 factors for the program's 2 moves \(line 3, movej to start, line 4"):
        resolve(scenario_io.load_scenario(scenario(tmp_path, task="segment_speed_scales = [1.0, 0.5, 1.0]")))
    with pytest.raises(ConfigError, match=r"each in \(0, 1\]"):
        scenario_io.load_scenario(scenario(tmp_path, task="segment_speed_scales = [1.0, 1.5]"))


def test_a_changed_program_is_refused_by_its_recorded_run_time(stroke, tmp_path):
    """The scenario.toml beside a run records the program's run time; the program file changed since (a slower
    movel), reading it again is refused naming task.durations rather than running another program."""
    text = write.scenario_to_toml(stroke, provenance=True)
    script = Path(stroke.config.task.program)
    copy = tmp_path / "stroke.script"
    copy.write_text(script.read_text().replace("v=0.25", "v=0.2"))
    (tmp_path / "again.toml").write_text(text.replace(str(script), str(copy)))
    with pytest.raises(ConfigError, match=r"task.durations: .* is not the run time of the program"):
        resolve(scenario_io.load_scenario(tmp_path / "again.toml"))


#: Two payloads in time: 0.5 kg for the movej, 2 kg (a part gripped) from the movel on.
TWO_LOADS = STROKE.replace("  movej(start", "  set_payload(0.5, [0, 0, 0.05])\n  movej(start").replace(
    "  movel(", "  sleep(0.2)\n  set_payload(2.0, [0, 0, 0.08])\n  movel(")


def test_set_payload_takes_effect_at_its_time(tmp_path):
    """set_payload at its line's time: the model (the plant and the controller's copy) carries 0.5 kg until the
    program reaches the second set_payload (the movel's start on the task's clock), 2 kg from there; the ISO/TS
    15066 formula counts the mass in force at a contact's start (the previous step's task time, as the loop)."""
    import mujoco

    from vphri_mj.analysis.pfl import payload_changes, program_payload_at, robot_mass
    from vphri_mj.run.scene import PAYLOAD_BODY, payload_schedule
    from vphri_mj.run.simulate import Scenario

    res = resolve(scenario_io.load_scenario(scenario(tmp_path, text=TWO_LOADS)))
    traj = program(res.config)
    change = [w for w in traj.windows if w.kind == "movel"][0].start
    schedule = payload_schedule(res.config)
    assert [(t, m) for t, m, _ in schedule] == [(0.0, 0.5), (change, 2.0)]
    sc = Scenario(res)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY) for m in (sc.plant.model, sc.inverse.model)]
    seen = []

    def look(k):
        t_i = float(sc.signals.t_interp[0])
        seen.append((t_i, sc.plant.model.body_mass[ids[0]], sc.inverse.model.body_mass[ids[1]],
                     sc.plant.model.body_pos[ids[0]][2]))
        return False

    rec = sc.execute(chunk=100, after_chunk=look)
    before = [s for s in seen if s[0] < change - 1e-3]
    after = [s for s in seen if s[0] > change + 1e-3]
    assert before and after
    assert all(s[1] == s[2] == 0.5 for s in before) and all(s[1] == s[2] == 2.0 for s in after)
    assert before[0][3] != after[0][3]  # its centre of gravity moved with it
    # the formula's m_L: the mass in force when a contact would begin, against the heaviest for the run
    t = np.asarray(rec["t"])
    early, late = float(t[int(0.5 * change / traj.dt)]), float(t[int((change + 0.2) / traj.dt)])
    changes = payload_changes(res.config)  # the analysis's schedule: the same changes, cog in the tool flange frame
    assert [(t, m) for t, m, _ in changes] == [(0.0, 0.5), (change, 2.0)]
    assert program_payload_at(changes, rec, early) == 0.5 and program_payload_at(changes, rec, late) == 2.0
    assert program_payload_at((), rec, early) is None and program_payload_at(changes, rec, None) is None
    assert robot_mass(res.config, 0.5).payload_kg == pytest.approx(robot_mass(res.config).payload_kg - 1.5)


def test_the_safety_systems_momentum_counts_the_payload_in_force(tmp_path):
    """The safety system's momentum (sum m_i |v_i|, sim.safety) reads the arm's masses from the model as
    sim.payload leaves them, so a program's set_payload counts there as on a UR (the momentum limit counts the
    payload in force): raising the payload body's mass from 0.5 to 2 kg adds 1.5 kg times its centre of mass's
    speed, that speed from MuJoCo's centre-of-mass Jacobian (mj_jacBodyCom), to 1e-9."""
    import mujoco

    from vphri_mj.run.scene import PAYLOAD_BODY
    from vphri_mj.run.simulate import Scenario
    from vphri_mj.sim import safety

    path = scenario(tmp_path, text=TWO_LOADS)
    path.write_text(path.read_text() + "[safety]\nenabled = true\n")
    sc = Scenario(resolve(scenario_io.load_scenario(path)))
    p, _ = sc.components.safety
    model, data = sc.plant.model, sc.plant.data
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
    assert body in set(p.bodies.tolist())
    data.qvel[sc.plant.dof_idx] = [0.3, -0.4, 0.5, 0.6, -0.7, 0.8]  # [rad/s]

    def at(mass):
        step = mass - float(model.body_mass[body])
        model.body_mass[body] = mass
        b = body
        while b > 0:  # the subtree masses as MuJoCo's compiler (and sim.payload) keeps them
            model.body_subtreemass[b] += step
            b = int(model.body_parentid[b])
        model.body_subtreemass[0] += step
        mujoco.mj_forward(model, data)
        jac = np.zeros((3, model.nv))
        mujoco.mj_jacBodyCom(model, data, jac, None, body)
        return safety.momentum(p, 0.0), float(np.linalg.norm(jac @ data.qvel))

    light, v_light = at(0.5)
    heavy, v_heavy = at(2.0)
    assert v_light > 0.1 and v_heavy == pytest.approx(v_light, rel=1e-12)
    assert heavy - light == pytest.approx(1.5 * v_light, rel=1e-9)

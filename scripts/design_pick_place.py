"""A pick-and-place cycle per robot with a hand in the way: design it and write the presets.

The cycle (vphri_mj.task): from HOME, tool pointing down, the flange goes to above pick, pick,
above pick, above place, place, above place and back home, the flange keeping home's orientation.
Every length is scaled by the robot's datasheet reach (robots.py), as scripts/design_robot_wall.py
does for the paper's collision, in cylindrical coordinates about the base axis from the flange at
home (radius rho_h, azimuth phi_h, height z_h):

    pick          at phi_h + PICK_TURN,  radius rho_h, height z_h - DESCENT reach
    place         at phi_h + PLACE_TURN, radius rho_h, height z_h - DESCENT reach
    above either  the same at z_h (the transfer height)

so the transfer from above pick to above place is a base turn of PLACE_TURN - PICK_TURN at the
transfer height, the motion of a pick-and-place cell. Home: the paper presets' start pose with
wrist 1 at -(q2 + q3) - pi/2 (the tool straight down) on the UR arms, scripts/design_robot_wall.py's
POSES on the Panda (already tool down).

The hand: the [wall] box as the ISO/TS 15066 hand region (Ks = 75 N/mm, clamped as today: a hand
held against a fixture), the size of an adult hand (HAND: half extents 0.045 m across the palm,
0.015 m thick, 0.095 m long, fingers up), centred on the flange's path at the middle of the
transfer (the flange position at half the transfer segment's duration, along the desired motion),
its thin axis along the flange's motion there, so that the arm meets the palm head-on. The first
touch along the desired motion is printed and written into the preset's comments.

Timing: speed_scale SPEED_SCALE of the robot's joint speed and acceleration limits (robots.py), a
DWELL at each waypoint (a gripper closing or opening), the paper's sixth-order polynomial per
segment. Case A and B as the <robot>-A/-B presets: every other value is paper-B's (detection,
sensors, dt); Kmax by the paper's rule along this task (vphri_mj.robots.paper_kmax on the peak load
of the task's desired motion), the PD gains the UR3's (paper-B) on the UR3 and derived at home
(vphri_mj.robots.pd_gains) elsewhere, written out.

    python scripts/design_pick_place.py ur3           # print the task, the hand and its first touch
    python scripts/design_pick_place.py --write       # write vphri_mj/presets/<robot>-pick-place-{A,B}.toml
"""

from __future__ import annotations

import argparse
import math
import textwrap
from pathlib import Path

import mujoco
import numpy as np

from vphri_mj import config as C
from vphri_mj.assets import load_model
from vphri_mj.joint import case_armature
from vphri_mj.outputs import atomic_write_text
from vphri_mj.robots import UR3_DEFAULTS, paper_kmax, peak_load, robot
from vphri_mj.task import Kinematics, flange_path
from vphri_mj.trajectory import path, reference, segments
from vphri_mj.wall import arm_collision_geoms, place_wall

PRESETS = Path(__file__).resolve().parent.parent / "vphri_mj" / "presets"
ROBOTS = ("ur3", "ur3e", "ur5e", "ur10e", "panda")
UR_HOME = (1.2, -1.2, 1.4, -0.2 - math.pi / 2, -1.5708, 0.0)  # paper-B's q0, wrist 1 turned for the tool down
HOMES = {"panda": (0.0, 0.0, 0.0, -2.0, 0.0, 2.0, 0.785)}  # scripts/design_robot_wall.py's POSES
PICK_TURN, PLACE_TURN = 0.3, 1.5  # [rad] about the base axis from home's azimuth
DESCENT = 0.2  # [reach]: the UR3's 0.1 m from the transfer height down to pick and place
HAND = (0.045, 0.015, 0.095)  # half extents [m]: across the palm, its thickness, its length
SPEED_SCALE = 0.5  # of the joint speed and acceleration limits
DWELL = 0.25  # [s] at each waypoint
TRANSFER = 3  # the segment above pick -> above place (0: home -> above pick)
RADIAL_OFFSETS = (-0.3, -0.2, -0.1, 0.0, 0.1)  # [reach]: the hand's radial placements tried
HEIGHT_OFFSETS = (0.0, 0.1, 0.2)  # [reach]: and its heights above the transfer height


def home(name: str) -> tuple[float, ...]:
    return HOMES.get(name, UR_HOME)


def waypoints(name: str) -> tuple[tuple[float, float, float], ...]:
    r = robot(name)
    p, _ = Kinematics(r).flange(home(name))
    rho, phi, z = math.hypot(p[0], p[1]), math.atan2(p[1], p[0]), float(p[2])
    low = z - DESCENT * r.reach_m

    def at(turn: float, height: float) -> tuple[float, float, float]:
        return (round(rho * math.cos(phi + turn), 4), round(rho * math.sin(phi + turn), 4), round(height, 4))

    return (at(PICK_TURN, z), at(PICK_TURN, low), at(PICK_TURN, z), at(PLACE_TURN, z), at(PLACE_TURN, low),
            at(PLACE_TURN, z))


def task(name: str) -> C.TaskConfig:
    return C.TaskConfig(home=home(name), waypoints=waypoints(name), speed_scale=SPEED_SCALE, dwell=DWELL, order=6,
                        return_home=True)


def scenario(name: str, case: str = "A", wall: C.WallConfig | None = None, **joint) -> C.ScenarioConfig:
    return C.ScenarioConfig(
        name=f"{name}-pick-place-{case}", case=case, timestep=0.001, task=task(name),
        robot=C.RobotConfig(model=name), joint=C.JointConfig(law="paper", **joint),
        controller=C.ControllerConfig(kp=UR3_DEFAULTS["controller.kp"], kd=UR3_DEFAULTS["controller.kd"])
        if name == "ur3" else C.ControllerConfig(),
        wall=wall or C.WallConfig(enabled=False),
        detection=C.DetectionConfig(threshold=0.2, mapping="abs", reaction="freeze", release_hold=0.2),
        sensors=C.SensorConfig(resolution=2.3968e-05))


def hand(cfg: C.ScenarioConfig) -> C.WallConfig:
    """The hand box centred on the flange's path at the middle of the transfer, thin along the motion."""
    seg = segments(cfg)
    t_mid = seg.starts[TRANSFER] + 0.5 * seg.durations[TRANSFER]
    times, pos = flange_path_at(cfg, np.array([t_mid - 1e-3, t_mid, t_mid + 1e-3]))
    v = pos[2] - pos[0]
    yaw = math.atan2(v[1], v[0]) - math.pi / 2  # the box's y (its thickness) along the motion
    return C.WallConfig(pos=tuple(round(float(x), 4) for x in pos[1]), euler=(0.0, 0.0, round(yaw, 4)), size=HAND,
                        contact_model="eq13", body_region="hand", damping=0.0)


def flange_path_at(cfg: C.ScenarioConfig, times) -> tuple[np.ndarray, np.ndarray]:
    r = robot(cfg.robot.model)
    kin = Kinematics(r)
    return times, np.array([kin.flange(q)[0] for q in reference(cfg, times)])


def first_touch(cfg: C.ScenarioConfig, dt: float = 1e-3) -> tuple[float, float, str]:
    """(time [s], approach speed [m/s], body) of the first touch of an arm collision geom on the box
    along the desired motion; the approach speed is the rate at which the gap closed over the last dt."""
    model = load_model(cfg.model)
    data = mujoco.MjData(model)
    geom = place_wall(model, data, cfg.wall)
    geoms = arm_collision_geoms(model, geom)
    adr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in cfg.robot.joints]
    fromto = np.zeros(6)
    times = np.arange(0.0, segments(cfg).t_final, dt)
    before = None
    for t, q in zip(times, reference(cfg, times), strict=True):
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        gaps = [mujoco.mj_geomDistance(model, data, g, geom, 0.1, fromto) for g in geoms]
        i = int(np.argmin(gaps))
        if gaps[i] <= 0.0:
            body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[geoms[i]])
            return float(t), float((before[i] - gaps[i]) / dt) if before is not None else 0.0, body
        before = gaps
    return math.inf, 0.0, ""


def place_hand(name: str, k: tuple[float, ...]) -> tuple[C.WallConfig, tuple[float, float, str, float]]:
    """The hand on the transfer (``hand``) moved radially by RADIAL_OFFSETS and up by HEIGHT_OFFSETS
    [reach]: of the placements the arm first touches during the transfer, the one case A hits fastest
    along the contact normal (the summary's impact_normal_speed_m_s: head-on rather than a graze of the
    box's side) at which both cases run cleanly to the end, detect and freeze. Two things rule
    placements out, both found by simulating them (docs/paper-notes.md, "Tasks"): in case B the last
    wrist link keeps almost no inertia about its axis (its motor's is behind the virtual spring), and a
    contact that torques it once its spring has yielded spins it up until the run stops as exploded;
    and on the UR arms the head-on hits of the leading wrist 1 are not detected in case B (the spring
    yields, the arm slides past the thin hand and the task runs on), so the UR presets keep a glancing
    hit that both cases detect."""
    import dataclasses

    import vphri_mj
    from vphri_mj.errors import SimulationError

    r = robot(name)
    base = hand(scenario(name))
    yaw = base.euler[2]
    radial = np.array([math.cos(yaw), math.sin(yaw), 0.0])  # the box's x axis, across the palm
    seg = segments(scenario(name))
    window = (seg.starts[TRANSFER], seg.starts[TRANSFER] + seg.durations[TRANSFER])
    candidates = []
    for up in HEIGHT_OFFSETS:
        for off in RADIAL_OFFSETS:
            shift = off * r.reach_m * radial + np.array([0.0, 0.0, up * r.reach_m])
            wall = dataclasses.replace(base, pos=tuple(round(float(v), 4) for v in np.array(base.pos) + shift))
            touch = first_touch(scenario(name, wall=wall))
            if window[0] <= touch[0] <= window[1]:  # met on the transfer, not on the way to pick
                candidates.append((wall, touch))
    ranked = []
    for wall, touch in candidates:  # case A's own measure of a head-on hit: the normal speed at first contact
        try:
            a = vphri_mj.simulate(scenario(name, "A", wall, kmax=k)).summary()
        except SimulationError:
            continue
        if a["detection_time_s"] is not None and a["frozen_at_s"] is not None:
            ranked.append((a["impact_normal_speed_m_s"], wall, touch))
    for speed, wall, touch in sorted(ranked, key=lambda c: -c[0]):
        try:
            b = vphri_mj.simulate(scenario(name, "B", wall, kmax=k)).summary()
        except SimulationError:
            continue
        if b["detection_time_s"] is not None and b["frozen_at_s"] is not None:
            return wall, (*touch, speed)
    raise SystemExit(f"{name}: no hand placement of the grid runs cleanly, detects and freezes in both cases")


def kmax(cfg: C.ScenarioConfig) -> tuple[float, ...]:
    """The paper's Kmax rule along the task (robots.paper_kmax), as the <robot>-B presets derive it."""
    r = robot(cfg.robot.model)
    link = case_armature(cfg.robot.armature, True, cfg.robot.link_armature)
    rule = paper_kmax(peak_load(r, path(cfg), link), r.torque_limit, cfg.detection.threshold, cfg.joint.d_low)
    return tuple(float(max(k, lo)) for k, lo in zip(rule["kmax"], cfg.joint.kmin, strict=True))


def _vec(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _rows(rows) -> str:
    return "[\n" + "".join(f"    {_vec(row)},\n" for row in rows) + "]"


def preset_toml(name: str, case: str, wall: C.WallConfig, touch: tuple[float, float, str, float],
                k: tuple[float, ...]) -> str:
    cfg = scenario(name, case, wall, kmax=k)
    r = robot(name)
    t, ct, rb = cfg.task, cfg.controller, cfg.robot
    times, pos = flange_path(cfg, 2001)
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(times)
    head = ("case A: rigid joints, feedforward + PD on the joints" if case == "A" else
            "case B: feedforward + PD on the virtual rotor, the Eq. 11 virtual joint") + ", the Eq. 16-19 time freeze."
    lines = [
        *(f"# {line}" for line in textwrap.wrap(f"A pick-and-place cycle on the {r.description}, {head}", 100)),
        "# A hand (ISO/TS 15066 hand region, clamped) stands across the transfer from pick to place.",
        "# Written by scripts/design_pick_place.py --write (do not edit by hand: change the script and rerun);",
        "# docs/paper-notes.md, \"Tasks\".",
        f'name = "{name}-pick-place-{case}"',
        f'description = "Pick and place on the {name}, case {case}, a hand across the transfer"',
        f'case = "{case}"',
        f"# duration: unset, the task's end ({t.end:.3f} s) + 0.5 s settling",
        "timestep = 0.001   # [s], physics and control period",
        "",
        "[task]",
        "# From home (tool down) to above pick, pick, above pick, above place, place, above place, home;",
        f"# pick and place {PICK_TURN} and {PLACE_TURN} rad about the base from home's azimuth, {DESCENT} reach "
        "below the transfer height.",
        f"home = {_vec(t.home)}",
        f"waypoints = {_rows(t.waypoints)}",
        f"speed_scale = {SPEED_SCALE}   # of the joint speed and acceleration limits: peak flange speed "
        f"{speed.max():.2f} m/s",
        f"dwell = {DWELL}         # [s] at each waypoint (the gripper)",
        "order = 6            # the paper's sixth-order polynomial per segment",
        "return_home = true",
        "",
        "[robot]",
        f'model = "{name}"',
        f"armature = {_vec(rb.armature)}   # the model's joint armature",
        f"link_armature = {_vec(rb.link_armature)}    # case B moves it all behind the spring (Eq. 8-9)",
        "",
        "[joint]",
        'law = "paper"',
        f"kmin = {_vec(cfg.joint.kmin)}  # [Nm/rad], the paper's Fig. 3",
        "# Kmax [Nm/rad]: the paper's rule along this task (vphri_mj.robots.paper_kmax), written out.",
        f"kmax = {_vec(k)}",
        "d_low = 0.0873     # [rad], Eq. 11 (5 degrees)",
        "d_high = 0.5236    # [rad], Eq. 11 (30 degrees)",
        "",
        "[controller]",
        *(["# paper-B's gains (the UR3)."] if name == "ur3" else
          ["# Derived: a critically damped 40 rad/s mode on each joint's inertia at home (vphri_mj.robots.pd_gains)."]),
        f"kp = {_vec(ct.kp)}   # [Nm/rad]",
        f"kd = {_vec(ct.kd)}   # [Nm s/rad]",
        "feedforward = true",
        "",
        "[wall]",
        *(f"# {line}" for line in textwrap.wrap(
            f"Placed by scripts/design_pick_place.py: a hand {2 * HAND[0]:.3f} x {2 * HAND[1]:.3f} x {2 * HAND[2]:.3f} "
            f"m on the flange's path at the middle of the transfer, its palm facing the motion, moved radially and "
            f"up to where case A hits it fastest along the contact normal with both cases running cleanly (the "
            f"script's place_hand): the {touch[2]} first touches it at t = {touch[0]:.3f} s along the desired "
            f"motion; case A's normal speed at the first contact {touch[3]:.3f} m/s.", 100)),
        f"pos = {_vec(wall.pos)}",
        f"euler = {_vec(wall.euler)}",
        f"size = {_vec(wall.size)}",
        'contact_model = "eq13"',
        'body_region = "hand"   # ISO/TS 15066 Annex A: Ks = 75 N/mm, limits 140 / 280 N',
        "damping = 0.0        # D [N s/m]: undamped tissue",
        "",
        "[detection]",
        "threshold = 0.2       # Eq. 17 (as paper-B)",
        'mapping = "abs"',
        'reaction = "freeze"   # t_i1, the task\'s time, stays at the first detection (paper §5)',
        "release_hold = 0.2",
        "",
        "[sensors]",
        "resolution = 2.3968e-05   # [rad]: an 18-bit encoder (as paper-B)",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robots", nargs="*", default=list(ROBOTS))
    ap.add_argument("--write", action="store_true", help="write the robots' -pick-place-A and -B presets")
    args = ap.parse_args()
    for name in args.robots:
        free = scenario(name)
        k = kmax(scenario(name, "B"))
        wall, touch = place_hand(name, k)
        seg = segments(free)
        print(f"{name}: home {free.task.home}\n  durations {np.round(seg.durations, 4).tolist()} s, end "
              f"{free.task.end:.3f} s; hand at {wall.pos}, yaw {wall.euler[2]}; first touch at {touch[0]:.3f} s, "
              f"gap closing at {touch[1]:.3f} m/s, {touch[2]}; case A's normal speed {touch[3]:.3f} m/s; kmax {k}")
        if args.write:
            for case in ("A", "B"):
                out = PRESETS / f"{name}-pick-place-{case}.toml"
                atomic_write_text(out, preset_toml(name, case, wall, touch, k))
                print(f"  wrote {out}")


if __name__ == "__main__":
    main()

"""A pick-and-place cycle per robot with a hand in the way: design it and write the presets.

The cycle (vphri_mj.robots.task): from HOME, tool pointing down, the flange goes to above pick, pick,
above pick, above place, place, above place and back home, the flange keeping home's orientation.
Every length is scaled by the robot's datasheet reach (robots/registry.py), as scripts/design_robot_wall.py
does for the paper's collision, in cylindrical coordinates about the base axis from the flange at
home (radius rho_h, azimuth phi_h, height z_h):

    pick          at phi_h + PICK_TURN,  radius rho_h, height z_h - DESCENT reach
    place         at phi_h + PLACE_TURN, radius rho_h, height z_h - DESCENT reach
    above either  the same at z_h (the transfer height)

so the transfer from above pick to above place is a base turn of PLACE_TURN - PICK_TURN at the
transfer height, the motion of a pick-and-place cell. Home: the paper presets' start pose with
wrist 1 at -(q2 + q3) - pi/2 (the tool straight down) on the UR arms, scripts/design_robot_wall.py's
POSES on the Panda (already tool down).

The hand: the [wall] box as the ISO/TS 15066 hand region (Ks = 75 N/mm, clamped: a hand lying on
the bench), the size of an adult hand (HAND: half extents 0.045 m across the palm, 0.015 m thick,
0.095 m long), lying flat on the place spot: centred under the place waypoint, its thin axis
vertical, fingers along the world y axis, its top HAND_TOPS below the flange's height at the place
waypoint. The arm comes down onto the back of the hand as it places the part, and keeps pressing
until the freeze: the pick-and-place cell's pinch. Of HAND_TOPS, from the highest, the first at
which the arm's collision geoms touch the hand during the descent to place (along the desired
motion) and both cases are valid runs (vphri_mj/analysis/validity.py's rules, scripts/measure_validity.py;
docs/design-notes.md, "Valid runs only: drive limits and the presets"), judged without the robot's
safety system (the rated-speed rule over the whole run, as the presets were designed: a placement that
needs no stop to be valid). The first touch along the desired motion is printed and written into the
preset's comments. The presets written run the safety system (`[safety] enabled = true`, the factory
limits, Category 0: docs/design-notes.md, "The shipped presets: which run the safety system").

Why not the transfer (the presets before the validity rules): a hand standing across the transfer, hit
head-on at its full speed, gives no valid case B run on any of the five robots at any placement of
the grid tried (radially -0.4..0.2 reach, 0..0.5 reach up), at speed scalings 0.1-0.5, with or
without the rotor's speed limit (joint.rotor_speed_limit) or tissue damping: the hit spins a wrist
link, which in case B keeps almost no inertia (its motor's is behind the virtual spring), to 1.2-31x
its rated speed. On the place spot the arm arrives slowly (the end of a sixth-order descent).

Timing: speed_scale SPEED_SCALE of the robot's joint speed and acceleration limits (robots/registry.py), a
DWELL at each waypoint (a gripper closing or opening), the paper's sixth-order polynomial per
segment. Case A and B as the <robot>-A/-B presets: every other value is paper-B's (detection,
sensors, dt); Kmax by the paper's rule along this task (vphri_mj.robots.derive.paper_kmax on the peak load
of the task's desired motion), the PD gains the UR3's (paper-B) on the UR3 and derived at home
(vphri_mj.robots.derive.pd_gains) elsewhere, written out.

    python scripts/design_pick_place.py ur3           # print the task, the hand and its first touch
    python scripts/design_pick_place.py --write       # write vphri_mj/presets/<robot>-pick-place-{A,B}.toml

Every motion is computed on the resolved scenario (scenario.resolve: the task's IK and segment times), as
the simulation runs it. tests/test_design_pick_place.py checks that the script still writes the shipped
presets.
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
from pathlib import Path

import mujoco
import numpy as np

from vphri_mj.core.outputs import atomic_write_text
from vphri_mj.robots.assets import load_model
from vphri_mj.robots.derive import UR3_DEFAULTS, paper_kmax, peak_load
from vphri_mj.robots.kinematics import Kinematics
from vphri_mj.robots.motion import flange_path, path, reference, segments
from vphri_mj.robots.registry import robot
from vphri_mj.run.walls import arm_collision_geoms, place_wall
from vphri_mj.scenario import config as C
from vphri_mj.scenario import parts
from vphri_mj.scenario.resolve import resolve
from vphri_mj.sim.joint import case_armature

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the sibling script measure_validity.py
import measure_validity

PRESETS = Path(__file__).resolve().parent.parent / "vphri_mj" / "presets"
ROBOTS = ("ur3", "ur3e", "ur5e", "ur10e", "panda")
UR_HOME = (1.2, -1.2, 1.4, -0.2 - math.pi / 2, -1.5708, 0.0)  # paper-B's q0, wrist 1 turned for the tool down
HOMES = {"panda": (0.0, 0.0, 0.0, -2.0, 0.0, 2.0, 0.785)}  # scripts/design_robot_wall.py's POSES
PICK_TURN, PLACE_TURN = 0.3, 1.5  # [rad] about the base axis from home's azimuth
DESCENT = 0.2  # [reach]: the UR3's 0.1 m from the transfer height down to pick and place
HAND = (0.045, 0.015, 0.095)  # half extents [m]: across the palm, its thickness, its length
SPEED_SCALE = 0.5  # of the joint speed and acceleration limits
DWELL = 0.25  # [s] at each waypoint
PLACE = 4  # the segment above place -> place (0: home -> above pick)
#: The hand's top below the flange's height at the place waypoint [m], tried from the highest: the
#: arm's wrist geoms reach 1-3 cm below the flange, so the lowest ones press into the hand only at the
#: end of the descent (at 5 mm steps, the resolution the UR5e's and UR10e's case B needed: 1.00x
#: rated at 2 cm, 0.69x and 0.81x at 3 cm).
HAND_TOPS = (0.0, -0.005, -0.01, -0.015, -0.02, -0.025, -0.03)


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


def scenario(name: str, case: str = "A", wall: parts.WallConfig | None = None, **joint) -> C.ScenarioConfig:
    """The task's scenario, resolved (scenario.resolve: the task's IK and segment times solved, the robot's
    armature and the derived gains written in), which robots.motion's path, segments and flange_path need.
    Without the robot's safety system: the hand's placement is judged without it (place_hand)."""
    return resolve(C.ScenarioConfig(
        name=f"{name}-pick-place-{case}", case=case, timestep=0.001, task=task(name),
        robot=C.RobotConfig(model=name), joint=C.JointConfig(law="paper", **joint),
        controller=C.ControllerConfig(kp=UR3_DEFAULTS["controller.kp"], kd=UR3_DEFAULTS["controller.kd"])
        if name == "ur3" else C.ControllerConfig(),
        wall=wall or parts.WallConfig(enabled=False),
        detection=C.DetectionConfig(threshold=0.2, mapping="abs", reaction="freeze", release_hold=0.2),
        sensors=C.SensorConfig(resolution=2.3968e-05))).config


def hand(name: str, top: float) -> parts.WallConfig:
    """The hand box lying flat on the place spot, its top `top` [m] from the flange's height there."""
    place = waypoints(name)[PLACE]
    return parts.WallConfig(pos=(place[0], place[1], round(place[2] + top - HAND[1], 4)),
                        euler=(round(math.pi / 2, 4), 0.0, 0.0), size=HAND, contact_model="eq13",
                        body_region="hand", damping=0.0)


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


def valid(cfg: C.ScenarioConfig) -> tuple[bool, dict]:
    """Whether a run of cfg is valid (summary.json's `valid` where vphri_mj/analysis/validity.py gives it, else
    scripts/measure_validity.py's reading of the same rules), and the measured numbers."""
    m = measure_validity.measure(cfg)
    if "diverged" in m:
        return False, m
    return (m["lead_valid"] if m["lead_valid"] is not None else not m["reasons"]), m


def place_hand(name: str, k: tuple[float, ...]) -> tuple[parts.WallConfig, tuple[float, float, str, float]]:
    """The hand on the place spot (``hand``) at the highest of HAND_TOPS that the arm touches during
    the descent to place (along the desired motion) and at which both cases are valid runs. Returns
    the wall and (first touch [s], the gap's closing speed there [m/s], the body, the top [m])."""
    seg = segments(scenario(name))
    window = (seg.starts[PLACE], seg.starts[PLACE] + seg.durations[PLACE])
    for top in HAND_TOPS:
        wall = hand(name, top)
        touch = first_touch(scenario(name, wall=wall))
        if not window[0] <= touch[0] <= window[1]:
            print(f"  {name}: hand top {top} m: no touch during the descent to place")
            continue
        results = [valid(scenario(name, case, wall, kmax=k)) for case in ("A", "B")]
        for case, (_, m) in zip("AB", results, strict=True):
            print(f"  {name}: hand top {top} m, case {case}: {measure_validity.line(m)}")
        if all(ok for ok, _ in results):
            return wall, (*touch, top)
    raise SystemExit(f"{name}: no hand top of HAND_TOPS is touched on the descent and valid in both cases")


def kmax(cfg: C.ScenarioConfig) -> tuple[float, ...]:
    """The paper's Kmax rule along the task (robots.derive.paper_kmax), as the <robot>-B presets derive it."""
    r = robot(cfg.robot.model)
    link = case_armature(cfg.robot.armature, True, cfg.robot.link_armature)
    rule = paper_kmax(peak_load(r, path(cfg), link), r.torque_limit, cfg.detection.threshold, cfg.joint.d_low)
    return tuple(float(max(k, lo)) for k, lo in zip(rule["kmax"], cfg.joint.kmin, strict=True))


def _vec(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _rows(rows) -> str:
    return "[\n" + "".join(f"    {_vec(row)},\n" for row in rows) + "]"


def preset_toml(name: str, case: str, wall: parts.WallConfig, touch: tuple[float, float, str, float],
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
        "# A hand (ISO/TS 15066 hand region, clamped) lies on the place spot: the arm comes down onto it.",
        "# Written by scripts/design_pick_place.py --write (do not edit by hand: change the script and rerun);",
        "# docs/design-notes.md, \"Tasks\".",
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
        "# Kmax [Nm/rad]: the paper's rule along this task (vphri_mj.robots.derive.paper_kmax), written out.",
        f"kmax = {_vec(k)}",
        "d_low = 0.0873     # [rad], Eq. 11 (5 degrees)",
        "d_high = 0.5236    # [rad], Eq. 11 (30 degrees)",
        "",
        "[controller]",
        *(["# paper-B's gains (the UR3)."] if name == "ur3" else
          ["# Derived: a critically damped 40 rad/s mode on each joint's inertia at home "
           "(vphri_mj.robots.derive.pd_gains)."]),
        f"kp = {_vec(ct.kp)}   # [Nm/rad]",
        f"kd = {_vec(ct.kd)}   # [Nm s/rad]",
        "feedforward = true",
        "",
        "[wall]",
        *(f"# {line}" for line in textwrap.wrap(
            f"Placed by scripts/design_pick_place.py: a hand {2 * HAND[0]:.3f} x {2 * HAND[1]:.3f} x {2 * HAND[2]:.3f} "
            f"m lying flat on the place spot, its top {abs(touch[3]) * 1000:.0f} mm below the flange's height at the "
            f"place waypoint: the highest of the script's HAND_TOPS at which both cases are valid runs (a hand "
            f"across the transfer gives no valid case B: docs/design-notes.md, \"Valid runs only: drive limits and the "
            f"presets\"). The {touch[2]} first touches it at t = {touch[0]:.3f} s along the desired motion, the gap "
            f"closing at {touch[1]:.3f} m/s.", 100)),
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
        "[safety]",
        "enabled = true  # the robot's safety system: its factory limits (vphri_mj/robots/safety.py), Category 0",
        "stop_category = 0",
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
              f"{free.task.end:.3f} s; hand at {wall.pos} (top {touch[3]} m); first touch at {touch[0]:.3f} s, "
              f"gap closing at {touch[1]:.3f} m/s, {touch[2]}; kmax {k}")
        if args.write:
            for case in ("A", "B"):
                out = PRESETS / f"{name}-pick-place-{case}.toml"
                atomic_write_text(out, preset_toml(name, case, wall, touch, k))
                print(f"  wrote {out}")


if __name__ == "__main__":
    main()

"""The paper's collision on any robot: place the wall by paper-B's design rule and write the presets.

paper-B's rule (scripts/design_paper_wall.py, for the UR3): the wall is a box whose contact face is
a vertical plane through the base axis (a radial plane), so the arm, turning about the base, meets
it head-on; the face spans radii [R_IN, R_OUT] from the base axis and the floor to HEIGHT; the
face's angle is bisected until the first touch of any arm collision geom, along the desired
trajectory followed kinematically (perfect tracking), is at T_CONTACT = 1.08 s of T_f = 2 s.

Here the same rule for any robot, with every length scaled by the robot's datasheet reach
(robots/registry.py) and the contact time a fraction of the motion:

    first touch   = 0.54 T_f                  (the UR3's 1.08 s of 2 s)
    R_IN, R_OUT   = 0.5 reach, 1.3 reach      (the UR3's 0.25 m, 0.65 m of 0.5 m)
    HEIGHT        = 1.2 reach                 (the UR3's 0.6 m)
    THICKNESS     = 0.2 reach                 (the UR3's 0.10 m)

For the UR3 (reach 0.5 m) these are design_paper_wall.py's numbers exactly; the UR3's presets are
not rewritten by this script.

The motion of each robot: the paper presets' motion where the robot has the UR3's kinematic
structure and joint conventions, a pose in which the flange is at the same fraction of the reach from
the base axis and at the same height, tool down, elsewhere:
  - UR3e, UR5e, UR10e: paper-B's q0 and qf exactly (a 1.0 rad base turn with a 0.4 rad wrist-1
    rotation in T_f = 2 s; flange at 0.72-0.84 reach from the base axis, 0.42-0.53 reach high, against
    the UR3's 0.83 and 0.55), read from the paper-B preset;
  - Panda: q0 = POSES["panda"] (flange at 0.65 reach, 0.53 reach high, tool down: q6 = q2 - q4), a
    1.0 rad turn of joint 1 alone (the UR wrist-1 rotation has no counterpart that keeps the tool
    down). The model's home keyframe has the flange at 0.36 reach, inside R_IN; a pose with the
    flange at the UR3's 0.82 reach (q2 = 0.5, q4 = -1.3) raises the elbow across the wall's inner
    edge, which it then grazes first at about zero normal speed (not head-on).
The home keyframes of the UR e-Series were tried first: their flange is at 0.55-0.65 reach with the
forearm offset sideways, and the first touch there is the wall's inner edge grazed at about zero
normal speed (not head-on), so they are not used. Whether a motion meets the wall head-on is
measured by the run (summary impact_normal_speed_m_s; tests/test_robot_presets.py checks it).

Every other value is paper-B's (body region, damping, detection, sensors, T_f, dt) or derived by
docs/paper-notes.md, "Other robots: derived parameters" (vphri_mj.robots.derive.derived), written out in
the preset so that it can be reviewed.

    python scripts/design_robot_wall.py ur5e            # print the wall and its first touch
    python scripts/design_robot_wall.py --write ur5e panda
        # write vphri_mj/presets/<robot>-A.toml, <robot>-B.toml, <robot>-B-physical.toml
"""

from __future__ import annotations

import argparse
import math
import textwrap
from pathlib import Path

import mujoco
import numpy as np

import vphri_mj
from vphri_mj.core.outputs import atomic_write_text
from vphri_mj.robots.registry import robot
from vphri_mj.run.walls import arm_collision_geoms, place_wall
from vphri_mj.scenario import config as C
from vphri_mj.scenario import parts
from vphri_mj.scenario.toml import load_scenario
from vphri_mj.sim.trajectory import PolynomialTrajectory

PRESETS = Path(__file__).resolve().parent.parent / "vphri_mj" / "presets"
CONTACT_FRACTION = 0.54  # first touch at 0.54 T_f: paper-B's 1.08 s of 2 s (paper Fig. 6)
R_IN, R_OUT, HEIGHT, THICKNESS = 0.5, 1.3, 1.2, 0.2  # in units of the reach: the UR3's 0.25, 0.65, 0.6, 0.1 m
TURN = 1.0  # [rad], the paper presets' base-joint turn
T_FINAL = 2.0  # [s]
#: T_f lengthened where the paper's 2 s gives no valid case B run (docs/design-notes.md, "Valid runs only:
#: drive limits and the presets"): at 2 s the hit rattles the UR5e's and UR10e's wrist 2, whose link
#: keeps almost no inertia in case B, up to 1.53x and 1.48x its rated 180 deg/s (the UR3's wrists are
#: rated 360 deg/s); the rattle scales with the approach speed, and 3 s still gives 1.13x on the UR5e,
#: 4 s 0.87x and 0.62x. The same T_f for the robot's A, B and B-physical, so the three compare one motion.
T_FINALS = {"ur5e": 4.0, "ur10e": 4.0}
#: Start poses other than the model's home keyframe, and why (module docstring).
POSES = {"panda": (0.0, 0.0, 0.0, -2.0, 0.0, 2.0, 0.785)}
ROBOTS = ("ur3e", "ur5e", "ur10e", "panda")
#: paper-B's wall contact and detection (its TOML says where they come from).
BODY_REGION, DAMPING = "abdomen", 80.0


def t_final(name: str) -> float:
    """The motion's duration T_f [s] on robot `name` (T_FINALS, else the paper's)."""
    return T_FINALS.get(name, T_FINAL)


def scenario(name: str, case: str = "B", wall: parts.WallConfig | None = None) -> C.ScenarioConfig:
    """The robot's collision scenario (every per-joint value derived), with `wall` (none: disabled)."""
    if name in POSES:
        q0 = POSES[name]
        qf = (q0[0] + TURN,) + tuple(q0[1:])
    else:  # the UR3's kinematic structure and conventions: the paper's motion
        paper = load_scenario("paper-B").trajectory
        q0, qf = paper.q0, paper.qf
    return C.ScenarioConfig(
        name=f"{name}-{case}", case=case, duration=t_final(name), timestep=0.001,
        trajectory=C.TrajectoryConfig(q0=tuple(q0), qf=qf, t_final=t_final(name), order=6),
        robot=C.RobotConfig(model=name), joint=C.JointConfig(law="paper"),
        wall=wall or parts.WallConfig(enabled=False),
        detection=C.DetectionConfig(threshold=0.2, mapping="abs", reaction="freeze", release_hold=0.2),
        sensors=C.SensorConfig(resolution=2.3968e-05))


def wall_at(angle: float, cfg: C.ScenarioConfig, reach: float) -> parts.WallConfig:
    """The wall whose contact face is the radial plane at `angle` [rad], the box behind it."""
    r_in, r_out, height, thick = R_IN * reach, R_OUT * reach, HEIGHT * reach, THICKNESS * reach
    face = np.array([math.cos(angle), math.sin(angle)])
    # The box lies on the far side of the face, seen from the approaching arm (turning with +q1 sign).
    sign = 1.0 if cfg.trajectory.qf[0] > cfg.trajectory.q0[0] else -1.0
    normal_in = sign * np.array([-math.sin(angle), math.cos(angle)])
    centre = 0.5 * (r_in + r_out) * face + 0.5 * thick * normal_in
    return parts.WallConfig(pos=(float(centre[0]), float(centre[1]), height / 2), euler=(0.0, 0.0, float(angle)),
                        size=(0.5 * (r_out - r_in), thick / 2, height / 2), contact_model="eq13",
                        body_region=BODY_REGION, damping=DAMPING)


class Kinematics:
    """The robot's model posed along cfg's desired trajectory (perfect tracking)."""

    def __init__(self, cfg: C.ScenarioConfig):
        self.model = vphri_mj.load_model(cfg.model)
        self.data = mujoco.MjData(self.model)
        self.adr = [self.model.jnt_qposadr[vphri_mj.object_id(self.model, "joint", j)] for j in cfg.robot.joints]
        self.site = vphri_mj.object_id(self.model, "site", cfg.robot.flange_site)
        tr = cfg.trajectory
        self.traj = PolynomialTrajectory(tr.q0, tr.qf, tr.t_final, tr.order)
        self.n = len(self.adr)

    def pose(self, t: float) -> None:
        q, qd, qdd = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        self.traj.evaluate(t, q, qd, qdd)
        self.data.qpos[self.adr] = q
        mujoco.mj_kinematics(self.model, self.data)

    def flange_angle(self, t: float) -> float:
        self.pose(t)
        p = self.data.site_xpos[self.site]
        return math.atan2(p[1], p[0])


def first_touch(cfg: C.ScenarioConfig, wall_cfg: parts.WallConfig, dt: float = 1e-4) -> float:
    """The first time along the desired trajectory at which an arm collision geom touches the wall."""
    kin = Kinematics(cfg)
    geom = place_wall(kin.model, kin.data, wall_cfg)
    geoms = arm_collision_geoms(kin.model, geom)
    fromto = np.zeros(6)
    for t in np.arange(0.0, cfg.trajectory.t_final, dt):
        kin.pose(t)
        if min(mujoco.mj_geomDistance(kin.model, kin.data, g, geom, 0.1, fromto) for g in geoms) <= 0.0:
            return float(t)
    return math.inf


def design_wall(cfg: C.ScenarioConfig, reach: float) -> parts.WallConfig:
    """The wall whose first touch along cfg's desired trajectory is at CONTACT_FRACTION T_f."""
    t_contact = CONTACT_FRACTION * cfg.trajectory.t_final
    kin = Kinematics(cfg)
    # Bracket: the angles the flange reaches 0.1 T_f before and 0.2 T_f after the contact time.
    lo = kin.flange_angle(t_contact - 0.1 * cfg.trajectory.t_final)
    hi = kin.flange_angle(t_contact + 0.2 * cfg.trajectory.t_final)
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if first_touch(cfg, wall_at(mid, cfg, reach), dt=5e-4) < t_contact:
            lo = mid
        else:
            hi = mid
    return wall_at(0.5 * (lo + hi), cfg, reach)


def _vec(values) -> str:
    """A TOML array of floats, each as Python writes it (the shortest decimal that reads back the same)."""
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


CASE_TEXT = {
    "A": ("case A: rigid joints (motor inertia on the joints, Eq. 2), feedforward + PD on the joints, the "
          "Eq. 16-19 time freeze. [joint] is unused in case A.", "rigid {R}, feedforward + PD on the joints, "
          "time freeze"),
    "B": ("case B: feedforward + PD on the virtual rotor, the Eq. 11 variable-stiffness virtual joint, the "
          "Eq. 16-19 time freeze.", "rigid {R} + virtual variable-stiffness joint (Eq. 8-11), time freeze"),
    "B-physical": ("case B-physical: the virtual joint with the motor inertia left on the link.",
                   "the virtual joint with the motor inertia left on the link (a real geared {R})"),
}


def preset_toml(name: str, case: str, wall: parts.WallConfig, touch: float) -> str:
    """The preset TOML of robot `name`, case `case`, with the designed wall; every value's source in a comment."""
    cfg = scenario(name, case, wall)
    r = robot(name)
    tr, j, ct, rb = cfg.trajectory, cfg.joint, cfg.controller, cfg.robot
    head, desc = CASE_TEXT[case]
    motion = (f"# A {TURN} rad turn of joint 1 in T_f from POSES of scripts/design_robot_wall.py" if name in POSES
              else "# paper-B's motion exactly (the UR3's joint conventions): a 1.0 rad base turn, 0.4 rad on wrist 1")
    kin = Kinematics(cfg)
    kin.pose(0.0)
    p = kin.data.site_xpos[kin.site]
    lines = [
        f"# The paper's collision scenario (Diab et al. 2020, §6-7) on the {r.description},",
        *(f"# {line}" for line in textwrap.wrap(head, 100)),
        "# Written by scripts/design_robot_wall.py --write (do not edit by hand: change the script and rerun);",
        "# every value as in paper-A/B/B-physical unless said here. docs/paper-notes.md, \"Other robots: the",
        "# paper's collision\".",
        f'name = "{name}-{case}"',
        f'description = "Paper scenario on the {name}, case {case}: {desc.format(R=name)}; no robot safety system '
        '(the paper\'s idealised arm)"',
        f'case = "{case}"',
        ("duration = 2.0     # [s], the paper's plots end at T_f = 2 s" if tr.t_final == T_FINAL else
         f"duration = {tr.t_final}     # [s], T_f"),
        "timestep = 0.001   # [s], physics and control period",
        "",
        "[trajectory]",
        motion,
        f"# (the script's docstring); tool down, flange {math.hypot(p[0], p[1]):.3f} m from the base axis "
        f"({math.hypot(p[0], p[1]) / r.reach_m:.2f} reach), {p[2]:.3f} m high.",
        f"q0 = {_vec(tr.q0)}",
        f"qf = {_vec(tr.qf)}",
        *(["t_final = 2.0      # T_f [s] (paper §6)"] if tr.t_final == T_FINAL else
          ["# T_f [s]: the paper's 2 s lengthened (scripts/design_robot_wall.py, T_FINALS): at 2 s the hit spins",
           "# wrist 2 past its rated speed in case B (docs/design-notes.md, \"Valid runs only\").",
           f"t_final = {tr.t_final}"]),
        "order = 6          # the paper's sixth-order polynomial",
        "",
        "[robot]",
        f'model = "{name}"',
        f"armature = {_vec(rb.armature)}   # the model's joint armature (derived rule; models/{name}/README.md)",
        f"link_armature = {_vec(rb.link_armature)}    # case B moves it all behind the spring (Eq. 8-9)",
        "",
        "[joint]",
        'law = "paper"',
        f"kmin = {_vec(j.kmin)}  # [Nm/rad], the paper's Fig. 3",
        "# Kmax [Nm/rad]: derived (docs/paper-notes.md, \"Other robots: derived parameters\": the Kmax rule of",
        "# paper-B along this trajectory, vphri_mj.robots.derive.paper_kmax), written out.",
        f"kmax = {_vec(j.kmax)}",
        "d_low = 0.0873     # [rad], Eq. 11 (5 degrees)",
        "d_high = 0.5236    # [rad], Eq. 11 (30 degrees)",
        "",
        "[controller]",
        "# Derived: a critically damped 40 rad/s mode on each joint's inertia at q0 (vphri_mj.robots.derive.pd_gains).",
        f"kp = {_vec(ct.kp)}   # [Nm/rad]",
        f"kd = {_vec(ct.kd)}   # [Nm s/rad]",
        "feedforward = true",
        "",
        "[wall]",
        f"# Placed by scripts/design_robot_wall.py (paper-B's rule, lengths scaled by the reach {r.reach_m} m):",
        f"# a radial face from {R_IN * r.reach_m:.3f} to {R_OUT * r.reach_m:.3f} m off the base axis, "
        f"{HEIGHT * r.reach_m:.3f} m high,",
        f"# the arm meets head-on at t = {touch:.3f} s along the desired trajectory ({CONTACT_FRACTION} T_f).",
        f"pos = [{wall.pos[0]:.4f}, {wall.pos[1]:.4f}, {wall.pos[2]:.4f}]",
        f"euler = [0.0, 0.0, {wall.euler[2]:.4f}]",
        f"size = [{wall.size[0]:.4f}, {wall.size[1]:.4f}, {wall.size[2]:.4f}]",
        'contact_model = "eq13"',
        f'body_region = "{BODY_REGION}"   # as paper-B: ISO/TS 15066 Annex A, Ks = 10 N/mm, limits 110 / 220 N',
        f"damping = {DAMPING}        # D [N s/m], as paper-B (not rescaled to this arm's effective mass)",
        "",
        "[detection]",
        "threshold = 0.2       # Eq. 17 (x tau_max of each joint: the model's actuator force range)",
        'mapping = "abs"       # g = |tau_ext_est| / tau_max (Eq. 18 reading, docs/paper-notes.md)',
        'reaction = "freeze"   # t_i1 stays at the first detection (paper §5)',
        "release_hold = 0.2",
        "",
        "[sensors]",
        "resolution = 2.3968e-05   # [rad]: an 18-bit encoder, 2 pi / 2^18 (as paper-B)",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robots", nargs="*", default=list(ROBOTS))
    ap.add_argument("--write", action="store_true", help="write the robots' -A, -B, -B-physical presets")
    args = ap.parse_args()
    for name in args.robots:
        if name == "ur3":
            raise SystemExit("the UR3's paper presets are design_paper_wall.py's; this script does not rewrite them")
        cfg = scenario(name)
        wall = design_wall(cfg, robot(name).reach_m)
        touch = first_touch(cfg, wall)
        print(f"{name}: first touch at {touch:.4f} s; pos {wall.pos}, yaw {wall.euler[2]:.4f}, size {wall.size}")
        if args.write:
            for case in ("A", "B", "B-physical"):
                path = PRESETS / f"{name}-{case}.toml"
                atomic_write_text(path, preset_toml(name, case, wall, touch))
                print(f"  wrote {path}")


if __name__ == "__main__":
    main()

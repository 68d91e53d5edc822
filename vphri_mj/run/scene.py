"""The human body parts in the model: each a box, clamped to a rigid support or a free mass that moves.

A scenario's body parts (``ScenarioConfig.body_parts``: the [wall] and the [[body]] tables) become
bodies of the MuJoCo model, built on the scene's MjSpec before it is compiled:

- clamped (ISO/TS 15066's quasi-static case, today's wall): a mocap body, static, placed from
  Python; the tissue spring-damper of Eq. 13 acts between the arm and this fixed surface.
- transient (the standard's transient case): a free mass m_H on three slide joints along the world
  axes (no rotation: the standard's body model is a translating effective mass), the box turned on
  the geom. The tissue's Eq. 13 force acts on the arm and, opposite, on the part, which the contact
  pushes away. Before contact a weak spring to the rest of the body holds it in place: each slide
  joint has stiffness m_H (2 pi f_h)^2 and damping 2 zeta m_H (2 pi f_h) (``hold_frequency`` f_h,
  default 1 Hz, and ``hold_damping_ratio`` zeta, default 1: critically damped), and gravity
  compensation (the rest of the body carries its weight). Why 1 Hz: the holding must not take part
  in the contact, whose half period pi sqrt(mu / k) is 8-45 ms on the UR3 (11-60 Hz); the hold is
  3.2e-4 (hand) to 6e-2 (chest) of the tissue's stiffness and the part moves millimetres during
  the contact (docs/standard-notes.md, "Body parts"), so there the part is nearly the free mass of the
  standard's two-body model: the hold's spring carries 1e-4 of the impact peak, its damper 3-4 % for
  the hand (2 w_h sqrt(mu / k)) and up to 15 % for the chest. After the contact the part returns to its
  pose in about a second rather than drifting away.

The part's body is named "wall" for the [wall] section (the scene's own body, so scene files and
their contact sensor keep working; a scene without one gets it added, a mocap box as in the bundled scenes)
and ``body_<name>`` for a [[body]] table. With the Eq. 13 law the
arm's contact with them never enters MuJoCo's constraint solver (no arm geom shares their collision
bit, PART_BIT); the loop's contact code (sim/contact.py) computes it with MuJoCo's collision engine. The parts
do collide with each other through the solver: a part pushed into another stops there.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..core.errors import ConfigError
from ..robots import models
from ..robots.assets import model_path
from ..robots.program.task import flange_point
from ..robots.registry import robot
from ..robots.task import task_payload, task_payloads
from ..scenario.config import ScenarioConfig
from ..scenario.parts import WALL_NAME, WallConfig
from ..scenario.resolve import ResolvedScenario, resolve
from ..sim.dynamics import small_pictures
from ..sim.naming import joint_qpos, object_id

#: The colour of a body part in the renderings (the scene's wall class: skin-like, translucent).
RGBA = (0.85, 0.55, 0.45, 0.55)
#: The collision bit the body parts share (contype and conaffinity): a transient part pushed into
#: another part stops there (MuJoCo's soft contact, the rest of the body pressing back) instead of
#: passing through it; no robot, floor or scene geom of the bundled models uses this bit, so the
#: arm's contact stays the loop's Eq. 13 code alone.
PART_BIT = 1 << 20


def body_name(name: str) -> str:
    """The model body of a body part: "wall" for the [wall] section, body_<name> for a [[body]] table."""
    return WALL_NAME if name == WALL_NAME else f"body_{name}"


def euler_to_quat(euler) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.asarray(euler, float), "xyz")
    return quat


def needs_spec(cfg: ScenarioConfig) -> bool:
    """Whether the scene must be edited before compiling: a [[body]] table or a transient [wall] (a scene
    without a wall body: build_model sees it)."""
    return bool(cfg.bodies) or (cfg.wall.enabled and cfg.wall.transient) or task_payload(cfg.task)[0] > 0.0


#: The [wall]'s box where a scene has no body "wall": the bundled scenes' wall class (models/ur3/scene.xml:
#: a box, MuJoCo's soft-contact parameters that only contact_model = "native" reads, the parts' colour).
WALL_GEOM = {"type": mujoco.mjtGeom.mjGEOM_BOX, "contype": 0, "conaffinity": 1, "condim": 1,
             "solref": [-75000.0, -50.0], "solimp": [0.95, 0.95, 0.001, 0.5, 2.0], "rgba": list(RGBA), "group": 1,
             "friction": [0.5, 0.005, 0.0001]}


def _add_wall(spec: mujoco.MjSpec, part: WallConfig, path) -> None:
    """The [wall] added to a scene that has no body "wall" (a user's MJCF needs none): a mocap box, as in the
    bundled scenes; a body "wall" without a geom is the file's mistake, named with what to write."""
    wall = spec.body(WALL_NAME)
    if wall is None:
        body = spec.worldbody.add_body(name=WALL_NAME, mocap=True, pos=list(part.pos),
                                       quat=list(euler_to_quat(part.euler)))
        body.add_geom(name=WALL_NAME, size=list(part.size), **WALL_GEOM)
    elif not wall.geoms or spec.geom(WALL_NAME) is None:
        raise ConfigError(f"model: {path} has a body 'wall' but no geom named 'wall' in it, which the [wall] "
                          "section places; delete the body (vphri then adds the wall itself) or give it "
                          '<geom name="wall" type="box" size="0.2 0.05 0.3"/>')


def _make_transient(body, part: WallConfig, geom) -> None:
    """Turn a spec body into a free mass m_H on three world-axis slide joints with the holding spring."""
    k, c = part.hold_gains
    body.mocap = False
    body.pos = list(part.pos)
    body.quat = [1.0, 0.0, 0.0, 0.0]
    body.gravcomp = 1.0
    geom.quat = list(euler_to_quat(part.euler))
    geom.mass = part.m_h
    prefix = body.name
    for axis, name in ((1, 0, 0), "x"), ((0, 1, 0), "y"), ((0, 0, 1), "z"):
        body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(axis), name=f"{prefix}_{name}",
                       stiffness=[k, 0.0, 0.0], damping=[c, 0.0, 0.0], armature=0.0)


#: The body that carries a program's payload (set_payload) on the flange.
PAYLOAD_BODY = "vphri_payload"


def add_payload(spec: mujoco.MjSpec, cfg: ScenarioConfig) -> None:
    """The payload a task's program sets as a point mass fixed to the flange at its centre of gravity: the plant
    carries it, and so does the controller's inverse dynamics (its contact-free copy of this model). Compiled with
    the heaviest set_payload (robots.task.task_payload); in a run its mass and place follow the program's
    set_payload lines in time (``payload_schedule``, sim.payload)."""
    mass, cog = task_payload(cfg.task)
    if mass <= 0.0:
        return
    body, pos = flange_point(robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site), cog)
    load = spec.body(body).add_body(name=PAYLOAD_BODY, pos=[float(v) for v in pos])
    load.mass, load.inertia, load.explicitinertial = float(mass), [1e-6, 1e-6, 1e-6], True
    load.ipos, load.iquat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]  # the mass at the body's origin (MjSpec's default
    # inertial frame is not it: a body added at pos p had its centre of mass at 2 p)


def add_parts(spec: mujoco.MjSpec, cfg: ScenarioConfig, path=None) -> None:
    """Edit the scene's spec: the [wall] added where the scene has none, and made transient if it is; a body
    per [[body]] table."""
    if cfg.wall.enabled:
        _add_wall(spec, cfg.wall, path or cfg.model)
    if cfg.wall.enabled and cfg.wall.transient:
        wall = spec.body(WALL_NAME)
        _make_transient(wall, cfg.wall, spec.geom(WALL_NAME))
    for part in cfg.bodies:
        if not part.enabled:
            continue
        name = body_name(part.name)
        if spec.body(name) is not None:
            raise ConfigError(f"body.{part.name}.name: the model already has a body {name!r}")
        body = spec.worldbody.add_body(name=name, pos=list(part.pos), quat=list(euler_to_quat(part.euler)),
                                       mocap=not part.transient)
        geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(part.size), contype=0,
                             conaffinity=0, rgba=list(RGBA), group=1, mass=1.0)
        if part.transient:
            _make_transient(body, part, geom)


def place(model: mujoco.MjModel, data: mujoco.MjData, name: str, part: WallConfig) -> int:
    """Place, size and (if disabled) hide one body part in the compiled model; its geom id.

    A clamped part is a mocap body: its pose in the model too, so mj_resetData keeps it. A transient
    part's pose was set in the spec (its slide joints start at 0: the rest pose)."""
    body = object_id(model, "body", body_name(name))
    geom = object_id(model, "geom", body_name(name))
    if not part.transient or not part.enabled:
        mocap = model.body_mocapid[body]
        if mocap < 0:
            raise ConfigError(f"model: the body {body_name(name)!r} must be a mocap body (static, movable from "
                              "Python)")
        model.body_pos[body] = part.pos
        model.body_quat[body] = euler_to_quat(part.euler)
        data.mocap_pos[mocap] = part.pos
        data.mocap_quat[mocap] = model.body_quat[body]
    model.geom_size[geom] = part.size
    model.geom_rbound[geom] = float(np.linalg.norm(part.size))
    native = part.enabled and part.contact_model == "native"
    model.geom_conaffinity[geom] = (1 if native else 0) | (PART_BIT if part.enabled else 0)
    model.geom_contype[geom] = PART_BIT if part.enabled else 0
    # MuJoCo's broad phase filters by the bits of the body too (the OR of its geoms', set at compile).
    b = int(model.geom_bodyid[geom])
    model.body_contype[b] = np.bitwise_or.reduce(model.geom_contype[model.geom_bodyid == b])
    model.body_conaffinity[b] = np.bitwise_or.reduce(model.geom_conaffinity[model.geom_bodyid == b])
    if not part.enabled:
        model.geom_rgba[geom, 3] = 0.0
    return geom


def part_dofs(model: mujoco.MjModel, name: str) -> np.ndarray:
    """The dofs of a body part's slide joints (empty for a clamped part)."""
    body = object_id(model, "body", body_name(name))
    start, count = int(model.body_dofadr[body]), int(model.body_dofnum[body])
    return np.arange(start, start + count, dtype=np.int64) if start >= 0 else np.zeros(0, np.int64)


def build_model(cfg: ScenarioConfig, path, pictures: bool = True) -> mujoco.MjModel:
    """The scene of `path` with the scenario's body parts added, the [wall] too where the scene has none (an
    unedited scene is loaded as it is). pictures=False: for a run, never drawn: an edited scene's builtin
    textures made small (sim.dynamics.small_pictures: the same physics, compiled in a fraction of the time)."""
    if not needs_spec(cfg):
        model = models.scene(model_path(cfg.model))  # compiled once per process (robots/models.py)
        if not cfg.wall.enabled or _has_wall(model):
            return model
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:
        raise ConfigError(f"model: {path} could not be loaded: {exc}") from None
    add_parts(spec, cfg, path)
    add_payload(spec, cfg)
    if not pictures:
        small_pictures(spec)
    try:
        return spec.compile()
    except Exception as exc:
        raise ConfigError(f"body: the scene with the body parts does not compile: {exc}") from None


def place_all(model: mujoco.MjModel, data: mujoco.MjData, cfg: ScenarioConfig) -> dict[str, int]:
    """Place every body part (and the [wall] when disabled: hidden, out of every contact); {name: geom}."""
    geoms = {}
    if cfg.wall.enabled or _has_wall(model):
        geoms[WALL_NAME] = place(model, data, WALL_NAME, cfg.wall)
    for b in cfg.bodies:
        if b.enabled:
            geoms[b.name] = place(model, data, b.name, b)
    if not cfg.wall.enabled:
        geoms.pop(WALL_NAME, None)
    return geoms


def _has_wall(model: mujoco.MjModel) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, WALL_NAME) >= 0 and \
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, WALL_NAME) >= 0


def replay(model: mujoco.MjModel, data: mujoco.MjData, cfg: ScenarioConfig, rec, k: int) -> None:
    """Move each transient part of a replayed scene to where the recording has it at step k (its slide
    joints: the recorded centre minus the rest pose); clamped parts stay where they are."""
    for name, part in cfg.body_parts:
        if not part.transient:
            continue
        dofs = part_dofs(model, name)
        body = object_id(model, "body", body_name(name))
        adr = model.jnt_qposadr[model.body_jntadr[body]]
        offset = rec[f"{name}_position"][k] - np.asarray(part.pos)
        data.qpos[adr:adr + dofs.size] = offset[:dofs.size]








def scenario_model(scenario: ScenarioConfig | ResolvedScenario) -> tuple[mujoco.MjModel, mujoco.MjData, np.ndarray]:
    """The scenario's MuJoCo model and data at its start, without building a simulation: the body
    parts added, placed and sized (the [wall] hidden if disabled) as the config says, the arm at
    ``trajectory.q0``, the kinematics computed. Returns (model, data, qpos indices of the joints), for
    rendering."""
    cfg = resolve(scenario).config
    model = build_model(cfg, model_path(cfg.model))
    model.opt.timestep = cfg.timestep
    data = mujoco.MjData(model)
    place_all(model, data, cfg)  # the model's body pose too, so mj_resetData keeps it
    mujoco.mj_resetData(model, data)
    qpos_idx = joint_qpos(model, cfg.robot.joints)
    data.qpos[qpos_idx] = np.asarray(cfg.trajectory.q0, float)
    mujoco.mj_forward(model, data)
    return model, data, qpos_idx


def payload_schedule(cfg: ScenarioConfig) -> tuple:
    """The program's payload in time for sim.payload: (from [s] of the task's time, m [kg], the payload body's
    position in the flange body's frame [m]) per change; () without a payload body."""
    if getattr(cfg, "task", None) is None or task_payload(cfg.task)[0] <= 0.0:
        return ()
    r = robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site)
    return tuple((t, m, flange_point(r, cog)[1]) for t, m, cog in task_payloads(cfg.task, r, cfg.timestep))

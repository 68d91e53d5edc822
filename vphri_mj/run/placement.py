"""Checks of a scenario's wall placement before it runs.

A collision scenario must start out of contact: an arm that is already inside the wall at t = 0
meets an Eq. 13 force of Ks times its depth at once (2667 N for 98 mm of the 10 N/mm abdomen), and a
wall that overlaps the robot's fixed base is not a scene a real cell can have. Both are refused
(ConfigError, exit code 2) naming the geom and the depth; ``vphri run --force`` runs such a scenario
anyway, and says so.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from ..core.errors import ConfigError
from ..scenario.parts import WALL_NAME
from .walls import moves

log = logging.getLogger(__name__)

#: How far (m) the distance query looks; only penetrations (negative distances) matter here.
_DISTMAX = 0.05
#: A body part this many times the arm's reach from its first joint is said to be out of reach: no contact
#: can happen, and a position typed in mm (1000x) is the likely cause.
FAR_OUT = 2.0


def overlaps(model: mujoco.MjModel, data: mujoco.MjData, wall_geom: int, parts: tuple[int, ...] = ()) -> list[dict]:
    """Every collision geom of the robot (moving links and its fixed base; not the world's floor nor
    the other body parts, `parts`: their geoms) that reaches into the wall at data's state: geom, body,
    whether it moves, depth [m]."""
    mujoco.mj_kinematics(model, data)
    wall_body = model.geom_bodyid[wall_geom]
    others = {int(model.geom_bodyid[g]) for g in parts}
    fromto = np.zeros(6)
    out = []
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if g == wall_geom or body in (0, wall_body) or body in others or not model.geom_contype[g]:
            continue
        depth = -mujoco.mj_geomDistance(model, data, g, wall_geom, _DISTMAX, fromto)
        if depth > 0:
            named = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
            kind = mujoco.mjtGeom(int(model.geom_type[g])).name.removeprefix("mjGEOM_").lower()
            out.append({"geom": repr(named) if named else f"#{g} ({kind})",
                        "body": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or f"body #{body}",
                        "moves": moves(model, body),
                        "depth_m": float(depth)})
    return sorted(out, key=lambda o: -o["depth_m"])


def out_of_reach(scenario, data: mujoco.MjData) -> list[tuple[str, float, float]]:
    """(part, its box's distance from the arm's first joint [m], the arm's reach [m]) of every body part farther
    than FAR_OUT x the reach (run/walls.py's bound on any arm point's distance from a joint axis): parts that
    no motion of the arm can touch (data: kinematics done)."""
    reach = float(scenario.components.wall[0].reach)
    base = data.xanchor[int(scenario.plant.model.dof_jntid[scenario.plant.dof_idx[0]])]  # the first joint's anchor
    out = []
    for part in scenario.wall.parts:
        rot = data.geom_xmat[part.geom].reshape(3, 3)
        local = np.abs(rot.T @ (base - data.geom_xpos[part.geom])) - np.asarray(part.cfg.size, float)
        dist = float(np.linalg.norm(np.maximum(local, 0.0)))
        if dist > FAR_OUT * reach:
            out.append((part.name, dist, reach))
    return out


def check(scenario) -> None:
    """Refuse a scenario whose robot starts inside one of its body parts (ConfigError naming the part, the
    geom and the depth); warn of a part no motion of the arm can reach (a position in mm?)."""
    cfg = scenario.cfg
    plant = scenario.plant
    data = mujoco.MjData(plant.model)
    data.qpos[plant.qpos_idx] = cfg.trajectory.q0
    for part in scenario.wall.parts:
        found = overlaps(plant.model, data, part.geom, tuple(p.geom for p in scenario.wall.parts))
        if not found:
            continue
        where = "wall" if part.name == WALL_NAME else f"body.{part.name}"
        what = "the wall" if part.name == WALL_NAME else f"the body part {part.name!r}"
        p = part.cfg
        problems = []
        fixed = [o for o in found if not o["moves"]]
        moving = [o for o in found if o["moves"]]
        if fixed:
            o = fixed[0]
            problems.append(f"it overlaps the robot's fixed {o['body']} (geom {o['geom']}, "
                            f"{1000 * o['depth_m']:.1f} mm deep)")
        if moving:
            o = moving[0]
            problems.append(f"the arm starts inside it: geom {o['geom']} of {o['body']} is {1000 * o['depth_m']:.1f} "
                            f"mm deep at t = 0, an Eq. 13 force of {p.ks * o['depth_m']:.0f} N at once"
                            + (f" ({len(moving) - 1} more arm geoms inside too)" if len(moving) > 1 else ""))
        raise ConfigError(f"{where}.pos: {what} at {list(p.pos)} (euler {list(p.euler)}, half size "
                          f"{list(p.size)}) cannot start this scenario: " + "; ".join(problems)
                          + ". A collision scenario starts out of contact: move it or change trajectory.q0 "
                          "(`vphri frame SCENARIO` shows the start), or pass --force to run it anyway")
    for name, dist, reach in out_of_reach(scenario, data):  # overlaps() computed the kinematics at q0
        where = "wall" if name == WALL_NAME else f"body.{name}"
        log.warning("%s.pos: the part is %.3g m from the arm's first joint, more than %g x a bound on how far any "
                    "arm point can be from a joint axis (%.2f m): no motion of the arm can touch it, and its verdict "
                    "will be \"no contact\" (positions are in m; one in mm is 1000x too far)", where, dist, FAR_OUT,
                    reach)

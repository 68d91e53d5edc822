"""Which of a scenario's body parts no motion of the arm can reach: ``vphri assess`` refuses them before it runs.

A part no motion can touch gives every segment "no contact", and an assessment of it would be a report of
nothing (a position typed in mm: ``pos = [634, 0, 300]``, 700 m from the robot). The bound is geometric and
independent of the joint angles: every point of a geom on a body that moves with the arm's first joint lies
within ``|geom_pos| + geom_rbound`` of its body's origin, each body's origin within ``|body_pos|`` of its
parent's, and the first joint's body's origin within ``|jnt_pos|`` of that joint's anchor, so no point of the arm
is farther from the first joint's anchor than the largest of those sums over the arm's geoms (``reach_bound_m``;
the chain straightened out, an upper bound on the datasheet reach). A part whose box lies farther from the anchor
than that plus ``TOOL_MARGIN_M`` cannot be touched: the part's size counts, since the distance is to the box's
nearest point. (scenario/parts.py refuses a coordinate of more than 10 m at once, for ``vphri run`` too.)
"""

from __future__ import annotations

import mujoco
import numpy as np

from ...core.errors import ConfigError
from ...run.simulate import Scenario
from ...scenario.parts import WALL_NAME

#: What the arm may carry beyond its model [m]: a gripper or a tool the MJCF does not hold (a UR's gripper is
#: 0.1-0.25 m long); added to the bound so that only a part out of reach of any tool is refused.
TOOL_MARGIN_M = 0.3


def reach_bound_m(model: mujoco.MjModel, first_joint: int) -> float:
    """The bound of the module docstring: no point of a geom that moves with `first_joint` is farther from that
    joint's anchor [m]."""
    top = int(model.jnt_bodyid[first_joint])
    out = 0.0
    for g in range(model.ngeom):
        body, total = int(model.geom_bodyid[g]), float(np.linalg.norm(model.geom_pos[g])) + float(model.geom_rbound[g])
        while body not in (top, 0):
            total += float(np.linalg.norm(model.body_pos[body]))
            body = int(model.body_parentid[body])
        if body == top:
            out = max(out, total + float(np.linalg.norm(model.jnt_pos[first_joint])))
    return out


def unreachable(cfg) -> list[tuple[str, float, float]]:
    """(key of the part, its box's distance from the arm's first joint [m], the bound + TOOL_MARGIN_M [m]) of every
    body part of the resolved scenario `cfg` that no motion of the arm can touch."""
    sc = Scenario(cfg)
    model, data = sc.plant.model, mujoco.MjData(sc.plant.model)
    mujoco.mj_kinematics(model, data)
    first = int(model.dof_jntid[sc.plant.dof_idx[0]])
    base, bound = data.xanchor[first].copy(), reach_bound_m(model, first) + TOOL_MARGIN_M
    out = []
    for part in sc.wall.parts:
        rot = data.geom_xmat[part.geom].reshape(3, 3)
        local = np.abs(rot.T @ (base - data.geom_xpos[part.geom])) - np.asarray(part.cfg.size, float)
        dist = float(np.linalg.norm(np.maximum(local, 0.0)))
        if dist > bound:
            out.append(("wall" if part.name == WALL_NAME else f"body.{part.name}", dist, bound))
    return out


def check_reach(cfg) -> None:
    """Refuse (ConfigError, exit 2) a scenario with a body part no motion of the arm can reach, naming the part,
    its key, its value and the unit."""
    far = unreachable(cfg)
    if not far:
        return
    key, dist, bound = far[0]
    part = cfg.wall if key == "wall" else dict(cfg.body_parts)[key.removeprefix("body.")]
    raise ConfigError(
        f"assess: {key}.pos = {list(part.pos)} m (half size {list(part.size)} m): the part is {dist:.3g} m from the "
        f"arm's first joint, farther than any point of the arm can get ({bound:.2f} m: its chain of links "
        f"straightened out, plus {TOOL_MARGIN_M:g} m for a tool), so no motion of the arm can touch it and every "
        "segment would be \"no contact\", untested. Positions are in metres: move the part within the arm's "
        "reach"
        + (f"; {len(far) - 1} more part(s) out of reach" if len(far) > 1 else ""))

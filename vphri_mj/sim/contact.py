"""The body parts' contact and the first estimator (paper Eq. 12-13): the loop's compiled code for them.

Each body part (run.scene: the [wall] and the [[body]] tables, clamped or transient) is a box.
MuJoCo's collision engine (mj_geomDistance: the narrow phase) finds, for every arm collision geom,
its deepest point in the box and the penetration depth. Each part is one spring-damper, as the
paper's wall (one penetration X_pen of the end effector): its force acts at the deepest point of
all the arm's geoms (one spring per touching geom would multiply the tissue's stiffness by the
number of geoms that touch). The default force law is the paper's linear spring-damper,

    F = Ks x_pen + D v_pen  along the part's outward normal, F >= 0   (Eq. 13),

the normal the contact's (``contact_normal``: MuJoCo's witness direction, a face's normal on a face, the
direction from the edge to the arm geom's axis at an edge or a corner of the box),

with Ks [N/m] and D [N s/m] literal values and v_pen relative to the part (a transient one moves),
applied at the contact point through the point Jacobian (tau_ext = J^T F, Eq. 12) as a generalized
force (qfrc_applied), and on a transient part as -J_H^T F. These contacts never enter MuJoCo's
constraint solver (no arm geom shares the parts' collision bit). ``contact_model = "native"``
instead lets MuJoCo's soft contact act on a scene's one [wall] (solref/solimp of the "wall"
default class in scene.xml) and measures its force with the scene's contact sensor. run.walls.WallSetup
computes once what the per-step code needs; ``eq13`` (before mj_step2) and ``native`` (after it)
are that code, with the point Jacobian from MuJoCo's mj_jac. docs/paper-notes.md explains why the
two models differ.

A soft cover on an arm geom (human.covers, ``[[cover]]``) of thickness t is a spring-damper in series
with the part's (``series_step``, one cover compression per part in the State): the covered surface
meets the part t earlier (the penetration is t minus the signed distance, the broad phase bounds the
geom's radius grown by t). A measuring device (a part of kind "device") is the same series law with
its pad in the cover's place and its spring (the region's K) in the tissue's, or, where its plate
has a mass, sim/series.plate_step (the plate sub-stepped; its state in State.plate, the device's
force signal in the part's device_force column). Without either, the force law is Eq. 13 itself,
and the arithmetic that of the uncovered code.

A transient part is free within its reach; beyond it an end stop holds it (sim/reach.py).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from . import kernels as K
from . import recorder as R
from .boxes import box_sdf, penetration_bound
from .codes import Contact
from .jit import jit
from .mjc import mj_geomDistance, mj_jac
from .reach import reach_stop
from .series import plate as _plate
from .series import series as _series
from .series import series2 as _series2

#: How far (m) the wall's distance query looks; only penetrations produce force.
DISTMAX = 0.05


def new_state(nb: int, n_geoms: int, nv: int) -> State:
    return State(fromto=np.zeros(6), best=np.zeros(6), grad=np.zeros(3), bound=np.zeros(max(n_geoms, 1)),
                 clear=np.zeros((max(nb, 1), max(n_geoms, 1))), jacp=np.zeros((3, nv)), jach=np.zeros((3, nv)),
                 qfrc=np.zeros(nv), center=np.zeros(3), rot=np.zeros(9), arm=np.zeros(3), pnormal=np.zeros(3),
                 ppoint=np.zeros(3), xc=np.zeros(max(nb, 1)), xk=np.zeros((max(nb, 1), 2)),
                 plate=np.zeros((max(nb, 1), 2)), xp=np.zeros(max(nb, 1)))


def no_wall(nv: int, dof_idx: np.ndarray, dt: float) -> tuple[Params, State]:
    """The wall component of a scene without one (open-loop runs on small test models)."""
    z = np.zeros(0)
    return (Params(mode=int(Contact.NONE), ks=z, damping=z, part_geom=np.zeros(0, np.int64),
                   part_body=np.zeros(0, np.int64), part_dofs=np.full((1, 3), -1, np.int64),
                   transient=np.zeros(0, np.int64), half=np.zeros((0, 3)), arm_geoms=np.zeros(0, np.int64),
                   geom_body=np.zeros(0, np.int64), half_len=z, radius=z, reach=0.0, dt=float(dt),
                   dof_idx=np.asarray(dof_idx, np.int64), sensor_adr=-1, cover=np.zeros((0, 4)),
                   pad=np.zeros((0, 6)), rest=np.zeros((0, 3)), stop=np.zeros((0, 6))),
            new_state(0, 1, nv))


def effective_mass(model: mujoco.MjModel, data: mujoco.MjData, point: np.ndarray, normal: np.ndarray,
                   body: int) -> float:
    """m_eff = 1 / (n^T J M^-1 J^T n) at a point of `body` along `normal` [kg], at data's state."""
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, point, body)
    jn = normal @ jacp
    x = np.zeros(model.nv)
    mujoco.mj_solveM(model, data, x.reshape(1, -1), jn.reshape(1, -1))
    inverse = float(jn @ x)
    # A point that no joint can move along the normal (e.g. on a joint's axis) has an infinite effective mass.
    return 1.0 / inverse if inverse > 1e-12 else math.inf


class Params(NamedTuple):
    mode: int  # codes.Contact
    ks: np.ndarray  # per body part: Eq. 13 Ks [N/m]
    damping: np.ndarray  # per body part: Eq. 13 D [N s/m]
    part_geom: np.ndarray  # per body part: its box geom (its pose read from MuJoCo each step)
    part_body: np.ndarray  # per body part: its model body
    part_dofs: np.ndarray  # (nb, 3) per body part: its slide dofs (-1: none, clamped)
    transient: np.ndarray  # per body part: 1 if it moves (transient), 0 if clamped
    half: np.ndarray  # (nb, 3) per body part: the box's half extents [m]
    arm_geoms: np.ndarray  # the arm's collision geoms
    geom_body: np.ndarray  # their bodies
    half_len: np.ndarray  # their bounding capsules [m]
    radius: np.ndarray
    reach: float  # an upper bound on |p - anchor| over arm points p and joint anchors [m]
    dt: float  # [s]
    dof_idx: np.ndarray  # the robot's dofs (for the recorded J^T F)
    sensor_adr: int  # the native contact sensor's address in sensordata (-1: none)
    cover: np.ndarray  # (arm geoms, 4) its cover: thickness [m], k_c [N/m], c_c [N s/m], travel [m]; k_c 0: none
    pad: np.ndarray  # (nb, 6) a measuring device: its pad's k [N/m], c [N s/m], travel [m]; its plate's mass
    #                  [kg] and sub-steps per step; 1 where a cover may strike it (run.walls.pad_row: cover, pad and
    #                  spring in series, series2_step); k 0: not a device, mass 0: a massless node
    rest: np.ndarray  # (nb, 3) per body part: its box's centre at rest, where it stood [m]
    stop: np.ndarray  # (nb, 6) a transient part's end stop (reach_stop): its reach L [m], stiffness [N/m], damping
    #                   [N s/m]; its mass m_H [kg], hold spring [N/m] and damper [N s/m] (per axis); stiffness 0: none


class State(NamedTuple):
    fromto: np.ndarray  # scratch for mj_geomDistance (6)
    best: np.ndarray  # fromto of the deepest geom (6)
    grad: np.ndarray  # scratch (3)
    bound: np.ndarray  # broad-phase penetration bound per arm geom [m]
    clear: np.ndarray  # (nb, arm geoms) distance each arm geom is known to keep from each part [m] (carried)
    jacp: np.ndarray  # (3, nv) the contact point's Jacobian on the arm (mj_jac)
    jach: np.ndarray  # (3, nv) the same point's Jacobian on a transient part
    qfrc: np.ndarray  # (nv,) J^T F, summed over the parts
    center: np.ndarray  # scratch: a part's centre (3), rotation (9)
    rot: np.ndarray
    arm: np.ndarray  # scratch: the arm's deepest point (3), the part's normal (3), the contact point (3)
    pnormal: np.ndarray
    ppoint: np.ndarray
    xc: np.ndarray  # (nb,) the cover's (or the device pad's) compression at each part [m] (carried)
    xk: np.ndarray  # (nb, 2) the k_c, c_c it was last compressed with (it relaxes on them out of contact)
    plate: np.ndarray  # (nb, 2) a device's plate: its travel into the device [m] and velocity [m/s] (carried)
    xp: np.ndarray  # (nb,) a device's pad compression behind a cover (pad[b, 5]; xc is the cover's) [m] (carried)


#: The State's fields carried from step to step with what they mean (the others are scratch, or the broad
#: phase's distance caches, which only skip work): what two runs must share for their next steps to match
#: (a sweep that splices a run onto a shared one compares them).
CARRIED = ("xc", "xk", "plate", "qfrc", "xp")


@jit(inline=True)
def geom_bound(p, i, geom_xpos, geom_xmat, center, rot, half):
    """Broad phase: an upper bound on how deep arm geom i reaches into a body part's box (center, rot: row-major
    9, half): penetration_bound of its bounding capsule, its cover's thickness on its radius (a covered
    surface meets the part that much earlier); <= 0: it cannot touch it."""
    g = p.arm_geoms[i]
    xm = geom_xmat[g]
    return penetration_bound(geom_xpos[g], (xm[2], xm[5], xm[8]), p.half_len[i], p.radius[i] + p.cover[i, 0],
                             center, rot, half)


@jit(inline=True)
def geom_depth(p, i, mp, dp, pg, fromto):
    """Narrow phase: how deep arm geom i's (covered) surface is in the part's geom pg, its cover's thickness
    minus MuJoCo's distance (mj_geomDistance, its witness points into `fromto`); > 0: in contact."""
    return p.cover[i, 0] - mj_geomDistance(mp, dp, p.arm_geoms[i], pg, DISTMAX, fromto.ctypes.data)


#: A witness direction within this of the nearest face's normal (1 - cos, about 45 urad) is that face's: a
#: face contact, whose normal is the face's own (exact) vector; MuJoCo's colliders agree with it to round-off.
FACE_COS = 1e-9


@jit(inline=True)
def contact_normal(arm, surface, center, rot, half, out):
    """The part's outward contact normal at the arm's deepest point `arm` (into `out`): the direction of MuJoCo's
    witness points (arm -> the part's `surface` point, mj_geomDistance's fromto), the minimal translation that
    separates the two convex geoms. On a face it is the face's normal (kept exact, FACE_COS); at an edge or a
    corner of the box it is not: there the nearest face of the deepest point (box_sdf) can lie at 90 degrees to it
    (tangent to a round arm geom, a torque F r about the geom's own axis) and change face from step to step. Without
    a usable witness direction (coincident points), the nearest face's normal."""
    inside = box_sdf(arm, center, rot, half, out) <= 0.0
    w0, w1, w2 = surface[0] - arm[0], surface[1] - arm[1], surface[2] - arm[2]
    length = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if length <= 1e-12:
        return
    if not inside:  # the arm's point outside the box (a cover's contact): the normal points from the part to it
        length = -length
    w0, w1, w2 = w0 / length, w1 / length, w2 / length
    if w0 * out[0] + w1 * out[1] + w2 * out[2] >= 1.0 - FACE_COS:
        return
    out[0], out[1], out[2] = w0, w1, w2


@jit(inline=True)
def eq13(p, s, mp, dp, qvel, geom_xpos, geom_xmat, qfrc_applied, force, point, normal, jtf, force_norm,
         penetration, n_contacts, contact_body, parts):
    """Eq. 13 at each body part's deepest arm point; J^T F into qfrc_applied (Eq. 12), and -J_H^T F on a
    transient part. `parts` (nb, recorder.PART_WIDTH): each part's recorder.PART_COLUMNS (at the
    recorder's PART_* offsets); the others
    are the sum of the forces and the deepest contact."""
    for r in range(3):
        force[r] = 0.0
        point[r] = np.nan
        normal[r] = 0.0
    force_norm[0], penetration[0], n_contacts[0], contact_body[0] = 0.0, 0.0, 0.0, -1.0
    for i in range(jtf.shape[0]):
        jtf[i] = 0.0
    for i in range(qfrc_applied.shape[0]):
        qfrc_applied[i] = 0.0
    for j in range(s.qfrc.shape[0]):
        s.qfrc[j] = 0.0
    # Broad phase: an upper bound on each geom's penetration (penetration_bound); then MuJoCo's
    # narrow phase for the candidates, most promising first, until no other can be deeper.
    # A geom known to be at least `clear` metres from a part is skipped until the arm could have
    # moved that far: no point moves more than reach * dt * sum |qd| in a step (exact for the
    # semi-implicit integrators, whose q_{k+1} = q_k + dt qd_{k+1}); a transient part adds its own
    # dt * sum |v| (its slide joints are along the world axes).
    budget = 0.0
    for j in range(qvel.shape[0]):
        budget += abs(qvel[j])
    budget *= p.reach * p.dt
    bound = s.bound[:p.arm_geoms.shape[0]]
    touched, total, held = 0, 0.0, 0
    for b in range(p.part_geom.shape[0]):
        pg = p.part_geom[b]
        for r in range(3):
            s.center[r] = geom_xpos[pg, r]
            parts[b, R.PART_POSITION + r] = geom_xpos[pg, r]
            parts[b, R.PART_FORCE + r] = 0.0
        for r in range(9):
            s.rot[r] = geom_xmat[pg, r]
        parts[b, R.PART_FORCE_NORM], parts[b, R.PART_PENETRATION], parts[b, R.PART_BODY] = 0.0, 0.0, -1.0
        parts[b, R.PART_GEOM], parts[b, R.PART_DEVICE_FORCE], parts[b, R.PART_TISSUE_DEPTH] = -1.0, 0.0, 0.0
        for r in range(3):
            parts[b, R.PART_POINT + r] = np.nan
            parts[b, R.PART_NORMAL + r] = 0.0
        own = 0.0
        if p.transient[b]:
            for r in range(3):
                if p.part_dofs[b, r] >= 0:
                    own += abs(qvel[p.part_dofs[b, r]])
            own *= p.dt
        half = p.half[b]
        clear = s.clear[b]
        for i in range(p.arm_geoms.shape[0]):
            clear[i] -= budget + own
            if clear[i] > 0.0:
                bound[i] = -clear[i]
                continue
            bound[i] = geom_bound(p, i, geom_xpos, geom_xmat, s.center, s.rot, half)
            clear[i] = -bound[i] if bound[i] < 0.0 else 0.0
        deepest, best_geom = 0.0, -1
        while bound.shape[0] > 0:
            i = np.argmax(bound)
            if bound[i] <= deepest:
                break
            bound[i] = -1.0
            depth = geom_depth(p, i, mp, dp, pg, s.fromto)
            if depth > deepest:
                deepest, best_geom = depth, i
                K.copy(s.fromto, s.best)
        if best_geom < 0:
            if p.pad[b, 3] > 0.0 and (s.plate[b, 0] != 0.0 or s.plate[b, 1] != 0.0):  # a plate swings back
                _, parts[b, R.PART_DEVICE_FORCE], s.plate[b, 0], s.plate[b, 1] = _plate(
                    -1.0, 0.0, s.plate[b, 0], s.plate[b, 1], p.dt, p.pad[b, 0], p.pad[b, 1], p.pad[b, 2],
                    p.pad[b, 3], p.ks[b], p.damping[b], int(p.pad[b, 4]))
            elif s.xk[b, 0] > 0.0:  # a cover (or pad) out of contact relaxes on its damper
                s.xc[b] = _series(0.0, 0.0, s.xc[b], p.dt, s.xk[b, 0], s.xk[b, 1], p.ks[b], p.damping[b], 0.0)[1]
            if p.pad[b, 5] > 0.0:  # the pad behind a cover too
                s.xp[b] = _series(0.0, 0.0, s.xp[b], p.dt, p.pad[b, 0], p.pad[b, 1], p.ks[b], p.damping[b], 0.0)[1]
            if p.transient[b] and reach_stop(p, s, b, geom_xpos, qvel):
                held += 1
            continue
        # The point on the part's surface has zero box distance; the other is the arm's deepest point.
        sa = abs(box_sdf(s.best[0:3], s.center, s.rot, half, s.grad))
        sb = abs(box_sdf(s.best[3:6], s.center, s.rot, half, s.grad))
        for r in range(3):
            s.arm[r] = s.best[3 + r] if sa < sb else s.best[r]
            s.ppoint[r] = s.best[r] if sa < sb else s.best[3 + r]  # scratch: the point on the part's surface
        contact_normal(s.arm, s.ppoint, s.center, s.rot, half, s.pnormal)
        for r in range(3):
            # midway between the deepest point (of the cover's surface, t below the arm's) and the part's surface
            s.ppoint[r] = s.arm[r] + (0.5 * deepest - p.cover[best_geom, 0]) * s.pnormal[r]
        body = p.geom_body[best_geom]
        mj_jac(mp, dp, s.jacp.ctypes.data, 0, s.ppoint.ctypes.data, body)
        if p.transient[b]:  # the part's own velocity at the point, and the reaction on it
            mj_jac(mp, dp, s.jach.ctypes.data, 0, s.ppoint.ctypes.data, p.part_body[b])
            for r in range(3):
                for j in range(qvel.shape[0]):
                    s.jacp[r, j] -= s.jach[r, j]
        v0, v1, v2 = 0.0, 0.0, 0.0
        for j in range(qvel.shape[0]):
            v0 += s.jacp[0, j] * qvel[j]
            v1 += s.jacp[1, j] * qvel[j]
            v2 += s.jacp[2, j] * qvel[j]
        v_pen = -(s.pnormal[0] * v0 + s.pnormal[1] * v1 + s.pnormal[2] * v2)
        k_c, c_c, travel = p.cover[best_geom, 1], p.cover[best_geom, 2], p.cover[best_geom, 3]
        f, struck = 0.0, p.pad[b, 5] > 0.0
        if struck:  # a device a cover may strike: cover, pad and spring in series (two massless nodes)
            if k_c > 0.0:
                f, s.xc[b], s.xp[b] = _series2(deepest, v_pen, s.xc[b], s.xp[b], p.dt, k_c, c_c, travel, p.pad[b, 0],
                                               p.pad[b, 1], p.pad[b, 2], p.ks[b], p.damping[b])
                s.xk[b, 0], s.xk[b, 1] = k_c, c_c
                parts[b, R.PART_TISSUE_DEPTH] = deepest - s.xc[b] - s.xp[b]  # the device's spring
            else:  # an uncovered link: the pad and the spring; a cover that pressed it relaxes
                if s.xk[b, 0] > 0.0:
                    s.xc[b] = _series(0.0, 0.0, s.xc[b], p.dt, s.xk[b, 0], s.xk[b, 1], p.ks[b], p.damping[b], 0.0)[1]
                f, s.xp[b] = _series(deepest, v_pen, s.xp[b], p.dt, p.pad[b, 0], p.pad[b, 1], p.ks[b], p.damping[b],
                                     p.pad[b, 2])
                parts[b, R.PART_TISSUE_DEPTH] = deepest - s.xp[b]
            parts[b, R.PART_DEVICE_FORCE] = f  # its massless spring passes the contact force
        elif p.pad[b, 0] > 0.0:  # a measuring device: its pad in series with its spring
            k_c, c_c, travel = p.pad[b, 0], p.pad[b, 1], p.pad[b, 2]
        if struck:
            pass
        elif p.pad[b, 3] > 0.0:  # a device whose plate has a mass: sub-stepped (sim/series.plate_step)
            f, parts[b, R.PART_DEVICE_FORCE], s.plate[b, 0], s.plate[b, 1] = _plate(
                deepest, v_pen, s.plate[b, 0], s.plate[b, 1], p.dt, k_c, c_c, travel, p.pad[b, 3], p.ks[b],
                p.damping[b], int(p.pad[b, 4]))
            parts[b, R.PART_TISSUE_DEPTH] = s.plate[b, 0]  # the device's spring: the plate's travel
        elif k_c > 0.0:
            f, s.xc[b] = _series(deepest, v_pen, s.xc[b], p.dt, k_c, c_c, p.ks[b], p.damping[b], travel)
            s.xk[b, 0], s.xk[b, 1] = k_c, c_c
            parts[b, R.PART_TISSUE_DEPTH] = deepest - s.xc[b]  # the cover's (or pad's) compression is not the body's
            if p.pad[b, 0] > 0.0:  # a device with a massless node: its spring passes the contact force
                parts[b, R.PART_DEVICE_FORCE] = f
        else:
            f = max(p.ks[b] * deepest + p.damping[b] * v_pen, 0.0)
            parts[b, R.PART_TISSUE_DEPTH] = deepest
            if s.xk[b, 0] > 0.0:
                s.xc[b] = _series(0.0, 0.0, s.xc[b], p.dt, s.xk[b, 0], s.xk[b, 1], p.ks[b], p.damping[b], 0.0)[1]
        # J^T F (Eq. 12) on the arm; with a transient part jacp holds J_arm - J_H: -J_H^T F on the part.
        for r in range(3):
            parts[b, R.PART_FORCE + r] = f * s.pnormal[r]
            force[r] += parts[b, R.PART_FORCE + r]
        f0, f1, f2 = parts[b, R.PART_FORCE], parts[b, R.PART_FORCE + 1], parts[b, R.PART_FORCE + 2]
        for j in range(s.qfrc.shape[0]):
            s.qfrc[j] += s.jacp[0, j] * f0 + s.jacp[1, j] * f1 + s.jacp[2, j] * f2
        parts[b, R.PART_FORCE_NORM], parts[b, R.PART_PENETRATION], parts[b, R.PART_BODY] = f, deepest, body
        parts[b, R.PART_GEOM] = p.arm_geoms[best_geom]
        for r in range(3):
            parts[b, R.PART_POINT + r] = s.ppoint[r]
            parts[b, R.PART_NORMAL + r] = s.pnormal[r]
        touched += 1
        total = f
        if p.transient[b] and reach_stop(p, s, b, geom_xpos, qvel):
            held += 1
        if deepest > penetration[0]:
            penetration[0] = deepest
            contact_body[0] = body
            for r in range(3):
                point[r] = s.ppoint[r]
                normal[r] = s.pnormal[r]
    if touched == 0:
        if held > 0:  # only an end stop holds a part (its J^T F on the arm is zero)
            K.copy(s.qfrc, qfrc_applied)
        return
    K.copy(s.qfrc, qfrc_applied)
    for i in range(p.dof_idx.shape[0]):
        jtf[i] = s.qfrc[p.dof_idx[i]]
    # One part: |F| is its f (as the single wall always had); several: the norm of the summed force.
    force_norm[0] = total if touched == 1 else np.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
    n_contacts[0] = touched  # the parts touched (each at its deepest arm geom)


@jit(inline=True)
def native(p, sensordata, qfrc_constraint, geom_xpos, force, point, normal, jtf, force_norm, penetration,
           n_contacts, contact_body, parts):
    """After mj_step2: MuJoCo's soft-contact force on the arm from the scene's contact sensor
    (found, net force on the wall, torque, dist, centroid, normal); J^T F is qfrc_constraint. The
    [wall] is the only body part (config.py)."""
    a = p.sensor_adr
    found = sensordata[a]
    n_contacts[0] = found
    contact_body[0] = -1.0
    for r in range(3):
        force[r] = -sensordata[a + 1 + r] if found > 0 else 0.0  # the sensor gives the force on the wall
        point[r] = sensordata[a + 8 + r] if found > 0 else np.nan
        normal[r] = -sensordata[a + 11 + r] if found > 0 else 0.0
    force_norm[0] = np.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
    penetration[0] = max(-sensordata[a + 7], 0.0) if found > 0 else 0.0
    for i in range(p.dof_idx.shape[0]):
        jtf[i] = qfrc_constraint[p.dof_idx[i]] if found > 0 else 0.0
    for r in range(3):
        parts[0, R.PART_FORCE + r] = force[r]
        parts[0, R.PART_POSITION + r] = geom_xpos[p.part_geom[0], r]
        parts[0, R.PART_POINT + r] = point[r]
        parts[0, R.PART_NORMAL + r] = normal[r]
    parts[0, R.PART_FORCE_NORM], parts[0, R.PART_PENETRATION], parts[0, R.PART_BODY] = (
        force_norm[0], penetration[0], -1.0)
    parts[0, R.PART_GEOM] = -1.0  # the sensor does not name the geom: analysis.contact_pressure finds it after the run
    parts[0, R.PART_TISSUE_DEPTH] = penetration[0]  # MuJoCo's soft contact: no cover in series

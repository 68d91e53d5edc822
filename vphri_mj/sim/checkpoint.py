"""Checkpoints of a run's whole state between two steps of the loop, and the reach test of shared motion.

A checkpoint at step k is everything the loop carries from step k - 1 into step k, so that running
steps k..n from it gives rows k..n of the recording bit for bit as the uninterrupted run does:

- MuJoCo's state of the plant and of the contact-free copy (``mj_getState`` with
  ``mjSTATE_INTEGRATION``: time, qpos, qvel, act, the delay history, the solver's warm start,
  ctrl, the applied forces, equality flags, mocap poses, userdata and plugin state; MuJoCo's
  documentation, "Simulation > State", calls it everything mj_step needs to continue
  bit-identically: https://mujoco.readthedocs.io/en/stable/computation/index.html#state);
- every component's ``State`` (sim/loop.py wires them: rotors, sensors, trajectory clocks and
  freeze, reactions' latches, feedforward reuse, estimator and observer, contact), copied
  generically as every array of each NamedTuple (nested tuples walked), so that a field added to a
  component's State is included without this module knowing it; a State field that is not an array
  (it could not be restored in place, the compiled loop holds the arrays) is refused;
- every signal of recorder.Signals (some carry over a step: tau_hat is reused while frozen).

The recorder's row offset is the step itself: row k is written by step k.

``first_reach`` and ``last_reach`` are the conservative test of shared free motion (studies/sweep/shared.py):
the first and the last interval between the arm's sampled poses in which an arm geom might reach a body part;
``touch_step`` is the exact one for the steps of such an interval: Eq. 13's own contact test at each pose.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from .contact import geom_bound, geom_depth, penetration_bound
from .jit import jit
from .mjc import mj_kinematics

#: What of MuJoCo's state a checkpoint holds: all of it (mjtState's union for integration).
SPEC = int(mujoco.mjtState.mjSTATE_INTEGRATION)
#: The same without the mocap poses: a clamped body part's placement stays the target run's own.
SPEC_NO_MOCAP = SPEC & ~int(mujoco.mjtState.mjSTATE_MOCAP_POS) & ~int(mujoco.mjtState.mjSTATE_MOCAP_QUAT)


def arrays(obj, where: str = "state") -> list[np.ndarray]:
    """Every array of a (nested) tuple, in order; a leaf that is not an array is a TypeError."""
    if isinstance(obj, np.ndarray):
        return [obj]
    if isinstance(obj, tuple):
        fields = getattr(obj, "_fields", None) or [str(i) for i in range(len(obj))]
        out: list[np.ndarray] = []
        for name, value in zip(fields, obj, strict=True):
            out.extend(arrays(value, f"{where}.{name}"))
        return out
    raise TypeError(f"{where}: a checkpoint copies arrays only (the loop's state is arrays, changed in place); "
                    f"got {type(obj).__name__}")


def get_state(model: mujoco.MjModel, data: mujoco.MjData, spec: int = SPEC) -> np.ndarray:
    out = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, out, spec)
    return out


@dataclass(frozen=True)
class Checkpoint:
    """A run's state before step `step` (the recorder's next row)."""

    step: int  # the next step the loop runs [steps]
    physics: np.ndarray  # mj_getState(SPEC) of the plant
    inverse: np.ndarray  # mj_getState(SPEC) of the contact-free copy (tau_hat)
    states: Mapping[str, tuple[np.ndarray, ...]]  # each component's State, every array copied
    signals: tuple[np.ndarray, ...]  # every signal of recorder.Signals

    @property
    def nbytes(self) -> int:
        """Its size [bytes]."""
        return int(self.physics.nbytes + self.inverse.nbytes + sum(a.nbytes for a in self.signals)
                   + sum(a.nbytes for s in self.states.values() for a in s))


def capture(step: int, plant: tuple, inverse: tuple, states: Mapping[str, tuple], signals: tuple) -> Checkpoint:
    """The checkpoint before step `step`: plant and inverse are (model, data); states {name: State}."""
    return Checkpoint(step=int(step), physics=get_state(*plant), inverse=get_state(*inverse),
                      states={name: tuple(a.copy() for a in arrays(s, name)) for name, s in states.items()},
                      signals=tuple(a.copy() for a in arrays(signals, "signals")))


def restore(ckpt: Checkpoint, plant: tuple, inverse: tuple, states: Mapping[str, tuple], signals: tuple,
            keep: tuple[str, ...] = (), spec: int = SPEC) -> None:
    """Put `ckpt` into a run's objects, in place (the compiled loop holds their arrays); the components
    named in `keep` keep their own State, `spec` says what of the plant's MuJoCo state is set."""
    mujoco.mj_setState(*plant, ckpt.physics if spec == SPEC else select(plant[0], ckpt.physics, spec), spec)
    mujoco.mj_setState(*inverse, ckpt.inverse, SPEC)
    for name, s in states.items():
        if name in keep:
            continue
        _copy_into(arrays(s, name), ckpt.states[name], name)
    _copy_into(arrays(signals, "signals"), ckpt.signals, "signals")


def _copy_into(targets: list[np.ndarray], sources: tuple[np.ndarray, ...], where: str) -> None:
    if len(targets) != len(sources) or any(t.shape != s.shape for t, s in zip(targets, sources, strict=True)):
        raise ValueError(f"checkpoint: {where} does not fit the run it is restored into")
    for t, s in zip(targets, sources, strict=True):
        np.copyto(t, s)


def select(model: mujoco.MjModel, full: np.ndarray, spec: int) -> np.ndarray:
    """The elements `spec` selects of a SPEC state vector (mj_getState's order: by mjtState bit)."""
    out, at = [], 0
    for bit in range(int(mujoco.mjtState.mjNSTATE)):
        size = mujoco.mj_stateSize(model, 1 << bit)
        if SPEC & (1 << bit):
            if spec & (1 << bit):
                out.append(full[at:at + size])
            at += size
    return np.concatenate(out) if out else np.zeros(0)


@jit
def first_reach(xpos, zaxis, half_len, radius, travel, center, rot, half, margin):
    """The first checkpoint interval i (0..n-1) in which an arm geom might touch a box, or n if none can.

    xpos, zaxis (n, g, 3): each arm geom's centre and axis at checkpoint i; half_len, radius (g,):
    their bounding capsules (run.walls); travel (n,): an upper bound on how far any arm point moves
    between checkpoint i and the end of interval i [m]; center, rot (row-major 9), half: the box.
    Interval i is clear if every geom's distance from the box, bounded from below by
    contact.penetration_bound at checkpoint i, exceeds travel[i] + margin: a point cannot get
    closer to a box than it was by more than it moved (the box's distance is 1-Lipschitz)."""
    for i in range(xpos.shape[0]):
        for g in range(xpos.shape[1]):
            depth = penetration_bound(xpos[i, g], (zaxis[i, g, 0], zaxis[i, g, 1], zaxis[i, g, 2]), half_len[g],
                                      radius[g], center, rot, half)
            if -depth <= travel[i] + margin:
                return i
    return xpos.shape[0]


@jit
def last_reach(xpos, zaxis, half_len, radius, travel, center, rot, half, margin):
    """The last interval i in which an arm geom might touch the box (first_reach's test), or -1 if none can:
    every interval after it is clear."""
    for i in range(xpos.shape[0] - 1, -1, -1):
        for g in range(xpos.shape[1]):
            depth = penetration_bound(xpos[i, g], (zaxis[i, g, 0], zaxis[i, g, 1], zaxis[i, g, 2]), half_len[g],
                                      radius[g], center, rot, half)
            if -depth <= travel[i] + margin:
                return i
    return -1


@jit
def touch_step(mp, dp, qpos, qpos_idx, geom_xpos, geom_xmat, q, k0, k1, step, walls, fromto):
    """The first step k of k0, k0 + step, ... (k1 excluded) at which contact.eq13 finds a contact at the arm's
    pose q[k] (mj_kinematics with qpos[qpos_idx] = q[k]; the rest of the data as given: the body parts where
    the run has them), or -1 if at none. `walls`: the run's contact Params. eq13's own test, the same
    functions: an arm geom whose broad-phase bound is positive (contact.geom_bound) and whose surface is
    inside the part (contact.geom_depth > 0) touches it."""
    k = k0
    while k != k1:
        for j in range(qpos_idx.shape[0]):
            qpos[qpos_idx[j]] = q[k, j]
        mj_kinematics(mp, dp)
        for b in range(walls.part_geom.shape[0]):
            pg = walls.part_geom[b]
            for i in range(walls.arm_geoms.shape[0]):
                if geom_bound(walls, i, geom_xpos, geom_xmat, geom_xpos[pg], geom_xmat[pg], walls.half[b]) > 0.0 \
                        and geom_depth(walls, i, mp, dp, pg, fromto) > 0.0:
                    return k
        k += step
    return -1


def bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """The same dtype, shape and bits (NaN equal to the same NaN, -0.0 not equal to 0.0)."""
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()

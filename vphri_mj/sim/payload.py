"""A robot program's payload as its set_payload lines change it: the mass on the flange at its time.

A program's payload (robots.program.task.payloads) is one point mass, a body of the model fixed to the flange
(run.scene.add_payload), whose mass [kg] and position in the flange body's frame [m] (the centre of gravity)
change where the program's execution reaches a set_payload line: from the task's interpolation time at which
the next move starts (the manual: the change is "applied instantaneously"). The interpolation time is the
program's own clock, so a task frozen by a collision reaction or held by a safety stop before the line never
changes its payload, and one slowed by the path control changes it where its slowed motion gets there.

``carry`` runs at the start of each step, before MuJoCo's mj_step1, from the previous step's interpolation time
(the signal t_interp; 0 before the first step): it writes the payload then in force into both models, the plant's
and the controller's contact-free copy (tau_hat), the body's mass, its position (body_pos: MuJoCo's kinematics
read it every step) and its subtree masses and those of its ancestors (body_subtreemass, which MuJoCo computes
only when a model is compiled: the reference point of its com-based quantities). It writes every step, so a run
restored from a checkpoint (whose State, the schedule's index, it restores) carries the checkpoint's payload.
Without a schedule (no set_payload, a waypoint task) it does nothing.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .jit import jit

#: A change takes effect once the interpolation time is within this of its time [s] (round-off of k dt).
EPS = 1e-9


class Params(NamedTuple):
    times: np.ndarray  # each payload's start on the interpolation time [s] (m,); empty: no schedule
    mass: np.ndarray  # [kg] (m,)
    pos: np.ndarray  # the payload body's position in its parent's (the flange body's) frame [m] (m, 3)
    plant_body: int  # the payload body in the plant's model
    plant_chain: np.ndarray  # it and its ancestors (subtree masses), the plant's ids
    plant_mass: np.ndarray  # views of the plant model's body_mass, body_pos, body_subtreemass
    plant_pos: np.ndarray
    plant_subtree: np.ndarray
    copy_body: int  # the same in the contact-free copy
    copy_chain: np.ndarray
    copy_mass: np.ndarray
    copy_pos: np.ndarray
    copy_subtree: np.ndarray


class State(NamedTuple):
    index: np.ndarray  # the payload in force (1 value, int64)


def none() -> tuple[Params, State]:
    """No schedule: carry does nothing."""
    z, i = np.zeros(0), np.zeros(0, np.int64)
    return (Params(times=z, mass=z, pos=np.zeros((0, 3)), plant_body=0, plant_chain=i, plant_mass=z,
                   plant_pos=np.zeros((0, 3)), plant_subtree=z, copy_body=0, copy_chain=i, copy_mass=z,
                   copy_pos=np.zeros((0, 3)), copy_subtree=z), State(index=np.zeros(1, np.int64)))


def _chain(model, body: int) -> np.ndarray:
    out = [body]
    while out[-1] != 0:
        out.append(int(model.body_parentid[out[-1]]))
    return np.asarray(out[:-1], np.int64)  # the world's subtree mass too would be stale: it is not read


def build(schedule, plant_model, copy_model, plant_body: int, copy_body: int) -> tuple[Params, State]:
    """The component for `schedule` ((time [s], mass [kg], position [m] (3,)) per change, the first at 0), the
    payload body `plant_body` of the plant's model and `copy_body` of the contact-free copy; the first payload
    written into both at once."""
    if not schedule:
        return none()
    times = np.array([float(t) for t, _, _ in schedule])
    if times[0] != 0.0 or np.any(np.diff(times) < 0.0):
        raise ValueError(f"payload schedule: times must start at 0 and increase, got {times.tolist()}")
    p = Params(times=times, mass=np.array([float(m) for _, m, _ in schedule]),
               pos=np.array([np.asarray(x, float) for _, _, x in schedule]).reshape(-1, 3),
               plant_body=int(plant_body), plant_chain=_chain(plant_model, plant_body),
               plant_mass=plant_model.body_mass, plant_pos=plant_model.body_pos,
               plant_subtree=plant_model.body_subtreemass, copy_body=int(copy_body),
               copy_chain=_chain(copy_model, copy_body), copy_mass=copy_model.body_mass, copy_pos=copy_model.body_pos,
               copy_subtree=copy_model.body_subtreemass)
    s = State(index=np.zeros(1, np.int64))
    carry(p, s, 0.0)
    return p, s


@jit(inline=True)
def _write(body, chain, mass, pos, subtree, table_mass, table_pos, k):
    delta = table_mass[k] - mass[body]
    if delta != 0.0:
        mass[body] = table_mass[k]
        for j in range(chain.shape[0]):
            subtree[chain[j]] += delta
    for i in range(3):
        pos[body, i] = table_pos[k, i]


@jit(inline=True)
def carry(p, s, t_interp):
    """The payload in force at interpolation time t_interp [s], written into both models."""
    if p.times.shape[0] == 0:
        return
    i = s.index[0]
    while i + 1 < p.times.shape[0] and p.times[i + 1] <= t_interp + EPS:
        i += 1
    s.index[0] = i
    _write(p.plant_body, p.plant_chain, p.plant_mass, p.plant_pos, p.plant_subtree, p.mass, p.pos, i)
    _write(p.copy_body, p.copy_chain, p.copy_mass, p.copy_pos, p.copy_subtree, p.mass, p.pos, i)

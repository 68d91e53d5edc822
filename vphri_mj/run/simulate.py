"""Build a scenario's components from its config, and run the loop.

``Scenario(cfg)`` sets everything up once: the model and the wall's pose, the case's armature, the
contact-free copy for tau_hat, and each component's parameters and state (``Components``: sensors,
spring and rotor, trajectory and selector, feedforward, controller, reactions, estimators, wall),
the signals between them and the preallocated recording. ``run()`` then runs loop.run_steps in
chunks, reporting progress between chunks, and returns a Result.

A run need not go from step 0 to its end: a ``Plan`` (frozen, made before the run) may start it from a
checkpoint and end it early at a step by an ``EndRule``, e.g. a sweep's shared free motion
(studies/sweep/shared.py); the run's ``Outcome`` says where the loop ran and which rule ended it. The
Scenario itself holds no plan: it is passed to ``Scenario.follow`` and gone when the run is done.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import NamedTuple

import mujoco
import numpy as np

from ..analysis import contact_pressure as pressure
from ..analysis import impact as analysis
from ..analysis.result import FINAL_WINDOW, IMPACT_WINDOW, Result
from ..core import provenance
from ..core.errors import ConfigError, SimulationError
from ..robots import models
from ..robots.assets import model_path
from ..robots.motion import build_for
from ..robots.registry import joint_actuator
from ..scenario.config import ScenarioConfig
from ..scenario.resolve import ResolvedScenario, resolve
from ..sim import checkpoint as snapshot
from ..sim import contact, controller, estimators, loop, payload, reactions, recorder, sensors, spring, trajectory
from ..sim.calls import FastCall
from ..sim.codes import TRIGGERS, Contact
from ..sim.contact import no_wall
from ..sim.dynamics import InverseDynamics
from ..sim.joint import VirtualJoint, case_armature
from ..sim.mjc import address
from ..sim.naming import object_id
from ..sim.plant import Plant
from ..sim.recording import Recording
from . import placement, stability
from . import safety as safety_system
from . import scene as bodies
from .inverse import lean_inverse
from .plan import WHOLE, Outcome, Plan
from .walls import WallSetup

log = logging.getLogger(__name__)

#: Steps per call of the compiled loop (progress is reported between calls).
CHUNK = 500
#: MuJoCo warnings that end a run (checked between chunks; the loop itself stops on a bad state).
#: mjWARN_BADCTRL too: MuJoCo zeroes a non-finite actuator command and goes on, which would hide an
#: unstable controller (seen: the admittance reflex with the UR3's gain on the UR5e).
FATAL = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
         mujoco.mjtWarning.mjWARN_BADCTRL, mujoco.mjtWarning.mjWARN_CONTACTFULL, mujoco.mjtWarning.mjWARN_CNSTRFULL)


#: loop.run_steps, called by its compiled entry point (sim/calls.py).
RUN_STEPS = FastCall(loop.run_steps)

#: The pre-run checks, in order (the stability check last: it returns the modes).
CHECKS = (placement.check, stability.check)


class Components(NamedTuple):
    """Each component of the loop as its (params, state) pair, in the loop's order."""

    program: loop.Program
    plant: tuple
    sensors: tuple
    spring: tuple
    trajectory: tuple
    dynamics: tuple
    controller: tuple
    reactions: tuple
    estimators: tuple
    wall: tuple
    safety: tuple
    payload: tuple


def build_components(plant: Plant, joint: VirtualJoint, inverse: InverseDynamics, wall: WallSetup | None,
                     initial_deflection: np.ndarray, cfg: ScenarioConfig | None = None,
                     program: np.ndarray | None = None, payload_part: tuple | None = None) -> Components:
    """The components of a run of `cfg`; without `cfg`, an open-loop run of the torque `program`
    (n_steps, n) with ideal sensors (the control unit's parts are built but never called). `payload_part`:
    sim.payload's component where the caller built it already (_payload), else built here."""
    n, dt = plant.n, plant.dt
    q0 = plant.q.copy() if cfg is None else np.asarray(cfg.trajectory.q0, float)
    limit = plant.torque_limit
    if cfg is None:
        zeros = np.zeros(n)
        prog = loop.Program(1, np.ascontiguousarray(np.atleast_2d(program), dtype=float))
        resolution, trig, traj = 0.0, TRIGGERS["deflection"], trajectory.build(q0, q0, 1.0, 6, dt)
        ctl = controller.build(joint, zeros, zeros, False, limit, initial_deflection)
        rea = reactions.build("freeze", 0.0, 0.0, dt, n)
        est = estimators.build("paper", 1.0, dt, plant.dof_idx, joint.flexible, "abs", limit, 1.0, False,
                               plant.model.nv)
    else:
        prog = loop.Program(0, np.zeros((1, n)))
        det, c = cfg.detection, cfg.controller
        resolution, trig = cfg.sensors.resolution, TRIGGERS[cfg.joint.trigger]
        traj = build_for(cfg, dt)
        ctl = controller.build(joint, c.kp, c.kd, c.feedforward, limit, initial_deflection)
        rea = reactions.build(det.reaction, det.reflex_gain, det.admittance_gain, dt, n)
        est = estimators.build(det.estimator, det.observer_gain, dt, plant.dof_idx, joint.flexible, det.mapping, limit,
                               det.threshold, det.reaction != "none", plant.model.nv)
    wall_part = no_wall(plant.model.nv, plant.dof_idx, dt) if wall is None else (wall.params(dt, plant.dof_idx),
                                                                                 wall.new_state())
    return Components(
        program=prog, plant=(plant.joints(), plant.views()), sensors=sensors.build(resolution, dt, q0),
        spring=spring.build(joint, limit, dt, q0, initial_deflection, trig), trajectory=traj,
        dynamics=(inverse.params, inverse.new_state()), controller=ctl, reactions=rea, estimators=est, wall=wall_part,
        safety=safety_system.component(plant, cfg),
        payload=_payload(plant, inverse, cfg) if payload_part is None else payload_part)


def _payload(plant: Plant, inverse: InverseDynamics, cfg: ScenarioConfig | None) -> tuple:
    """sim.payload's component: a program's set_payload lines in time (run.scene.payload_schedule)."""
    schedule = () if cfg is None else bodies.payload_schedule(cfg)
    if not schedule:
        return payload.none()
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, bodies.PAYLOAD_BODY) for m in (plant.model, inverse.model)]
    if min(ids) < 0:
        raise ConfigError(f"a program's payload: no body {bodies.PAYLOAD_BODY!r} in the model (run.scene.add_payload)")
    return payload.build(schedule, plant.model, inverse.model, ids[0], ids[1])


def run_engine(plant: Plant, comps: Components, signals: recorder.Signals, n_steps: int, inverse: InverseDynamics,
               progress: Callable[[int], None] | None = None, rec: Recording | None = None,
               diagnose: Callable[[Recording, int], str] | None = None, start: int = 0, chunk: int = CHUNK,
               after_chunk: Callable[[int], bool] | None = None, stops: tuple[int, ...] = ()) -> Recording:
    """Run loop.run_steps for steps start..n_steps-1, in chunks that end at multiples of `chunk` (so that
    a run resumed from a checkpoint checks MuJoCo's warnings at the same steps as the whole run); a
    non-finite or exploding state raises SimulationError with the recording up to that step attached
    (``exc.recording``). `after_chunk(k)`, called when steps up to k - 1 are done, may end the run
    there by returning True (the recording's length is then what after_chunk left: k, or more rows it
    filled itself). `stops`: steps at which a chunk also ends (and after_chunk is called), MuJoCo's
    warnings still checked at the multiples of `chunk` only."""
    rec = rec if rec is not None else Recording(recorder.columns(plant.n), n_steps, plant.joint_names)
    # The compiled loop does not check bounds: check the shapes it relies on here, once.
    wall_p, wall_s = comps.wall
    if wall_s.bound.size < wall_p.arm_geoms.size or rec.array.shape[0] < n_steps or \
            signals.parts.shape[0] < wall_p.part_geom.size or wall_s.clear.shape[0] < wall_p.part_geom.size or \
            rec.array.shape[1] != 1 + 4 * plant.n + signals.frame.size or (
            comps.program.active and comps.program.tau.shape[0] < n_steps):
        raise ValueError("run_engine: components, signals and recording do not fit together")
    mp, dp = address(plant.model), address(plant.data)
    ip, idp = inverse.addresses
    k0 = int(start)
    args = [mp, dp, ip, idp, k0, k0, float(plant.dt), comps.program, comps.plant, signals, comps.sensors, comps.spring,
            comps.trajectory, comps.dynamics, comps.controller, comps.reactions, comps.estimators, comps.wall,
            comps.safety, comps.payload, rec.array]
    run_steps = RUN_STEPS.bind(tuple(args))  # numba's dispatch once per run, not once per chunk (sim/calls.py)
    stats = [plant.data.warning[w] for w in FATAL]  # MuJoCo's warning counters (live views of the data)
    while k0 < n_steps:
        k1 = int(min((k0 // chunk + 1) * chunk, n_steps))
        boundary = True
        inside = [k for k in stops if k0 < k < k1]
        if inside:
            k1, boundary = int(min(inside)), False
        args[4], args[5] = k0, k1
        status = run_steps(*args)
        rec.length = k1 if status < 0 else status + 1
        warned = [w for w, s in zip(FATAL, stats, strict=True) if s.number] if boundary or status >= 0 else []
        if status >= 0 or warned:
            step = status if status >= 0 else k1 - 1
            message = diagnose(rec, step) if diagnose else (
                f"the simulation became unstable at t = {step * plant.dt:.4f} s (step {step}); try a smaller "
                "timestep or a softer spring or wall")
            if warned:
                message += " MuJoCo warned: " + ", ".join(
                    f"{mujoco.mjtWarning(w).name} x{plant.data.warning[w].number}" for w in warned)
            exc = SimulationError(message)
            exc.recording = rec  # type: ignore[attr-defined]
            exc.step = step  # type: ignore[attr-defined]
            raise exc
        if progress is not None and boundary:
            progress(k1 - 1)
        if after_chunk is not None and after_chunk(k1):
            break
        k0 = k1
    return rec


def wall_force_now(plant: Plant, wall: WallSetup) -> tuple[np.ndarray, float]:
    """The wall's force on the arm [N] at the plant's current state (after mj_forward), by the loop's
    own wall code: (force vector, norm)."""
    p, s = wall.params(plant.dt, plant.dof_idx), wall.new_state()
    sig = recorder.new_signals(plant.n, max(len(wall.parts), 1))
    v = plant.views()
    if wall.mode == Contact.EQ13:
        contact.eq13(p, s, address(plant.model), address(plant.data), v.qvel, v.geom_xpos, v.geom_xmat,
                       v.qfrc_applied, sig.force, sig.point, sig.normal, sig.jtf, sig.force_norm, sig.penetration,
                       sig.n_contacts, sig.contact_body, sig.parts)
    elif wall.mode == Contact.NATIVE:
        contact.native(p, v.sensordata, v.qfrc_constraint, v.geom_xpos, sig.force, sig.point, sig.normal, sig.jtf,
                         sig.force_norm, sig.penetration, sig.n_contacts, sig.contact_body, sig.parts)
    return sig.force.copy(), float(sig.force_norm[0])


def run_open_loop(plant: Plant, joint: VirtualJoint, tau_table: np.ndarray, deflection: np.ndarray | None = None,
                  progress=None) -> Recording:
    """The loop with a given motor-torque program (n_steps, n) instead of the controller, from the
    plant's current state (no wall, ideal sensors)."""
    tau_table = np.atleast_2d(np.asarray(tau_table, float))
    d = np.zeros(plant.n) if deflection is None else np.asarray(deflection, float)
    inverse = InverseDynamics(plant.model, plant.qpos_idx, plant.dof_idx, plant.model.dof_armature[plant.dof_idx])
    comps = build_components(plant, joint, inverse, None, d, program=tau_table)
    return run_engine(plant, comps, recorder.new_signals(plant.n), tau_table.shape[0], inverse, progress=progress)


def _set_torque_limits(model: mujoco.MjModel, joints, limits) -> None:
    """Each joint's actuator limited to +-limit [Nm], as force and control range."""
    n = len(joints)
    values = (float(limits),) * n if isinstance(limits, (int, float)) else tuple(limits)
    for name, limit in zip(joints, values, strict=True):
        a = joint_actuator(model, object_id(model, "joint", name))
        model.actuator_forcelimited[a] = model.actuator_ctrllimited[a] = 1
        model.actuator_forcerange[a] = (-limit, limit)
        model.actuator_ctrlrange[a] = (-limit, limit)


class Scenario:
    """All the objects of one run, wired as the config says; ``run()`` returns a Result."""

    def __init__(self, scenario: ScenarioConfig | ResolvedScenario):
        self.scenario = resolve(scenario)  # the explicit step: a ScenarioConfig is resolved here, once
        self.cfg = cfg = self.scenario.config
        model = bodies.build_model(cfg, model_path(cfg.model), pictures=False)  # simulated, never drawn
        model.opt.timestep = cfg.timestep
        if cfg.robot.torque_limit is not None:  # given: it replaces the actuators' ranges, in the model too
            _set_torque_limits(model, cfg.robot.joints, cfg.robot.torque_limit)
        self.plant = Plant(model, cfg.robot.joints)
        self.armature = case_armature(cfg.robot.armature, cfg.armature_behind_spring, cfg.robot.link_armature)
        model.dof_armature[self.plant.dof_idx] = self.armature
        self.wall = WallSetup(model, self.plant.data, cfg)
        rated = self.scenario.robot.speed_limit if cfg.joint.rotor_speed_limit == "rated" else None
        self.joint = VirtualJoint(cfg.stiffness_law(), cfg.rotor_inertia(), cfg.joint.damping,
                                  cfg.joint.rotor_speed_limits(rated, self.plant.n))
        self.inverse = lean_inverse(model, model.dof_jntid[self.plant.dof_idx], self.plant.qpos_idx,
                                    self.plant.dof_idx, self.armature, model_path(cfg.model), models.geomless)
        # a program's payload component, its first payload written into both models now (compiled: its heaviest)
        carried = _payload(self.plant, self.inverse, cfg)
        q0 = np.asarray(cfg.trajectory.q0, float)
        self.plant.reset(q0)
        # Case B starts at its static equilibrium (the rotor ahead by the deflection carrying gravity),
        # or with joint.start = "q0" with rotor and link both at q0 (zero deflection).
        zero = np.zeros(self.plant.n)
        gravity = self.inverse(q0, zero, zero, np.zeros(self.plant.n))
        start = cfg.joint.start if self.joint.flexible else "q0"
        if start == "equilibrium":
            self.initial_deflection = self.joint.static_deflection(gravity)
        elif start == "rotor-zero":
            self.initial_deflection = -q0
        else:
            self.initial_deflection = zero
        self.components = build_components(self.plant, self.joint, self.inverse, self.wall, self.initial_deflection,
                                           cfg, payload_part=carried)
        names, guarded = tuple(p.name for p in self.wall.parts), cfg.safety.enabled
        self.signals = recorder.new_signals(self.plant.n, len(names), guarded)
        self.recording = Recording(recorder.columns(self.plant.n, names, guarded), cfg.n_steps,
                                   self.plant.joint_names)
        self.start = 0  # the first step the loop runs (restore: a checkpoint's)

    def states(self) -> dict[str, tuple]:
        """Each component's State by name: what the loop carries from step to step (checkpoint.py)."""
        return {name: part[1] for name, part in zip(Components._fields, self.components, strict=True)
                if name not in ("program", "plant")}

    def checkpoint(self, step: int) -> snapshot.Checkpoint:
        """The whole state before step `step` (between two calls of the loop: at a chunk's end)."""
        return snapshot.capture(step, (self.plant.model, self.plant.data), (self.inverse.model, self.inverse.data),
                                  self.states(), self.signals)

    def restore(self, ckpt: snapshot.Checkpoint, head: np.ndarray, keep: tuple[str, ...] = (),
                spec: int = snapshot.SPEC) -> None:
        """Continue from `ckpt`: its state put into this run (the components in `keep` keep their own; `spec`
        what of MuJoCo's state is set), `head` the recording's rows before it (at least ckpt.step rows)."""
        snapshot.restore(ckpt, (self.plant.model, self.plant.data), (self.inverse.model, self.inverse.data),
                           self.states(), self.signals, keep, spec)
        self.recording.array[:ckpt.step] = head[:ckpt.step]
        self.recording.length = self.start = ckpt.step

    def check(self) -> list[dict]:
        """The pre-run checks: the wall placement (placement.py: the robot must not start inside it) and
        the stability check (stability.py: refuses an unstable timestep, warns of a coarse one)."""
        for run_check in CHECKS[:-1]:
            run_check(self)
        return CHECKS[-1](self)

    def execute(self, progress: Callable[[int], None] | None = None, chunk: int = CHUNK,
                after_chunk: Callable[[int], bool] | None = None) -> Recording:
        """Run the loop from `start` (0, or a restored checkpoint's step) to the end, or until `after_chunk`
        (run_engine's) ends it; the recording (SimulationError on an instability)."""
        return self.follow(WHOLE, progress, chunk, after_chunk).recording

    def follow(self, plan: Plan = WHOLE, progress: Callable[[int], None] | None = None, chunk: int = CHUNK,
               after_chunk: Callable[[int], bool] | None = None) -> Outcome:
        """Run the loop as `plan` says: from its start (restored here; without one, from `start`), to the end
        or until its end rule ends the run (or `after_chunk`, run_engine's: its end is the loop's own, "end");
        the Outcome (SimulationError on an instability). Nothing of the plan stays with the scenario."""
        if plan.start is not None:
            self.restore(plan.start, plan.head, keep=plan.keep, spec=plan.spec)
            for name, value in plan.own.items():  # the run's own values in the rows that came with the checkpoint
                self.recording.data[name][:plan.start.step] = value
        first, rule = self.start, plan.end
        if rule is not None and rule.step == first and rule.end(self):  # every row filled before a step is run
            return Outcome(self.recording, first, first, rule.name)
        ended: list[str] = []

        def at(k: int) -> bool:
            if rule is not None and k == rule.step and rule.end(self):
                ended.append(rule.name)
                return True
            return after_chunk is not None and after_chunk(k)

        stops = () if rule is None or rule.step <= first else (rule.step,)
        rec = run_engine(self.plant, self.components, self.signals, self.cfg.n_steps, self.inverse, progress,
                         self.recording, diagnose=lambda r, k: stability.diagnose(self, r, k), start=first,
                         chunk=chunk, after_chunk=at if rule is not None or after_chunk is not None else None,
                         stops=stops)
        if ended:
            return Outcome(rec, first, rule.step, ended[0])
        return Outcome(rec, first, rec.length, "end")

    def run(self, progress: Callable[[int], None] | None = None, plan: Plan = WHOLE) -> tuple[Result, Outcome]:
        """Follow `plan` (the whole run by default), then the post-run analysis: the Result and the Outcome.
        On an instability, SimulationError with ``exc.result``, the recording so far as a Result to save."""
        try:
            outcome = self.follow(plan, progress)
        except SimulationError as exc:  # the recording up to the failure, as a Result to save
            exc.result = Result(self.cfg, exc.recording, spring_capacity=self.joint.law.torque_capacity(self.plant.n),
                                torque_limit=self.plant.torque_limit.copy(),
                                failure=str(exc))  # type: ignore[attr-defined]
            raise
        rec = outcome.recording
        m, qi, di = self.plant.model, self.plant.qpos_idx, self.plant.dof_idx
        press = pressure.series(m, qi, self.wall, rec)  # post-run: pressure does not act on the dynamics
        parts = analysis.body_parts(m, qi, di, self.cfg.body_parts, rec, FINAL_WINDOW, IMPACT_WINDOW, press,
                                    reach_m=self.cfg.validity.part_travel_m)
        extra = analysis.impact_estimate(parts)
        extra.update(analysis.retreat(m, qi, rec))
        result = Result(self.cfg, rec, spring_capacity=self.joint.law.torque_capacity(self.plant.n),
                        torque_limit=self.plant.torque_limit.copy(), impact=extra, parts=parts, pressure=press)
        result.scenario = self.scenario
        return result, outcome


def simulate(cfg: ScenarioConfig | ResolvedScenario, progress: Callable[[int], None] | None = None, check: bool = True,
             force: bool = False, plan: Plan | Callable[[Scenario], Plan] | None = None) -> Result:
    """Run one scenario (a ScenarioConfig, resolved here, or a ResolvedScenario) and return its Result.

    check: first refuse a scenario that cannot be right (ConfigError): a robot that starts inside its
    wall (placement.py) or a numerically unstable timestep (stability.py). force: run it anyway; what
    was overridden is logged as a warning and recorded (``result.provenance``, summary.json's
    ``checks_overridden``, run.json). An instability during the run raises SimulationError with the
    recording so far (``exc.result``). plan: how the run departs from "step 0 to the end" (a Plan), or
    a function that makes it from the Scenario in its initial state, after the checks (e.g. shared.py's
    FreeMotion.plan: it reads the scenario, it does not change it); the provenance records the steps the
    loop ran (``first_step``, ``simulated_to_step``: steps first_step..simulated_to_step - 1; the rows
    before came with the plan's checkpoint, those from it to ``end_step`` were filled by ``end_rule``,
    "end": none) and the plan's ``expected_contact``, if it has one."""
    started, t0 = provenance.now(), time.perf_counter()
    sc = Scenario(cfg)
    overridden: list[str] = []
    if check:
        for run_check in CHECKS:
            try:
                run_check(sc)
            except ConfigError as exc:
                if not force:
                    raise
                overridden.append(str(exc))
                log.warning("--force: running a scenario the checks refuse: %s", exc)
    plan = WHOLE if plan is None else plan if isinstance(plan, Plan) else plan(sc)
    record = {"started_at": started, "forced": bool(force), "checks_overridden": overridden,
              "first_step": sc.start if plan.start is None else plan.start.step}
    if plan.expected_contact is not None:
        record["expected_contact"] = plan.expected_contact
    try:
        result, outcome = sc.run(progress, plan)
    except SimulationError as exc:
        exc.result.provenance = {**record, "end_step": sc.recording.length,  # type: ignore[attr-defined]
                                 "simulated_to_step": sc.recording.length, "end_rule": "failed",
                                 "wall_time_s": time.perf_counter() - t0}
        raise
    result.provenance = {**record, "end_step": outcome.recording.length, "wall_time_s": time.perf_counter() - t0,
                         "simulated_to_step": outcome.simulated_to, "end_rule": outcome.end_rule}
    return result

"""Each robot's own safety system as it leaves the factory: its safety limits, and the brakes its Category 0 stop
is modelled with, calibrated to the maker's published stopping distances and times.

The limits (``factory_limits``), with the source of each number or what was assumed where none was found
(docs/design-notes.md, "The robot's safety system"):

- joint speed: the robot's rated joint speeds (its model file's max_joint_speed, from the datasheets; the CB3
  manual's Joint Limits accept at most a "Maximum" per joint, whose factory numbers were not found: assumed the
  rated speeds);
- TCP speed, TCP force, momentum, power: the UR manuals (UR5/CB3 user manual v3.1 15.9, UR3/CB3 v3.10 10.10)
  name the General Limits' presets (Very Restricted, Restricted, Default, Least Restricted) but the pages found
  give no numbers: assumed 1500 mm/s, 150 N, 25 kg m/s and 300 W (the UR e-Series and the Panda: the same);
- stopping time and distance: e-Series functions, off unless configured (CB3 has neither): "off".

The brake (``brakes``): a joint braked from speed w0 follows I w' = -c w - (T_b - tau_g) (a Coulomb torque T_b,
the holding brake, and a viscous one c w, the drives' dynamic braking; tau_g the gravity torque that drives a
joint moving down). With lambda = c / I and f = (T_b - tau_g) / I it stops in T = ln(1 + lambda w0 / f) / lambda
over D = (w0 - f T) / lambda; given a published (w0, D, T), f = lambda w0 / (e^(lambda T) - 1) and
D(lambda) = (w0 / lambda) (1 - lambda T / (e^(lambda T) - 1)) falls monotonically from w0 T / 2 (lambda -> 0, a
constant deceleration) to 0, so one lambda >= 0 solves it; a D above w0 T / 2 (a deceleration that grows during
the stop, which this model cannot give) gets lambda = 0 and f = w0 / T (the time matched, the distance short by
D - w0 T / 2). I and tau_g are the model's at the calibration pose with the payload at the flange.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from . import assets
from .builtin import BUILTIN

#: The UR3's (CB3) Stop Category 0 distances and times: UR3/CB3 user manual v3.10, Annex A: the arm fully
#: extended horizontally, joint speed 183 deg/s, 3 kg at the TCP; base moving horizontally, shoulder and elbow
#: moving down. (joint speed [rad/s], distance [rad], time [s]) for base, shoulder, elbow.
UR3_STOPS = ((math.radians(183.0), 0.18, 0.159), (math.radians(183.0), 0.20, 0.154), (math.radians(183.0), 0.15, 0.092))
#: The published source of UR3_STOPS.
UR3_STOPS_SOURCE = "UR3/CB3 user manual v3.10, Annex A (Stop Category 0 stopping distances and times)"

#: The assumed factory General Limits (see the module's docstring): TCP speed [mm/s], force [N], momentum
#: [kg m/s], power [W]; stopping time [ms] and distance [mm] off.
GENERAL_LIMITS = {"tcp_speed_limit_mm_s": 1500.0, "tcp_force_limit_N": 150.0, "momentum_limit_kg_m_s": 25.0,
                  "power_limit_W": 300.0, "stopping_time_limit_ms": "off", "stopping_distance_limit_mm": "off"}
GENERAL_SOURCE = ("assumed: the General Limits' Default preset is named in the UR5/CB3 user manual v3.1, 15.9 and "
                  "the UR3/CB3 user manual v3.10, 10.10, whose pages found give no numbers; 1500 mm/s, 150 N, "
                  "25 kg m/s, 300 W assumed; stopping time and distance (e-Series only) off")


@dataclass(frozen=True)
class Brakes:
    """A robot's Category 0 brake per joint and the model's stopping prediction."""

    torque_Nm: tuple[float, ...]  # T_b, the Coulomb braking torque [Nm]
    damping_Nm_s_per_rad: tuple[float, ...]  # c, the viscous (dynamic) braking [Nm s/rad]
    rate_per_s: tuple[float, ...]  # lambda = c / I at the calibration [1/s]
    decel_rad_s2: tuple[float, ...]  # f = (T_b - tau_g) / I at the calibration [rad/s^2]
    inertia: tuple[float, ...]  # I at the calibration [kg m^2]
    gravity_Nm: tuple[float, ...]  # |tau_g| there [Nm]
    source: str


def factory_limits(speed_limit: tuple[float, ...] | None) -> dict:
    """The factory safety limits of a robot with rated joint speeds `speed_limit` [rad/s] (None: unknown, the
    joint speed limit left unset): the [safety] keys and values, and "source"."""
    out: dict = dict(GENERAL_LIMITS)
    if speed_limit is not None:
        out["joint_speed_limit_deg_s"] = tuple(round(math.degrees(v), 6) for v in speed_limit)
    out["source"] = "joint speed: the rated joint speeds (the model's max_joint_speed); " + GENERAL_SOURCE
    return out


def solve_stop(w0: float, distance: float, time: float) -> tuple[float, float]:
    """(lambda [1/s], f [rad/s^2]) of I w' = -c w - F that stops from w0 in `time` over `distance` (the module's
    docstring); lambda = 0 where distance >= w0 time / 2."""
    if distance >= 0.5 * w0 * time:
        return 0.0, w0 / time

    def dist(lam: float) -> float:
        x = lam * time
        return w0 / lam * (1.0 - x / math.expm1(x))

    lo, hi = 1e-9, 1.0
    while dist(hi) > distance:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if dist(mid) > distance else (lo, mid)
    lam = 0.5 * (lo + hi)
    return lam, lam * w0 / math.expm1(lam * time)


def predicted_stop(rate: float, decel: float, w0: float) -> tuple[float, float]:
    """(time [s], angle [rad]) to rest from w0 under the brake model (the same formula as sim/safety.py's)."""
    if rate * w0 < 1e-6 * decel:
        return w0 / decel, 0.5 * w0 * w0 / decel
    t = math.log1p(rate * w0 / decel) / rate
    return t, (w0 - decel * t) / rate


def reference_pose(name: str, n: int) -> tuple[float, ...]:
    """The calibration pose: a UR fully extended horizontally (every joint at 0 in UR's convention); the Panda
    with its upper arm horizontal and its elbow nearly straight (joint 4 at the end of its range)."""
    if name == "panda":
        return (0.0, math.pi / 2, 0.0, -0.0698, 0.0, 1.6406, 0.0)
    return (0.0,) * n


def payload_model(path, payload_kg: float, site: str) -> mujoco.MjModel:
    """The model with a point mass `payload_kg` at its flange site (a payload at the TCP)."""
    spec = mujoco.MjSpec.from_file(str(path))
    s = spec.site(site)
    body = s.parent
    load = body.add_body(name="vphri_payload", pos=s.pos)
    load.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], contype=0, conaffinity=0, mass=0.0)
    load.mass, load.inertia, load.explicitinertial = payload_kg, [1e-6, 1e-6, 1e-6], True
    load.ipos = [0.0, 0.0, 0.0]  # at the body's origin, the site: left unset, the compiler puts it at s.pos again
    return spec.compile()


def static_moment(m: mujoco.MjModel, d: mujoco.MjData, joint: int) -> float:
    """An upper bound of the gravity torque about `joint` in any pose [Nm]: g sum m_b r_b over the bodies it
    carries, r_b the distance of each one's centre of mass from the joint's anchor."""
    top = int(m.jnt_bodyid[joint])
    total = 0.0
    for b in range(1, m.nbody):
        a = b
        while a > 0 and a != top:
            a = int(m.body_parentid[a])
        if a == top:
            total += float(m.body_mass[b]) * float(np.linalg.norm(d.xipos[b] - d.xanchor[joint]))
    return total * float(np.linalg.norm(m.opt.gravity))


@functools.lru_cache(maxsize=32)
def brakes(model: str, joints: tuple[str, ...], site: str, payload_kg: float) -> Brakes:
    """The brake of the robot `model` (a name or an MJCF path) on `joints`, calibrated at its reference pose with
    `payload_kg` at `site`: the UR3's published stops (UR3_STOPS) for base, shoulder and elbow, the elbow's for
    the joints after it (assumed: no published wrist stops were found); a brake not calibrated on the UR3's
    published stops also holds at least twice the largest gravity torque it can carry (static_moment: a brake
    that holds the arm in any pose). Another robot is given the UR3's stops (assumed: its own published stops,
    graphs in the e-Series hardware manuals, were not read off)."""
    path = assets.model_path(f"{model}/{model}" if model in BUILTIN else model)  # the arm alone, no scene
    m = payload_model(path, payload_kg, site) if payload_kg > 0 else mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    name = model if model in BUILTIN else ""
    dofs = [int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]) for j in joints]
    qadr = [int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]) for j in joints]
    for a, v in zip(qadr, reference_pose(name, len(joints)), strict=True):
        d.qpos[a] = v
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    torque, damping, rate, decel, inertias, gravities = [], [], [], [], [], []
    for i, dof in enumerate(dofs):
        w0, dist, time = UR3_STOPS[min(i, len(UR3_STOPS) - 1)]
        lam, f = solve_stop(w0, dist, time)
        inertia, gravity = float(full[dof, dof]), abs(float(d.qfrc_bias[dof]))  # at rest: qfrc_bias = gravity
        hold = 0.0 if name == "ur3" and i < len(UR3_STOPS) else 2.0 * static_moment(m, d, mujoco.mj_name2id(
            m, mujoco.mjtObj.mjOBJ_JOINT, joints[i]))  # an uncalibrated joint's brake holds its load in any pose
        torque.append(max(f * inertia + gravity, hold))
        inertias.append(inertia)
        gravities.append(gravity)
        damping.append(lam * inertia)
        rate.append(lam)
        decel.append((torque[-1] - gravity) / inertia)
    where = "the UR3" if name == "ur3" else f"{model} (assumed: the UR3's stops)"
    return Brakes(tuple(torque), tuple(damping), tuple(rate), tuple(decel), tuple(inertias), tuple(gravities),
                  f"calibrated on {where}: {UR3_STOPS_SOURCE}; joints after the elbow given the elbow's stop "
                  f"(assumed); at the reference pose with {payload_kg:g} kg at the flange")


#: The [safety] keys a model file can carry as <custom><numeric name="safety_KEY" data="..."/>: per joint (one
#: value per joint) or one number; for a limit, 0 means "off".
MJCF_PER_JOINT = ("joint_speed_limit_deg_s", "controlled_stop_deceleration_rad_s2", "brake_torque_Nm",
                  "brake_damping_Nm_s_per_rad")
MJCF_SCALAR = ("tcp_speed_limit_mm_s", "tcp_force_limit_N", "momentum_limit_kg_m_s", "power_limit_W",
               "stopping_time_limit_ms", "stopping_distance_limit_mm")


def model_defaults(path, n: int) -> dict:
    """The safety defaults the model file at `path` carries (MJCF_PER_JOINT, MJCF_SCALAR); {} without any."""
    m = mujoco.MjModel.from_xml_path(str(path))
    out: dict = {}
    for key in MJCF_PER_JOINT + MJCF_SCALAR:
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, f"safety_{key}")
        if i < 0:
            continue
        adr, size = m.numeric_adr[i], m.numeric_size[i]
        values = [float(v) for v in m.numeric_data[adr:adr + size]]
        expected = n if key in MJCF_PER_JOINT else 1
        if size != expected or not all(math.isfinite(v) and v >= 0 for v in values):
            raise ValueError(f'<numeric name="safety_{key}"> of {path} is {values}: expected {expected} '
                             "finite number(s) >= 0" + (" (one per joint)" if expected > 1 else ""))
        out[key] = tuple(values) if key in MJCF_PER_JOINT else ("off" if values[0] == 0 else values[0])
    return out

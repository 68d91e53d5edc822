"""The virtual rotor and spring (Eq. 8-10) against closed-form two-body physics."""

import mujoco
import numpy as np
import pytest

from vphri_mj import ConstantStiffness, Plant, RigidJoint, VirtualJoint, case_armature
from vphri_mj.simulation import run_open_loop

ONE_JOINT = """
<mujoco>
  <option timestep="{dt}" integrator="implicitfast" gravity="{gravity}"/>
  <worldbody>
    <body name="link">
      <joint name="j" type="hinge" axis="0 1 0" armature="{armature}"/>
      <inertial pos="{com} 0 0" mass="1.0" diaginertia="0.01 0.01 0.01"/>
    </body>
  </worldbody>
  <actuator><motor name="j" joint="j" ctrlrange="-1000 1000"/></actuator>
</mujoco>
"""


def one_joint(dt, armature=0.0, gravity="0 0 0", com=0.0):
    return Plant(mujoco.MjModel.from_xml_string(ONE_JOINT.format(dt=dt, armature=armature, gravity=gravity, com=com)),
                 joint_names=("j",))


def free_oscillation(dt, k=50.0, b=0.02, d0=0.1, duration=2.0):
    plant = one_joint(dt)
    link_inertia = plant.model.body_inertia[1, 1]
    plant.reset(np.zeros(1))
    joint = VirtualJoint(ConstantStiffness(k=(k,)), rotor_inertia=(b,))
    rec = run_open_loop(plant, joint, np.zeros((int(round(duration / dt)), 1)), deflection=np.array([d0]))
    energy = (0.5 * link_inertia * rec["qd"] ** 2 + 0.5 * b * rec["theta_dot"] ** 2
              + 0.5 * k * (rec["theta"] - rec["q"]) ** 2)
    return rec, energy, link_inertia


def test_oscillation_frequency_matches_two_body_formula():
    k, b = 50.0, 0.02
    rec, _, link_inertia = free_oscillation(1e-4, k=k, b=b)
    omega = np.sqrt(k * (1 / b + 1 / link_inertia))  # relative coordinate of two inertias on a spring
    d = rec["deflection"]
    t = rec["t"]
    crossings = t[1:][(d[:-1] > 0) & (d[1:] <= 0)]  # downward zero crossings, one per period
    measured = 2 * np.pi / np.mean(np.diff(crossings))
    assert len(crossings) > 20
    assert measured == pytest.approx(omega, rel=0.01)


def test_energy_is_conserved_and_error_shrinks_with_dt():
    drifts = []
    for dt in (1e-3, 2.5e-4):
        _, energy, _ = free_oscillation(dt)
        drifts.append(np.max(np.abs(energy - energy[0])) / energy[0])
    omega_dt = np.sqrt(50.0 * (1 / 0.02 + 1 / 0.01)) * 1e-3
    # Symplectic Euler: bounded energy error of order omega dt, first order in dt.
    assert drifts[0] < omega_dt
    assert drifts[1] < 0.35 * drifts[0]  # 4x smaller dt -> about 4x smaller error


def test_rigid_limit_converges_to_rigid_joint():
    """Flexible link -> rigid link with the rotor inertia on the joint (Eq. 2) as K grows."""
    dt, b, duration = 1e-4, 0.05, 1.0
    steps = int(duration / dt)

    motor = 3.0 * np.sin(6.0 * np.arange(steps) * dt)[:, None]  # tau_m(t) [Nm]

    rigid_plant = one_joint(dt, armature=b, gravity="0 0 -9.81", com=0.3)
    rigid_plant.reset(np.zeros(1))
    rigid = run_open_loop(rigid_plant, VirtualJoint(RigidJoint(), (b,)), motor)
    errors = []
    for k in (1e2, 1e3, 1e4):
        plant = one_joint(dt, armature=case_armature((b,), flexible=True)[0], gravity="0 0 -9.81", com=0.3)
        plant.reset(np.zeros(1))
        joint = VirtualJoint(ConstantStiffness(k=(k,)), (b,))
        flex = run_open_loop(plant, joint, motor, deflection=joint.static_deflection(np.array([-1.0 * 9.81 * 0.3])))
        errors.append(np.max(np.abs(flex["q"] - rigid["q"])))
    assert np.ptp(rigid["q"]) > 0.5  # the motion is large compared with the errors
    assert errors[1] < 0.3 * errors[0] and errors[2] < 0.3 * errors[1]
    assert errors[2] < 2e-3


def test_case_armature_follows_the_case():
    motor = (0.15, 0.15, 0.10, 0.03, 0.03, 0.03)
    np.testing.assert_array_equal(case_armature(motor, flexible=False), motor)
    np.testing.assert_array_equal(case_armature(motor, flexible=True), np.zeros(6))


def test_static_deflection_inverts_the_spring():
    from vphri_mj import PaperStiffness

    joint = VirtualJoint(PaperStiffness(kmin=(0.001,) * 2, kmax=(100.0,) * 2), (0.1, 0.1))
    d = joint.static_deflection(np.array([5.0, -15.0]))
    # A table of 4001 points on the rising branch, interpolated linearly: error ~ (7e-5 rad)^2 |F''|.
    np.testing.assert_allclose(joint.law.torque(d), [5.0, -15.0], rtol=1e-6)
    assert d[0] == pytest.approx(0.05)

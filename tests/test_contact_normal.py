"""Eq. 13's force acts along the contact normal, at a body part's faces, edges and corners alike.

A frictionless contact between two convex bodies pushes along their common normal: MuJoCo's witness
direction (mj_geomDistance's points), which for a round arm geom passes through its axis. The loop once took
the normal of the box face nearest to the arm's deepest point; at an edge or a corner of the box that face can
lie at up to 90 degrees to the contact normal, so the force was tangent to the capsule and turned it about its own
axis with a torque F R (R = 33 mm on the UR3's wrist 3: 6.5 Nm at 196 N, against a case-B wrist spring that
holds 3.3 Nm). That spun the armature-free wrists of case B up to the loop's 100 rad/s: the risk map's
"diverged" runs (docs/design-notes.md, "Contact at a body part's edges").
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from vphri_mj.run.simulate import wall_force_now
from vphri_mj.run.walls import WallSetup
from vphri_mj.scenario.parts import WallConfig
from vphri_mj.sim.boxes import box_sdf
from vphri_mj.sim.contact import contact_normal
from vphri_mj.sim.plant import Plant

#: The risk map's hand: a box of these half extents [m] (human/iso.py's hand, upright).
HALF = (0.045, 0.015, 0.095)
R, KS, DEPTH = 0.033, 75000.0, 0.002  # the UR3 wrist 3 capsule's radius [m], the hand's Ks [N/m], penetration [m]

ARM = """
<mujoco>
  <option timestep="0.001" gravity="0 0 0"/>
  <default>
    <default class="wall">
      <geom type="box" contype="0" conaffinity="1" condim="1"/>
    </default>
  </default>
  <worldbody>
    <body name="arm" pos="{x} 0 {z}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="spin" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 -0.03 0 0 0.03 0" size="{r}" mass="0.35" contype="1" conaffinity="0"/>
    </body>
    <body name="wall" mocap="true" pos="0 0 0"><geom name="wall" class="wall" size="{hx} {hy} {hz}"/></body>
  </worldbody>
  <actuator><motor name="x" joint="x"/><motor name="z" joint="z"/><motor name="spin" joint="spin"/></actuator>
</mujoco>
"""


def pressed(axis_at: np.ndarray) -> tuple[Plant, np.ndarray, float]:
    """The capsule (its axis along y, spinning about it like a wrist 3) with its axis at `axis_at`, at rest:
    Eq. 13's force vector and the torque it puts on the capsule's own axis."""
    xml = ARM.format(x=axis_at[0], z=axis_at[2], r=R, hx=HALF[0], hy=HALF[1], hz=HALF[2])
    plant = Plant(mujoco.MjModel.from_xml_string(xml), joint_names=("x", "z", "spin"))
    cfg = WallConfig(pos=(0.0, 0.0, 0.0), size=HALF, stiffness=KS, damping=0.0)
    wall = WallSetup(plant.model, plant.data, cfg)
    mujoco.mj_forward(plant.model, plant.data)
    force, _ = wall_force_now(plant, wall)
    return plant, force, float(plant.data.qfrc_applied[2])


@pytest.mark.parametrize("angle_deg", [10.0, 30.0, 45.0, 60.0, 80.0])
def test_at_an_edge_the_force_points_from_the_edge_to_the_axis(angle_deg):
    """A capsule pressed DEPTH into the box's edge (x = +hx, z = +hz) from a direction at angle_deg above the
    x face: the force is Ks DEPTH along that direction (from the edge to the capsule's axis), and no torque
    turns the capsule about its axis. The nearest face of its deepest point is the z face for angles under
    about 60 degrees (the x face above): up to 80 degrees off."""
    a = math.radians(angle_deg)
    u = np.array([math.cos(a), 0.0, math.sin(a)])
    edge = np.array([HALF[0], 0.0, HALF[2]])
    _, force, spin = pressed(edge + (R - DEPTH) * u)
    assert np.linalg.norm(force) == pytest.approx(KS * DEPTH, rel=1e-6)
    np.testing.assert_allclose(force / np.linalg.norm(force), u, atol=1e-6)
    # The old normal (a face's) gave a torque of F R sin(angle between them) about the axis: 2-5 Nm here.
    assert abs(spin) < 1e-6 * np.linalg.norm(force) * R


def test_on_a_face_the_force_is_the_face_normal_exactly():
    """Away from the edges the witness direction is the face's normal to round-off: the face's own vector is
    kept, bit for bit (so that a run whose contacts are on faces is unchanged)."""
    _, force, spin = pressed(np.array([HALF[0] + R - DEPTH, 0.0, 0.02]))
    assert force[1] == 0.0 and force[2] == 0.0
    assert force[0] == pytest.approx(KS * DEPTH, rel=1e-9)
    assert abs(spin) < 1e-12  # J^T F rounding only


def test_contact_normal_from_the_witness_points():
    """contact_normal itself: a deepest point inside the box near a corner takes the direction to the part's
    surface point; a point outside (a cover's contact) the direction from the surface point to it; coincident
    points the nearest face's normal."""
    center, rot, half = np.zeros(3), np.eye(3).ravel(), np.array(HALF)
    fn = getattr(contact_normal, "py_func", contact_normal)
    out = np.zeros(3)
    corner = np.array(HALF)
    inside = corner - 0.001 * np.array([1.0, 2.0, 2.0]) / 3.0
    fn(inside, corner, center, rot, half, out)
    np.testing.assert_allclose(out, [1 / 3, 2 / 3, 2 / 3], atol=1e-12)
    grad = np.zeros(3)
    box_sdf(inside, center, rot, half, grad)
    assert grad @ out < 0.7  # the nearest face's normal is another direction
    outside = corner + 0.004 * np.array([2.0, 1.0, 2.0]) / 3.0
    fn(outside, corner, center, rot, half, out)
    np.testing.assert_allclose(out, [2 / 3, 1 / 3, 2 / 3], atol=1e-12)
    fn(corner, corner, center, rot, half, out)
    box_sdf(corner, center, rot, half, grad)
    np.testing.assert_array_equal(out, grad)

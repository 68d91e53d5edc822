"""The Eq. 13 wall against hand values, the native contact's mass dependence, and the impact peak
against the closed form v_n sqrt(Ks m_eff)."""

import dataclasses

import mujoco
import numpy as np
import pytest

import vphri_mj
from vphri_mj.config import WallConfig
from vphri_mj.plant import Plant
from vphri_mj.simulation import wall_force_now
from vphri_mj.wall import WallSetup

BALL = """
<mujoco>
  <option timestep="0.001" gravity="0 0 0"/>
  <default>
    <default class="wall">
      <geom type="box" contype="0" conaffinity="1" condim="1" solref="-75000 -50" solimp="0.95 0.95 0.001 0.5 2"/>
    </default>
  </default>
  <worldbody>
    <body name="ball">
      <joint name="j" type="slide" axis="1 0 0"/>
      <geom type="sphere" size="0.05" mass="{mass}" contype="1" conaffinity="0"/>
    </body>
    <body name="wall" mocap="true" pos="0.2 0 0"><geom name="wall" class="wall" size="0.1 0.5 0.5"/></body>
  </worldbody>
  <actuator><motor name="j" joint="j"/></actuator>
  <sensor>
    <contact subtree1="ball" body2="wall" data="found force torque dist pos normal" reduce="netforce" num="1"/>
  </sensor>
</mujoco>
"""
PEN, SPEED, KS, D = 0.002, 0.3, 20000.0, 40.0  # [m], [m/s] toward the wall, [N/m], [N s/m]


def wall_force(mass: float, contact_model: str) -> float:
    plant = Plant(mujoco.MjModel.from_xml_string(BALL.format(mass=mass)), joint_names=("j",))
    cfg = WallConfig(pos=(0.2, 0, 0), size=(0.1, 0.5, 0.5), contact_model=contact_model, stiffness=KS, damping=D)
    wall = WallSetup(plant.model, plant.data, cfg)
    plant.data.qpos[0] = 0.1 - 0.05 + PEN  # sphere surface PEN past the wall face at x = 0.1
    plant.data.qvel[0] = SPEED
    mujoco.mj_forward(plant.model, plant.data)
    force, norm = wall_force_now(plant, wall)
    assert force[0] < 0  # pushes the ball back, out of the wall
    return norm


def test_eq13_force_is_the_hand_value_and_independent_of_mass():
    expected = KS * PEN + D * SPEED  # 40 N + 12 N
    for mass in (1.0, 2.0):
        assert wall_force(mass, "eq13") == pytest.approx(expected, rel=1e-9)


def test_native_soft_contact_force_scales_with_mass():
    f1, f2 = wall_force(1.0, "native"), wall_force(2.0, "native")
    # MuJoCo's soft contact sets a reference acceleration; the force is mass times it.
    assert f2 / f1 == pytest.approx(2.0, rel=0.05)


def closed_form(result):
    """v_n sqrt(Ks m_eff) at first contact, computed here from the model and the recording."""
    cfg = result.config
    k = int(np.flatnonzero(result["n_contacts"] > 0)[0])
    sc = vphri_mj.Scenario(cfg)  # the case's model (armature follows the case)
    m, d = sc.plant.model, mujoco.MjData(sc.plant.model)
    d.qpos[:6], d.qvel[:6] = result["q"][k], result["qd"][k]
    mujoco.mj_forward(m, d)
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jacp, None, result["contact_point"][k], int(result["contact_body"][k]))
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)  # MuJoCo 4: (model, data, dst)
    jn = result["contact_normal"][k] @ jacp
    m_eff = 1.0 / (jn @ np.linalg.solve(full, jn))
    v_n = -(jn @ d.qvel)
    return v_n * np.sqrt(cfg.wall.stiffness * m_eff), m_eff


@pytest.fixture(scope="module")
def stiff_impacts():
    out = {}
    for case in ("A", "B"):
        cfg = vphri_mj.preset(f"paper-{case}")
        # Hand (75 N/mm, ISO/TS 15066): the impact sets the peak. No wall damping (the closed form
        # is for an undamped spring); 0.25 ms resolves the ~20 ms contact well (docs/paper-notes.md).
        cfg = dataclasses.replace(cfg, timestep=0.00025, duration=1.13,
                                  wall=dataclasses.replace(cfg.wall, stiffness=75000.0, damping=0.0))
        out[case] = vphri_mj.simulate(cfg)
    return out


@pytest.mark.parametrize("case", ["A", "B"])
def test_impact_peak_matches_closed_form(stiff_impacts, case):
    result = stiff_impacts[case]
    predicted, _ = closed_form(result)
    simulated = result.summary()["impact_peak_force_N"]
    assert simulated == pytest.approx(predicted, rel=0.15)
    assert result.summary()["impact_closed_form_peak_N"] == pytest.approx(predicted, rel=1e-6)


def test_case_b_lowers_the_effective_mass(stiff_impacts):
    _, m_a = closed_form(stiff_impacts["A"])
    _, m_b = closed_form(stiff_impacts["B"])
    # The armature behind the spring leaves only the links at the contact.
    assert m_b < 0.8 * m_a
    ratio = stiff_impacts["B"].summary()["impact_peak_force_N"] / stiff_impacts["A"].summary()["impact_peak_force_N"]
    assert ratio == pytest.approx(np.sqrt(m_b / m_a), rel=0.1)

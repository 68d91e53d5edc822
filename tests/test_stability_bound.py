"""The stability bound of the body part's contact: the lightest contact of the arm, over every point and normal.

run/stability.py bounds the Eq. 13 spring's mode, omega = sqrt(Ks / m_eff), on the arm's lightest contact. With the
force along the contact normal (sim/contact.contact_normal), a round geom's normal passes through its axis
segment, and the effective mass along it is smallest at an end of that segment (stability.segment_ends). Checked
here against a brute-force search over the surface of every arm geom of the UR3 in case B (no armature on the
links: the lightest contacts there are), and against the centre-of-geom estimate that it replaced, which was
55 % too heavy on the wrist 3 capsule (0.824 kg against 0.539 kg), so that omega dt read 0.30 for 0.37.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from vphri_mj.run import stability
from vphri_mj.run.simulate import Scenario
from vphri_mj.scenario.toml import load_scenario
from vphri_mj.sim.contact import effective_mass


def directions(n: int) -> np.ndarray:
    """n unit vectors spread over the sphere (a Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = math.pi * (1.0 + math.sqrt(5.0)) * k
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


@pytest.fixture(scope="module")
def scenario():
    return Scenario(load_scenario("ur3-pick-place-B-safety"))


def test_the_lightest_contact_is_at_an_end_of_a_geoms_axis(scenario):
    sc = scenario
    m = sc.plant.model
    d = mujoco.MjData(m)
    d.qpos[sc.plant.qpos_idx] = sc.cfg.trajectory.q0
    mujoco.mj_forward(m, d)
    wall = [mo for mo in stability.modes(sc) if mo["mode"].startswith("wall")][0]
    ks = sc.wall.parts[0].cfg.ks
    bound = ks / wall["omega_rad_s"] ** 2  # the mode's m_eff [kg]
    normals = directions(400)
    lightest, centre = math.inf, math.inf
    for i, g in enumerate(sc.wall.arm_geoms):
        body, h, radius = m.geom_bodyid[g], sc.wall.half_len[i], sc.wall.radius[i]
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        for s in np.linspace(-h, h, 9):
            foot = d.geom_xpos[g] + s * axis
            for n in normals:  # the contact point on the surface where the part's normal n meets it
                lightest = min(lightest, effective_mass(m, d, foot - radius * n, n, body))
        for n in normals:
            centre = min(centre, effective_mass(m, d, d.geom_xpos[g].copy(), n, body))
    assert lightest >= bound * (1.0 - 1e-9)  # no point of any geom is lighter than the bound
    assert lightest <= bound * 1.02  # and the bound is attained (to the sampling of the normals)
    assert bound == pytest.approx(0.539, abs=0.001)  # the wrist 3 capsule's end, at q0
    assert centre > 1.5 * bound  # the estimate at the geoms' centres was too heavy
    assert wall["omega_dt"] == pytest.approx(math.sqrt(ks / bound) * sc.cfg.timestep, rel=1e-12)
    assert wall["omega_dt"] < 0.5  # resolved accurately at 1 ms: the contact is not what diverged

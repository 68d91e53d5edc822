"""The peak TCP speed from the rows that can hold it (sim.peak.peak_speed): the bound it prunes with holds, and
the peak is the maximum over every row's flange speed, bit for bit, from a fraction of the rows."""

import mujoco
import numpy as np

from vphri_mj.analysis import pfl
from vphri_mj.sim import peak as speeds


def test_the_reach_bound_holds_at_random_configurations_and_speeds():
    """|J_site(q) qd| <= sum_j reach_j |qd_j| on the UR3 and the UR5e, 2000 random states each, and the bound is
    not loose beyond use (some state comes within 35 % of it)."""
    from vphri_mj import preset

    rng = np.random.default_rng(0)
    for name in ("paper-B", "ur5e-pick-place-A"):
        cfg = preset(name)
        model, kin = pfl.flange_model(cfg)
        reach = speeds.reach_bounds(model, kin.joint_ids, kin.site)
        assert reach is not None and np.all(reach >= 0)
        q = rng.uniform(-np.pi, np.pi, (2000, len(kin.qpos_idx)))
        qd = rng.normal(0.0, 1.0, q.shape)
        exact = pfl.flange_speeds(cfg, q, qd)
        bound = np.abs(qd) @ reach
        assert np.all(exact <= bound * (1 + speeds.BOUND_REL) + speeds.BOUND_ABS)
        assert np.max(exact / bound) > 0.65


def test_no_bound_for_a_chain_with_a_slide_joint():
    xml = """<mujoco><worldbody><body><joint type="slide" axis="1 0 0"/><geom size="0.1" mass="1"/>
             <body pos="0 0 0.5"><joint type="hinge"/><geom size="0.1" mass="1"/><site name="s" pos="0 0 0.3"/>
             </body></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    assert speeds.reach_bounds(m, [0, 1], 0) is None
    m2 = mujoco.MjModel.from_xml_string(xml.replace('type="slide" axis="1 0 0"', 'type="hinge" pos="0 0.2 0"'))
    # the hinge at 0.2 from the first body's origin: anchor -> origin 0.2, -> the second body 0.5, -> the site 0.3
    assert np.allclose(speeds.reach_bounds(m2, [0, 1], 0), [0.2 + 0.5 + 0.3, 0.3])


def test_the_peak_is_every_rows_maximum_from_a_fraction_of_the_rows(preset_run):
    """On paper-B and the UR3's pick and place: peak_speed equals flange_speeds(...).max() exactly, from at most
    a third of the rows; without a bound (or with a non-finite row) every row is computed."""
    for name in ("paper-B", "ur3-pick-place-B"):
        r = preset_run(name)
        q, qd = np.ascontiguousarray(r["q"]), np.ascontiguousarray(r["qd"])
        model, kin = pfl.flange_model(r.config)
        of_rows = pfl.speeds_of(model, kin, q, qd)
        computed = []

        def counted(rows):
            computed.append(len(rows))  # noqa: B023
            return of_rows(rows)  # noqa: B023 - called within this iteration only

        reach = speeds.reach_bounds(model, kin.joint_ids, kin.site)
        assert speeds.peak_speed(counted, q, qd, reach) == pfl.flange_speeds(r.config, q, qd).max()
        assert sum(computed) < len(q) / 3
        computed.clear()
        qd_nan = qd.copy()
        qd_nan[-1, 0] = np.nan
        of_rows = pfl.speeds_of(model, kin, q, qd_nan)
        assert np.isnan(speeds.peak_speed(counted, q, qd_nan, reach)) and sum(computed) == len(q)
        assert r.summary()["peak_tcp_speed_mm_s"] == round(1000.0 * float(pfl.flange_speeds(r.config, q, qd).max()), 3)

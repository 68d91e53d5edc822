"""Body parts: clamped and transient mounts, several per scene, against ISO/TS 15066's own model.

The reference is the standard's two-body model of a transient contact: the arm's effective mass m_R at
the contact point and the body part's m_H, coupled by the tissue spring k, meet at the relative speed
v_rel; with undamped tissue and nothing else acting during the contact, energy conservation in the
relative coordinate gives the peak force F = v_rel sqrt(k mu), mu = (1/m_R + 1/m_H)^-1.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import mujoco
import numpy as np
import pytest

import vphri_mj
from vphri_mj import resolve
from vphri_mj.analysis.summary import BodyPartSummary, Summary
from vphri_mj.core.errors import ConfigError
from vphri_mj.human import iso
from vphri_mj.run import scene as bodies
from vphri_mj.run.scene import scenario_model
from vphri_mj.scenario.config import ScenarioConfig
from vphri_mj.scenario.parts import BodyConfig
from vphri_mj.scenario.toml import load_scenario, scenario_from_dict
from vphri_mj.scenario.write import flatten, scenario_to_toml, unflatten

#: The paper scenario's first contact: the point on the wall's face the arm meets (wrist 1), and the
#: wall's outward normal there (paper-B's recording, t = 1.079 s).
POINT = np.array([0.15676, -0.27440, 0.33661])
NORMAL = np.array([-0.86852, -0.49566, 0.0])
#: A hand-sized box (half extents [m]: 18 x 9 cm palm, 4 cm thick), turned like the paper's wall so
#: that its 4 cm side faces the arm, its face where the wall's was.
HAND = {"size": [0.09, 0.02, 0.045], "euler": [0.0, 0.0, -1.0522],
        "pos": (POINT - 0.02 * NORMAL).round(4).tolist(), "body_region": "hand", "damping": 0.0}


def hand_scenario(case: str, mount: str, **more) -> ScenarioConfig:
    sets = {f"wall.{k}": v for k, v in {**HAND, "mount": mount, **more}.items()}
    return resolve(load_scenario(f"paper-{case}", sets)).config


def part(summary: Summary, name: str = "wall") -> BodyPartSummary:
    return summary.part(name)


@pytest.mark.parametrize("case", ["A", "B"])
def test_transient_peak_matches_the_two_body_closed_form(case):
    """A transient hand, undamped tissue: the peak against v_rel sqrt(k mu).

    Conditions for the formula: nothing but the tissue acts on the masses during the contact.
    The hand's contact is the shortest of Annex A's regions (half period pi sqrt(mu / k) = 8.3 ms
    here), shorter than the detection delay (no freeze during the rise) and than the PD's response,
    so the controller adds little. Measured residual (sim / closed form - 1, scripts/closed_form_table.py):
    A 1.9 %, B 1.0 % at dt = 1 ms, and 1.3 % / 0.9 % at dt = 0.25 ms: it hardly shrinks with dt, so it
    is not the integrator but two forces the closed form leaves out: the part's hold, whose damper
    pulls the hand back with 3.3-3.5 % of the peak (2.1-2.2 N; without it B's residual is -0.1 % and
    A's 1.0 %: test_the_holding_damper_is_the_residual_in_case_B), and in A the PD pushing the arm
    along the still-moving reference during the rise (the other half of A's). The tolerance, 3 %, is
    1.5x the largest measured residual, whatever its cause; a wrong mass model is far outside it (m_H
    doubled: mu 1.8x, the peak +33 %; m_H left out, i.e. clamped: 3.2x in A, 2.7x in B). Where the
    formula stops holding: test_closed_form_fails_for_long_contacts."""
    s = vphri_mj.simulate(hand_scenario(case, "transient")).summary_record
    p = part(s)
    assert p.mount == "transient" and p.human_effective_mass_kg == iso.region("hand").mass_kg
    mu = 1.0 / (1.0 / p.robot_effective_mass_kg + 1.0 / p.human_effective_mass_kg)
    assert p.reduced_mass_kg == pytest.approx(mu, rel=1e-12)
    expected = p.approach_speed_m_s * math.sqrt(75_000.0 * mu)  # Annex A: the hand's 75 N/mm
    assert p.closed_form_peak_N == pytest.approx(expected, rel=1e-12)
    assert p.impact_peak_force_N == pytest.approx(expected, rel=0.03)
    # The same contact clamped: the support does not yield, mu = m_R, and the peak is sqrt(m_R / mu)
    # times higher (the closed form's ratio for the hand: 3.2 in A, 2.7 in B, B's m_R being lighter).
    c = part(vphri_mj.simulate(hand_scenario(case, "clamped")).summary_record)
    assert c.reduced_mass_kg == pytest.approx(c.robot_effective_mass_kg)
    assert c.human_effective_mass_kg is None
    ratio = c.impact_peak_force_N / p.impact_peak_force_N
    assert ratio == pytest.approx(math.sqrt(c.reduced_mass_kg / p.reduced_mass_kg), rel=0.05)


def test_the_holding_damper_is_the_residual_in_case_B():
    """The transient hand's hold (WallConfig.hold_gains: k_h = m_H w_h^2, c_h = 2 m_H w_h, w_h = 2 pi x
    1 Hz) at the impact peak, from the record. At the peak the relative speed is zero: the hand moves
    with the arm at the common velocity v_c = v_rel mu / m_H, so the damper's force is c_h v_c =
    2 w_h mu v_rel, a share 2 w_h sqrt(mu / k) of the closed-form peak v_rel sqrt(k mu): 3.3 % for
    the hand (measured 3.5 %; the tolerance, 15 % of the share, covers the arm being driven rather
    than free). The spring's share is k_h x / F with x below a millimetre: under 1e-3. With the
    damper taken out (hold_damping_ratio = 0), B's peak meets the closed form: measured -0.1 % at
    1 ms (+0.2 % at 0.25 ms); the tolerance 0.5 % is 5x that, and half the 1.0 % residual the damper
    leaves, so the test fails if the excess were the PD's (which the damper's removal would not
    touch)."""
    cfg = hand_scenario("B", "transient")
    r = vphri_mj.simulate(cfg)
    p = part(r.summary_record)
    k_h, c_h = cfg.wall.hold_gains
    m_h, w_h = iso.region("hand").mass_kg, 2 * math.pi * 1.0
    assert (k_h, c_h) == pytest.approx((m_h * w_h**2, 2 * m_h * w_h))
    x, f = r["wall_position"], r["wall_force_norm"]
    first = int(np.flatnonzero(f > 0)[0])
    k = first + int(np.argmax(f[first:first + int(np.flatnonzero(f[first:] <= 0)[0])]))
    assert f[k] == pytest.approx(p.impact_peak_force_N)
    v = (x[k + 1] - x[k - 1]) / (2 * cfg.timestep)
    spring = k_h * np.linalg.norm(x[k] - np.asarray(cfg.wall.pos))
    damper = c_h * np.linalg.norm(v)
    share = 2 * w_h * math.sqrt(p.reduced_mass_kg / p.stiffness_N_per_m)
    assert 0.02 < share < 0.05
    assert damper / f[k] == pytest.approx(share, rel=0.15)
    assert spring / f[k] < 1e-3
    undamped = part(vphri_mj.simulate(hand_scenario("B", "transient", hold_damping_ratio=0.0)).summary_record)
    assert undamped.impact_peak_force_N == pytest.approx(undamped.closed_form_peak_N, rel=0.005)
    assert p.impact_peak_force_N / p.closed_form_peak_N - 1 > 0.005  # with it, the excess


@pytest.mark.slow
def test_closed_form_fails_for_long_contacts():
    """Where the two-body formula stops holding: a longer contact (heavier, softer regions) gives the
    controller time to push. Case A, transient, undamped: the residual grows with the contact's half
    period, from 1.9 % for the hand (8 ms) to 6.2 % for the upper arm (25 ms); it is the same at dt =
    0.25 ms (6.3 %, scripts/closed_form_table.py), so it is physics the formula leaves out, not
    discretisation. Part of it is the hold's damper (its share of the peak, 4 f_h x the half period,
    grows with the contact too: 0.9 of the hand's 1.9 points, 2.0 of the upper arm's 6.2); without it
    the residual still grows, 1.0 % to 4.2 %: the PD's push."""
    out = {}
    for region in ("hand", "upper_arm"):
        p = part(vphri_mj.simulate(hand_scenario("A", "transient", body_region=region)).summary_record)
        half_period = math.pi * math.sqrt(p.reduced_mass_kg / p.stiffness_N_per_m)
        out[region] = (half_period, p.impact_peak_force_N / p.closed_form_peak_N - 1.0)
    assert out["upper_arm"][0] > 2.5 * out["hand"][0]
    assert out["upper_arm"][1] > 2.0 * out["hand"][1] > 0  # the sim is above: the PD adds force
    assert out["upper_arm"][1] > 0.04


def test_newtons_third_law_on_the_transient_part():
    """The part moves by exactly the reaction of the force it exerts on the arm: its recorded centre
    obeys m_H x'' = -F - k_h x - c x' (semi-implicit Euler: x_{k+1} - 2 x_k + x_{k-1} = dt^2 a_k). The
    holding spring and damper are the only other forces, and they are evaluated here from the record
    too, so the check is to rounding (MuJoCo's implicit damping changes c x' by c dt / m_H = 6e-2
    relative of a term that is itself below 1e-2 of F near the peak: 2e-3 N at most)."""
    cfg = hand_scenario("B", "transient")
    r = vphri_mj.simulate(cfg)
    dt, m_h = cfg.timestep, iso.region("hand").mass_kg
    k_h, c_h = cfg.wall.hold_gains
    x, f = r["wall_position"], r["wall_force"]
    x0 = np.asarray(cfg.wall.pos)
    touching = np.flatnonzero(r["wall_force_norm"] > 1.0)
    assert touching.size > 5
    for k in touching[1:-1]:
        a = (x[k + 1] - 2 * x[k] + x[k - 1]) / dt**2
        v = (x[k + 1] - x[k]) / dt
        hold = -k_h * (x[k] - x0) - c_h * v
        np.testing.assert_allclose(m_h * a, -f[k] + hold, atol=5e-3 + 1e-6 * np.abs(f[k]).max())


def test_clamped_wall_is_the_single_wall_of_before():
    """[wall] mount = "clamped" is today's wall: its part record is the aggregate record, the model is
    the scene as it was (no edit of the spec), the summary's top-level verdict is the part's."""
    cfg = vphri_mj.preset("paper-B")
    assert cfg.wall.mount == "clamped" and not bodies.needs_spec(cfg)
    r = vphri_mj.simulate(cfg)
    for col, aggregate in (("force", "contact_force"), ("force_norm", "contact_force_norm"),
                           ("penetration", "penetration"), ("point", "contact_point"), ("normal", "contact_normal"),
                           ("body", "contact_body")):
        np.testing.assert_array_equal(r[f"wall_{col}"], r[aggregate])
    s = r.summary_record
    assert s.worst_body_part == "wall" and len(s.body_parts) == 1
    p = s.body_parts[0]
    assert p.peak_contact_force_N == s.peak_contact_force_N
    assert p.closed_form_peak_N == pytest.approx(s.impact_closed_form_peak_N, rel=1e-12)


def flange_body_at(cfg: ScenarioConfig, t: float, body: str) -> np.ndarray:
    """Where an arm body is at time t of the unfrozen motion (forward kinematics of the reference)."""
    from vphri_mj.robots.motion import reference

    m, d, qi = scenario_model(cfg)
    d.qpos[qi] = reference(cfg, np.array([t]))[0]
    mujoco.mj_kinematics(m, d)
    return d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)].copy()


def test_several_body_parts_each_with_its_own_record():
    """Two halves of the hand-sized box, one above the other where the wall's face was: a clamped hand
    (upper) and a transient lower arm (lower). The wrist meets both at once. Each part has its own
    force record and verdict (its own region's limits); the aggregate force is their sum at every
    step; the worst is the part furthest over (or nearest to) its limits; the clamped part never
    moves, the transient one is pushed away."""
    base = hand_scenario("A", "clamped", damping=20.0)
    doc = unflatten(flatten(base))
    centre = np.asarray(doc["wall"]["pos"])
    half = [0.09, 0.02, 0.0225]
    doc["wall"].update(pos=(centre + [0, 0, half[2]]).round(4).tolist(), size=half)
    doc["body"] = [{"name": "forearm", "body_region": "lower_arm", "mount": "transient", "damping": 20.0,
                    "pos": (centre - [0, 0, half[2]]).round(4).tolist(), "size": half, "euler": doc["wall"]["euler"]}]
    cfg = resolve(scenario_from_dict(doc)).config
    assert [n for n, _ in cfg.body_parts] == ["wall", "forearm"]
    r = vphri_mj.simulate(cfg)
    both = (r["wall_force_norm"] > 0) & (r["forearm_force_norm"] > 0)
    assert both.sum() >= 10  # touched at once at the first touch (measured: 14 steps; the free part then recoils)
    # Both push along the face they make together, the wall's face normal, not along the seam's inner faces
    # (+-z: before the contact normal was the witness direction, the two halves squeezed the wrist between them).
    # (measured: within 1.4 mrad of it; the seam's edges tilt it that little where the wrist reaches them)
    face = r["wall_normal"][np.flatnonzero(both)[0]]
    assert abs(face[2]) < 0.01
    for name in ("wall", "forearm"):
        np.testing.assert_allclose(r[f"{name}_normal"][both], np.broadcast_to(face, (both.sum(), 3)), atol=0.01)
    np.testing.assert_allclose(r["wall_force"] + r["forearm_force"], r["contact_force"], atol=1e-9)
    s = r.summary_record
    hand, arm = part(s, "wall"), part(s, "forearm")
    assert arm.mount == "transient" and arm.iso_transient_limit_N == iso.region("lower_arm").transient_N
    assert hand.mount == "clamped" and hand.iso_transient_limit_N == iso.region("hand").transient_N
    for p in (hand, arm):
        assert p.peak_contact_force_N == pytest.approx(r[f"{p.name}_force_norm"].max())
        assert p.peak_over_transient_limit == pytest.approx(p.peak_contact_force_N / p.iso_transient_limit_N)
    score = {p.name: max(p.peak_over_transient_limit, p.final_contact_force_N / p.iso_quasi_static_limit_N)
             for p in (hand, arm)}
    assert s.worst_body_part == max(score, key=score.get)
    worst = part(s, s.worst_body_part)
    assert s.peak_over_transient_limit == worst.peak_over_transient_limit
    assert s.body_region == worst.body_region
    assert hand.max_displacement_m == 0.0 and arm.max_displacement_m > 0.005


def test_body_tables_load_check_and_round_trip(tmp_path):
    text = """
name = "two"
[trajectory]
q0 = [1.2, -1.2, 1.4, -1.97, -1.5708, 0.0]
qf = [2.2, -1.2, 1.4, -1.57, -1.5708, 0.0]
[[body]]
name = "hand"
mount = "transient"
pos = [0.5, 0.5, 0.3]
size = [0.09, 0.02, 0.045]
[[body]]
name = "chest"
body_region = "chest"
pos = [-0.5, 0.5, 0.3]
"""
    f = tmp_path / "two.toml"
    f.write_text(text)
    cfg = resolve(load_scenario(f, {"body.hand.human_mass": 0.8})).config
    assert not cfg.wall.enabled  # [[body]] without [wall]: no default wall
    assert [(n, p.mount) for n, p in cfg.body_parts] == [("hand", "transient"), ("chest", "clamped")]
    assert cfg.bodies[0].m_h == 0.8 and cfg.bodies[1].m_h == iso.region("chest").mass_kg
    back = resolve(scenario_from_dict(tomllib.loads(scenario_to_toml(cfg)))).config
    assert back == cfg
    assert resolve(scenario_from_dict(unflatten(flatten(cfg)))).config == cfg
    m, d, _ = scenario_model(cfg)
    hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "body_hand")
    assert m.body_dofnum[hand] == 3 and m.body_mass[hand] == pytest.approx(0.8) and m.body_gravcomp[hand] == 1
    assert m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "body_chest")] >= 0
    r = vphri_mj.simulate(cfg)  # both out of reach: no contact, both records zero
    assert r.summary_record.body_parts[0].peak_contact_force_N == 0.0


@pytest.mark.parametrize("doc, message", [
    ({"body": [{"pos": [0, 0, 1]}]}, "every [[body]] needs a name"),
    ({"body": [{"name": "wall"}]}, "'wall' is the [wall] section's body part"),
    ({"body": [{"name": "a"}, {"name": "a"}]}, "two [[body]] tables are named 'a'"),
    ({"body": [{"name": "../x"}]}, "is not a valid name"),
    ({"body": [{"name": "a", "mount": "floating"}]}, "body.a.mount: must be one of 'clamped', 'transient'"),
    ({"body": [{"name": "a", "human_mass": -1.0}]}, "body.a.human_mass: must be > 0.0"),
    ({"body": [{"name": "a", "contact_model": "native"}]}, "needs the [wall] to be the scene's only body part"),
    ({"body": [{"name": "a", "stifness": 1.0}]}, "unknown key 'body.a.stifness'; did you mean 'stiffness'?"),
    ({"body": {"name": "a"}}, "expected [[body]] tables"),
    ({"wall": {"mount": "transient", "hold_frequency": 0.0}}, "wall.hold_frequency: must be > 0.0"),
])
def test_bad_body_parts_are_refused(doc, message):
    full = {"trajectory": {"q0": [1.2, -1.2, 1.4, -1.97, -1.5708, 0.0], "qf": [2.2, -1.2, 1.4, -1.57, -1.5708, 0.0]},
            **doc}
    with pytest.raises(ConfigError, match=None) as info:
        resolve(scenario_from_dict(full))
    assert message in str(info.value)


def test_a_part_the_arm_starts_inside_is_refused():
    cfg = vphri_mj.preset("paper-B")
    start = flange_body_at(cfg, 0.0, "wrist_1_link")
    bad = dataclasses.replace(cfg, bodies=(BodyConfig(name="hand", pos=tuple(start), size=(0.05, 0.05, 0.05)),))
    with pytest.raises(ConfigError, match=r"body.hand.pos: the body part 'hand' .* the arm starts inside it"):
        vphri_mj.simulate(bad)


def test_transient_stability_uses_the_reduced_mass():
    """A transient part's tissue mode is sqrt(k / mu), faster than the clamped sqrt(k / m_R). With k =
    4e6 N/m: clamped against the lightest arm contact (wrist 3, 2.12 kg) 1372 rad/s, stable at 1 ms
    (largest stable dt 1.46 ms); a 0.05 kg transient part (mu = 0.0488 kg) 9049 rad/s, stable only
    below 0.22 ms, so the 1 ms run is refused."""
    cfg = hand_scenario("A", "transient", human_mass=0.05, stiffness=4e6)
    with pytest.raises(ConfigError, match=r"wall \(Ks = 4e\+06 N/m.*m_H = 0.05 kg: mu = 0.0"):
        vphri_mj.simulate(cfg)
    vphri_mj.Scenario(hand_scenario("A", "clamped", stiffness=4e6)).check()  # clamped: sqrt(k / m_R) passes


@pytest.mark.parametrize("case", ["A", "B"])
def test_a_pushed_hand_is_clamped_by_the_chest_behind_it(case):
    """paper-A-hand-chest / paper-B-hand-chest: the paper's estimator misses the light hand's first
    impact, the arm pushes the free hand across the 10 cm gap onto the chest, and the chest stops it:
    the free contact becomes a clamping. From the moment the hand reaches the chest's face it stays
    there (its travel along the push within the gap plus the soft part-part contact's few mm), and at
    the end the arm still presses on it: by Newton's law on the hand along the push, m_H x'' = P -
    F_chest - k_h x - c_h x' (P the arm's push, k_h, c_h its weak hold), the chest carries nearly all
    of the push (the hold takes k_h x = 2.4 N of it). Without the chest the same push carries the hand
    on, well past where the chest's face was."""
    cfg = vphri_mj.preset(f"paper-{case}-hand-chest")
    push = -NORMAL
    hand = np.array(cfg.wall.pos)
    chest_body = cfg.bodies[0]
    gap = float((np.array(chest_body.pos) - hand) @ push) - cfg.wall.size[1] - chest_body.size[1]
    r = vphri_mj.simulate(cfg)
    dt = cfg.timestep
    x = r["wall_position"] - r["wall_position"][0]
    travel = x @ push
    k_reach = int(np.flatnonzero(travel >= gap - 0.002)[0])  # the hand's face meets the chest's
    detection = r.summary_record.detection_time_s
    assert detection is None or detection > r.t[k_reach]  # the first impact went undetected
    assert np.all(np.abs(travel[k_reach:] - gap) < 0.005)  # pinned at the chest's face to the end
    v = np.gradient(x, dt, axis=0) @ push
    a = np.gradient(np.gradient(x, dt, axis=0), dt, axis=0) @ push
    k_h, c_h = cfg.wall.hold_gains
    p_arm = -(r["wall_force"] @ push)  # wall_force is the hand's force on the arm
    chest = p_arm - cfg.wall.m_h * a - k_h * travel - c_h * v  # Newton on the hand: the chest's share
    last = r.t > cfg.duration - 0.5
    assert p_arm[last].mean() > 5.0 * (k_h * travel[last]).mean()  # far more than the hold can take
    assert chest[last].mean() > 0.8 * p_arm[last].mean()
    alone = vphri_mj.simulate(dataclasses.replace(cfg, bodies=()))
    assert ((alone["wall_position"] - alone["wall_position"][0]) @ push).max() > gap + 0.05

def test_a_free_mass_on_a_clamped_part_is_said_to_have_no_effect(caplog):
    """human_mass is the free mass of a transient part; on a clamped one it changes nothing, and the run says so
    (a warning, which a sweep counts per message) instead of ignoring it."""
    import logging

    with caplog.at_level(logging.WARNING, logger="vphri_mj"):
        vphri_mj.Scenario(hand_scenario("A", "clamped", human_mass=0.6))
    assert [r.getMessage() for r in caplog.records] == [
        'wall.human_mass = 0.6 kg has no effect: the part is clamped (mount = "clamped"); it is the free mass of a '
        'transient part (mount = "transient")']
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="vphri_mj"):
        vphri_mj.Scenario(hand_scenario("A", "transient", human_mass=0.6))
    assert caplog.records == []

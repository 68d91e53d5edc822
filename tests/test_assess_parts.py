"""`vphri assess` of a task scenario without body parts (issue 23): every Annex A region, both mounts, at the
risk map's positions along the task (vphri_mj.studies.assess.parts), one run each. The positions against the
risk map's own grid and the flange path; the whole assessment on the short place task of tests/test_assess.py
with its hand removed, two regions x two mounts at one position, case A, checked run by run."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest
from synthetic_runs import synthetic
from test_assess import short_place_task

import vphri_mj
from vphri_mj import resolve
from vphri_mj.core.errors import ConfigError
from vphri_mj.human.iso import REGIONS
from vphri_mj.robots.path import flange_path
from vphri_mj.studies.assess import parts as P
from vphri_mj.studies.assess.search import Verdict
from vphri_mj.studies.assess.write import write_assessment

RISK_MAP = Path(vphri_mj.__file__).parent / "sweeps" / "risk-map.toml"


def without_parts():
    cfg = short_place_task()
    return resolve(dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, enabled=False))).config


def test_the_positions_are_the_risk_map_s_along_the_task():
    """The built-in risk map names robots.path's positions (along = "risk-map"), the one list assess places its
    parts at; the sweep reads the name as those numbers, and refuses a name it does not know, naming the field."""
    from vphri_mj.robots.path import RISK_MAP_ALONG
    from vphri_mj.studies.sweep.grid import parse_grid

    axis = next(a for a in tomllib.loads(RISK_MAP.read_text())["axis"] if a["key"] == "wall.pos")
    assert axis["grid"]["along"] == "risk-map"
    assert parse_grid(axis["grid"], "axis 1")["along"] == RISK_MAP_ALONG == P.ALONG
    assert P.GRID == tuple((a, 0.0, 0.0) for a in RISK_MAP_ALONG)
    with pytest.raises(ConfigError, match=r"axis 1: grid.along = 'pick' is no named list of positions \(named: "
                                          r"'risk-map'\)"):
        parse_grid({"along": "pick"}, "axis 1")


def test_every_region_and_mount_on_the_flange_path():
    """6 positions x 12 regions x 2 mounts = 144 parts, uniquely named; each centre on the flange path: on the
    polyline through its samples (place interpolates between them), to the micrometre it is rounded to."""
    cfg = resolve(vphri_mj.preset("ur3-pick-place-B")).config
    parts = P.generated_parts(cfg)
    assert len(parts) == len(P.ALONG) * len(REGIONS) * 2 == 144
    assert len({p.name for p in parts}) == 144
    assert {(p.body_region, p.mount) for p in parts} == {(r, m) for r in REGIONS for m in ("clamped", "transient")}
    path = flange_path(cfg)
    a, d = path[:-1], np.diff(path, axis=0)
    for p in parts:
        x = np.asarray(p.pos)
        w = np.clip(np.einsum("ij,ij->i", x - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-30), 0.0, 1.0)
        assert np.linalg.norm(a + w[:, None] * d - x, axis=1).min() < np.sqrt(3) * 0.5e-6 + 1e-9
        assert p.euler[:2] == (0.0, 0.0)  # upright, turned about z only
        assert p.overrides()["wall.enabled"] is True


def test_bad_regions_mounts_and_positions_name_the_field():
    cfg = without_parts()
    with pytest.raises(ConfigError, match=r"assess.regions: 'elbow' is not an ISO/TS 15066 Annex A region"):
        P.generated_parts(cfg, regions=("elbow",))
    with pytest.raises(ConfigError, match=r"assess.mounts: 'glued' is not one of clamped, transient"):
        P.generated_parts(cfg, mounts=("glued",))
    with pytest.raises(ConfigError, match=r"assess.grid: along = 1.5 is not a fraction"):
        P.generated_parts(cfg, grid=((1.5, 0.0, 0.0),))


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    cfg = without_parts()
    parts = P.generated_parts(cfg, grid=((0.5, 0.0, 0.0),), regions=("hand", "lower_arm"))
    out = tmp_path_factory.mktemp("assess-parts") / "out"
    return cfg, parts, write_assessment(cfg, out, cases=("A",), tol=0.3, parts=parts)


def test_each_search_holds_for_every_part_it_counts(generated):
    """Each part of a segment's search is safe at every scale it ran at or below the answer and, for the
    part that bounds it, not safe at the bound, within the tolerance above the answer; a part untouched in a
    segment at the scenario's speeds is not run in its search."""
    cfg, parts, (out, doc, _) = generated
    assert doc["generated_parts"]["count"] == 4 and [p["name"] for p in doc["body_parts"]] == [p.name for p in parts]
    for seg in doc["segments"]:
        c = seg["cases"]["A"]
        if c["status"] == "not-reached":
            assert c["runs"] == 0 and c["parts_reached"] == 0
            continue
        assert 0 <= c["parts_searched"] <= c["parts_reached"] <= 4
        ran = {e["run"].rsplit(":", 1)[1] for e in c["evaluations"]}
        assert len(ran) <= c["parts_searched"]
        safe = c["highest_safe_scale"]
        if safe is not None:
            assert all(e["verdict"] == Verdict.SAFE for e in c["evaluations"] if e["scale"] <= safe)
        if c["status"] == "found":
            assert c["bounded_by"]["verdict"] != "safe" and 0 < c["bounded_by"]["scale"] - safe <= 0.3 + 1e-12


def test_a_free_lower_arm_held_at_its_reach_is_safe_where_it_was_invalid(generated):
    """At 0.05 the free lower arm was carried past 0.25 m and its run invalid (part travel), so segment 0 had no
    safe scale; held at its reach by the end stop it is a clamped part, safe there, and segment 0 has a highest
    safe scale: 0.2875, bounded by the clamped hand at 0.525 (1.02 x its transient limit). Before Eq. 13's force
    took the contact normal at the box's edges it was 0.05 (the hand, clamped, at 1.34 x at 0.2875; now 0.67 x)."""
    _, _, (out, doc, _) = generated
    c = doc["segments"][0]["cases"]["A"]
    arm = [e for e in c["evaluations"] if e["run"].endswith("lower_arm-transient-0.5")]
    assert arm and all(e["verdict"] == Verdict.SAFE for e in arm)
    assert c["status"] == "found" and c["highest_safe_scale"] == pytest.approx(0.2875)
    assert c["bounded_by"]["run"].endswith("hand-clamped-0.5") and c["bounded_by"]["scale"] == pytest.approx(0.525)


@pytest.fixture(scope="module")
def synthetic_generated(tmp_path_factory):
    """ur5e_to_the_place without its hand, a clamped hand and lower arm generated at mid-path, case B, on synthetic
    runs (tests/synthetic_runs.py): the hand touches segments 1, 2 and 4, the lower arm segment 4 only."""
    from test_assess_refine import ur5e_to_the_place

    with pytest.MonkeyPatch.context() as mp:
        synthetic(mp)
        cfg = ur5e_to_the_place()
        cfg = resolve(dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, enabled=False))).config
        parts = P.generated_parts(cfg, grid=((0.5, 0.0, 0.0),), regions=("hand", "lower_arm"), mounts=("clamped",))
        out = tmp_path_factory.mktemp("assess-parts-synthetic") / "out"
        return parts, write_assessment(cfg, out, cases=("B",), parts=parts)


def test_a_refinement_never_raises_a_segment_s_value(synthetic_generated):
    """Segment 4 is bounded by the lower arm (2/3 with segment 2 at the scenario's 0.5); the recommendation's
    re-run is over a limit for the hand only (in segment 2, whose neighbour now runs at 1.0), so the refinement
    searches only the hand, in every segment the hand's re-run touched: in segment 4 the hand is safe at every
    scale. That answers for the hand only: segment 4 keeps the lower arm's value, decided by the search, in the
    recommendation and recommended.toml (before rounds.py, a refinement's value replaced the first round's)."""
    parts, (out, doc, a) = synthetic_generated
    hand, arm = (p.name for p in parts)
    refined = {r["segment"]: r for r in doc["refinements"]}
    assert sorted(refined) == [1, 2, 4]
    assert {e["run"].rsplit(":", 1)[1] for seg in doc["segments"] for e in seg["cases"]["B"]["evaluations"]
            if e["round"] != "search"} == {hand}  # only the part over a limit is searched again
    r = refined[4]
    assert r["highest_safe_scale"] == 1.0 and r["bounded_by"] is None  # the hand alone: the whole bracket safe
    assert r["now"] == r["was"] == pytest.approx(2 / 3, abs=0.05) and r["was"] <= 2 / 3
    c = doc["segments"][4]["cases"]["B"]
    assert c["decided_by"] == "search" and c["bounded_by"]["run"].endswith(arm)
    assert doc["segments"][4]["recommended_scale"] == r["was"] == a.recommended_config.task.segment_speed_scales[4]
    assert refined[2]["now"] < refined[2]["was"]  # the refinement lowers where it finds less
    for r in doc["refinements"]:
        assert r["now"] is None or (r["was"] is not None and r["now"] <= r["was"]), r


def test_every_run_is_counted_once_and_the_verdicts_follow_the_runs(generated):
    cfg, parts, (out, doc, a) = generated
    tally = doc["run_counts"]
    assert sum(t["valid"] + t["invalid"] for t in tally) == doc["runs"]
    assert {t["body_part"] for t in tally} == {p.name for p in parts}
    final = doc["recommended_run"]["A"]
    worst = final["worst_episodes"]
    assert [w["body_part"] for w in worst] == [p.name for p in parts]
    assert final["safe"] == all(w["valid"] and w["within_limits"] is not False for w in worst)
    # The screening runs: every part once at the scenario's scales, before any search.
    assert doc["generated_parts"]["screening_runs"] == 4
    for name in ("assessment.json", "segment_speeds.csv", "recommended.toml", "report.html", "report.md",
                 "risk-map.png"):
        assert (out / name).is_file()
    # recommended.toml keeps the scenario without body parts: the parts are the assessment's, not the cell's.
    again = resolve(vphri_mj.load_scenario(out / "recommended.toml")).config
    assert again.body_parts == ()


def test_forward_kinematics_in_threads_is_each_thread_s_own():
    """assess resolves scenarios in its search threads at once, and every resolve checks task.joints by the
    robot's cached Kinematics: four threads each computing one waypoint's flange 3000 times get exactly the
    value computed alone (one MjData shared by the threads gave about 1.5 % wrong, and a random failing
    task.joints check of assess; each thread now has its own)."""
    import threading

    from vphri_mj.robots.kinematics import kinematics
    from vphri_mj.robots.registry import robot

    cfg = resolve(vphri_mj.preset("ur3-pick-place-B")).config
    kin = kinematics(robot(cfg.robot.model, cfg.robot.joints, cfg.robot.flange_site, cfg.robot.torque_limit))
    qs = [np.asarray(q) for q in cfg.task.joints[:4]]
    want = [kin.flange(q)[0] for q in qs]
    wrong = [0] * len(qs)

    def work(k):
        for _ in range(3000):
            wrong[k] += not np.array_equal(kin.flange(qs[k])[0], want[k])

    threads = [threading.Thread(target=work, args=(k,)) for k in range(len(qs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert wrong == [0] * len(qs)


def test_parts_csv_and_the_region_table_give_each_part_at_the_recommendation(synthetic_generated):
    """parts.csv: one row per generated part and case, its worst episode at the recommended speeds beside its
    region's four limits; the body's verdict table one row per region and mount with that worst, the appendix's
    each criterion's; the synthetic ratios at the recommendation (tests/synthetic_runs.py): the hand's in segment 2
    s2 (1 + s1) / 1.2, the lower arm's in segment 4 1.5 s4 / (0.5 + s2)."""
    import csv

    from vphri_mj.human import iso

    parts, (out, doc, a) = synthetic_generated
    rows = list(csv.DictReader((out / "parts.csv").open()))
    assert [(r["body_part"], r["case"]) for r in rows] == [(p.name, "B") for p in parts]
    s = a.recommended_config.task.segment_speed_scales
    want = {"hand": s[2] * (1 + s[1]) / 1.2, "lower_arm": 1.5 * s[4] / (0.5 + s[2])}
    for r in rows:
        assert float(r["ratio"]) == pytest.approx(want[r["body_region"]], rel=1e-12)
        assert float(r["transient_limit_N"]) == iso.transient_limit_N(r["body_region"], "clamped")
        assert float(r["transient_peak_N"]) == pytest.approx(float(r["ratio"]) * float(r["transient_limit_N"]))
        assert (r["valid"], r["trapped"], r["governing_limit"]) == ("True", "False", "force transient")
    md = (out / "report.md").read_text()
    body = md.split("## Verdicts per body region and mount")[1].split("## Speeds per segment and case")[0]
    for region in ("hand", "lower_arm"):
        line = next(x for x in body.splitlines() if x.startswith(f"| {region.replace('_', chr(92) + '_')}, clamped |"))
        assert f"| within {want[region]:.2f}\u00a0x F trans. at 0.5 |" in line
    assert "parts.csv" in body and "## Appendix: verdicts in detail" in md

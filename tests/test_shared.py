"""Shared pre-contact motion (studies/sweep/shared.py): a sweep gives the same table with and without
--full-runs, on a sample of the built-in risk map that has transient and clamped parts, cases A and B,
detections with the freeze, invalid runs and a diverged one; the grouping and the reach test's bound."""

from __future__ import annotations

import csv
import dataclasses
import math

import numpy as np
import pytest
from dask_cluster import local_cluster

from vphri_mj.run.simulate import Scenario
from vphri_mj.scenario.resolve import load_resolved
from vphri_mj.studies.sweep import shared
from vphri_mj.studies.sweep.session import run_sweep
from vphri_mj.studies.sweep.spec import sweep_from_dict

#: A sample of vphri_mj/sweeps/risk-map.toml: its base, grid and axes with fewer values (24 runs): at
#: along 0.15, 8 cm to the side, the arm starts inside the part (refused: an invalid run); at 0.55 and 8 cm
#: the arm passes the part without touching it (the free tail: those runs end at the last step the reach
#: test cannot rule out); the others are touched, with detections and the base's freeze in case A, case
#: B's yielding spring and B-physical's.
SAMPLE = {
    "name": "risk-sample", "base": "ur3-pick-place-B",
    "axis": [
        {"key": "wall.pos", "grid": {"along": [0.15, 0.55], "across": [-0.08, 0.0], "up": [0.0]}},
        {"key": "wall.body_region", "values": ["hand"]},
        {"key": "wall.mount", "values": ["transient", "clamped"]},
        {"key": "case", "values": ["A", "B", "B-physical"]},
        {"key": "task.speed_scale", "values": [0.5]},
    ],
}


def _rows(path):
    with open(path, newline="") as f:
        return {r.get("run_id") or r.get("x") or str(i): r for i, r in enumerate(csv.DictReader(f))}


def _equal(a: str, b: str) -> bool:
    """Table cells equal: text and integers exactly, floats within 1e-9 relative."""
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    return math.isclose(x, y, rel_tol=1e-9, abs_tol=0.0) or (math.isnan(x) and math.isnan(y))


def _same_tables(a_dir, b_dir) -> None:
    for table in ("results.csv", "risk_map.csv"):
        a, b = _rows(a_dir / table), _rows(b_dir / table)
        assert a.keys() == b.keys()
        for key in a:
            assert a[key].keys() == b[key].keys()
            for col in a[key]:
                assert _equal(a[key][col], b[key][col]), (table, key, col, a[key][col], b[key][col])


@pytest.mark.slow
def test_the_table_is_the_same_with_and_without_full_runs(tmp_path):
    sweep = sweep_from_dict(SAMPLE)
    shared_run = run_sweep(sweep, tmp_path / "shared", workers=1, log=lambda s: None)
    full_run = run_sweep(sweep, tmp_path / "full", workers=1, log=lambda s: None, full_runs=True)
    assert shared_run["complete"] and full_run["complete"]
    assert full_run["steps_skipped"] == 0 and full_run["runs_ended_early"] == 0
    assert shared_run["steps_run"] + shared_run["steps_skipped"] == full_run["steps_run"]  # the same runs ended
    assert shared_run["steps_skipped"] > 0.3 * full_run["steps_run"]  # the free motion before the contacts
    assert shared_run["runs_ended_early"] >= 2  # the runs the arm passes by: their free tail
    _same_tables(tmp_path / "shared", tmp_path / "full")
    rows = list(_rows(tmp_path / "full" / "results.csv").values())
    # what the sample covers: both mounts, the three cases, detections (with the base's freeze), invalid
    # runs (one refused), a run with a contact and one without
    assert {r["wall.mount"] for r in rows} == {"transient", "clamped"}
    assert {r["case"] for r in rows} == {"A", "B", "B-physical"}
    assert any(r["detection_time_s"] not in ("", "nan") for r in rows)
    assert any(r["valid"] == "False" for r in rows) and any(r["valid"] == "True" for r in rows)
    assert any(r["status"] == "failed" for r in rows)
    assert any(r["first_contact_time_s"] in ("", "nan") for r in rows)
    assert any(r["first_contact_time_s"] not in ("", "nan") and r["case"] == "B" for r in rows)


@pytest.mark.slow
def test_shared_runs_on_dask_give_the_table_of_full_runs(tmp_path):
    """Work units are groups on Dask too (the free motion made on the worker): the table is that of full runs."""
    pytest.importorskip("distributed")
    doc = {**SAMPLE, "axis": [{"key": "wall.pos", "grid": {"along": [0.55], "across": [-0.08, 0.0], "up": [0.0]}},
                              *SAMPLE["axis"][1:3], {"key": "case", "values": ["A", "B"]}, SAMPLE["axis"][4]]}
    sweep = sweep_from_dict(doc)
    full_run = run_sweep(sweep, tmp_path / "full", workers=1, log=lambda s: None, full_runs=True)
    with local_cluster() as cluster:
        dask = run_sweep(sweep, tmp_path / "dask", scheduler=cluster.scheduler_address, log=lambda s: None)
    assert dask["complete"] and dask["steps_skipped"] > 0 and dask["runs_ended_early"] >= 1
    assert dask["steps_run"] + dask["steps_skipped"] == full_run["steps_run"]
    _same_tables(tmp_path / "dask", tmp_path / "full")


def test_runs_that_differ_only_in_placement_share_their_free_motion():
    cfg = load_resolved("ur3-pick-place-B").config
    moved = dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, pos=(0.1, 0.2, 0.3), euler=(0.0, 0.0, 1.0)))
    assert shared.group_key(cfg) == shared.group_key(moved) is not None
    other_region = dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, body_region="lower_arm"))
    other_case = dataclasses.replace(cfg, case="A")
    assert shared.group_key(other_region) != shared.group_key(cfg) != shared.group_key(other_case)
    native = dataclasses.replace(cfg, wall=dataclasses.replace(cfg.wall, contact_model="native"))
    assert shared.group_key(native) is None
    far = shared.free_config(cfg)
    assert np.allclose(np.subtract(far.wall.pos, cfg.wall.pos), shared.FAR)


def test_the_reach_test_starts_before_the_first_contact_and_its_bound_holds():
    """The run's first contact lies after its start; and between two samples no arm geom came closer to
    the box than the speed bound allows (checked on the whole run's recorded poses)."""
    cfg = load_resolved("ur3-pick-place-B").config
    free = shared.FreeMotion(cfg)
    assert free.ok and free.last == len(free.checkpoints) - 1  # nothing touched FAR away
    whole = Scenario(cfg)
    rec = whole.execute()
    first = int(np.nonzero(rec["contact_force_norm"] > 0)[0][0])  # 7086 (test_checkpoint.py)
    index = free.start_index(Scenario(cfg))
    start = free.checkpoints[index].step
    assert 0 < start <= first
    assert first - start < 2000  # the bound is not vacuous: it starts within 2 s of the contact
    # the bound itself: a capsule's distance moves by at most the travel over a sample interval
    from vphri_mj.sim.contact import penetration_bound

    walls = whole.components.wall[0]
    g, center, rot, half = walls.part_geom[0], None, None, walls.half[0]
    center, rot = whole.plant.data.geom_xpos[g].copy(), whole.plant.data.geom_xmat[g].copy()
    dist = np.array([[-penetration_bound(free.xpos[i, j], tuple(free.zaxis[i, j]), free.half_len[j], free.radius[j],
                                         center, rot, half) for j in range(free.xpos.shape[1])]
                     for i in range(free.samples.size)])
    change = np.abs(np.diff(dist, axis=0)).max(axis=1)
    assert np.all(change <= free.travel[:-1] + 1e-12)


def test_bench_sweep_times_both_ways_and_finds_the_same_table():
    from vphri_mj.studies.sweep.timing import bench_sweep, lines

    doc = {"name": "tiny", "base": "paper-B",
           "axis": [{"key": "wall.pos", "grid": {"along": [0.5, 0.7], "across": [0.0], "up": [0.0]}},
                    {"key": "case", "values": ["A", "B"]}]}
    out = bench_sweep(sweep_from_dict(doc))
    assert out["runs"] == out["runs_in_sweep"] == 4 and out["groups"] == 2  # the positions share, the cases not
    assert out["same_table"]
    assert out["shared_steps"] + out["skipped_steps"] == out["full_steps"] and out["skipped_steps"] > 0
    # the loop does all of raw MuJoCo's work and more: a pass's fraction of the raw limit is below 1
    assert 0 < out["full_raw_fraction"] < 1 and 0 < out["shared_raw_fraction"] < 1
    # and in CPU time, on both sides: the same bound (no waiting for a core in either)
    assert 0 < out["full_raw_fraction_cpu"] < 1 and 0 < out["shared_raw_fraction_cpu"] < 1
    assert 0 < out["full_s_cpu"] and 0 < out["shared_s_cpu"]
    # the ceiling: the shared pass simulated every step of a touched run from its first contact on, so its
    # steps are at least those; here the cases' runs at 0.5 and 0.7 are touched
    assert out["touched_runs"] >= 1 and 0 < out["own_steps"] <= out["shared_steps"]
    assert out["ceiling"] == out["full_steps"] / out["own_steps"] >= out["full_steps"] / out["shared_steps"]
    text = "\n".join(lines(out))
    assert f"{out['skipped_steps']} skipped" in text and "the same table both ways: yes" in text
    assert f"at most {out['ceiling']:.2f}x" in text


def _sample_run(along: float, across: float, case: str, mount: str = "transient"):
    from vphri_mj.studies.sweep.expand import validate

    doc = {**SAMPLE, "axis": [{"key": "wall.pos", "grid": {"along": [along], "across": [across], "up": [0.0]}},
                              SAMPLE["axis"][1], {"key": "wall.mount", "values": [mount]},
                              {"key": "case", "values": [case]}, SAMPLE["axis"][4]]}
    return validate(sweep_from_dict(doc))[0][2]


def test_a_run_the_arm_passes_by_ends_early_with_the_whole_runs_recording():
    """The free tail (shared.FreeMotion.splice): a run whose body part the arm passes without touching has no
    contact at any of the free run's poses (the exact test, checkpoint.touch_step), so it starts at the last
    checkpoint and takes the rest from the free run there, its state the free run's to the bit: no step is
    simulated, and every column of its recording is the uninterrupted run's, bit for bit. A run that is
    touched starts at the checkpoint before its first contact, which comes exactly where the test put it,
    tries the tail after its last possible contact and goes on (its state differs: the contact moved the
    arm), to the same recording too."""
    from vphri_mj.run.simulate import simulate

    runs = ((_sample_run(0.55, -0.08, "A"), "free-tail"), (_sample_run(0.55, 0.0, "A"), "end"))
    assert shared.group_key(runs[0][0]) == shared.group_key(runs[1][0])
    free = shared.FreeMotion(runs[0][0])  # one free motion for both, as in a sweep
    for cfg, rule in runs:
        whole = simulate(cfg)
        early = simulate(cfg, plan=free.plan)
        ran = early.provenance
        assert ran["end_rule"] == rule and ran["end_step"] == cfg.n_steps
        touching = np.flatnonzero(whole.recording["n_contacts"] > 0)
        if rule == "free-tail":
            assert touching.size == 0 and ran["expected_contact"] == (cfg.n_steps, False)
            assert ran["first_step"] == ran["simulated_to_step"] == cfg.n_steps // 100 * 100  # nothing simulated
        else:
            assert ran["expected_contact"] == (touching[0], True)  # exactly where the test put it
            assert 0 < ran["first_step"] <= touching[0] < ran["first_step"] + 100  # the checkpoint before it
            assert ran["simulated_to_step"] == cfg.n_steps
        a, b = whole.recording.array[:cfg.n_steps], early.recording.array[:cfg.n_steps]
        assert a.tobytes() == b.tobytes()  # every row and column, NaNs included
        summary = early.summary()
        assert summary["simulated_from_s"] == ran["first_step"] * cfg.timestep
        assert summary["simulated_to_s"] == ran["simulated_to_step"] * cfg.timestep and summary["end_rule"] == rule


def test_a_group_of_runs_leaves_no_reference_cycle_behind():
    """A sweep worker frees each run's recording when the run is done, not at the garbage collector's next
    full pass: a run's Plan (its checkpoint, its end rule over the free motion) is passed in, never kept by
    the Scenario, and no closure over the Scenario outlives its run. Seen before (when the end rule was a
    closure set on the Scenario): a worker at 3.4 GB after a group of 36 runs of the risk map."""
    import gc

    from vphri_mj.studies.sweep.execute import work_group

    items = [("a", {}, _sample_run(0.55, 0.0, "A")), ("b", {}, _sample_run(0.55, -0.08, "A"))]
    gc.collect()
    gc.set_debug(gc.DEBUG_SAVEALL)
    try:
        rows = work_group(items)
        gc.collect()
        kept = {type(o).__name__ for o in gc.garbage} & {"Scenario", "FreeMotion", "Checkpoint", "Recording"}
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
    assert [r["end_rule"] for r in rows] == ["end", "free-tail"]
    assert kept == set()


def test_a_run_that_contradicts_its_predicted_contact_is_run_whole(monkeypatch):
    """The start of a run is only as good as the exact contact test; the run checks it: its first contact must
    be where the test put it (execute.as_predicted), or the run is simulated again from t = 0 and its row says
    so. Here the prediction is made 0.3 s late on purpose: the run started from it misses its contact, and the
    row that is kept is the whole run's."""
    from vphri_mj.studies.sweep import execute

    items = [("touched", {}, _sample_run(0.55, 0.0, "A")), ("aside", {}, _sample_run(0.55, -0.08, "A"))]  # one group
    whole = [execute.work(item) for item in items]
    assert whole[0]["contact_step"] is not None and whole[1]["contact_step"] is None
    honest = execute.work_group(items)
    assert [execute.MISPREDICTED in r["warnings"] for r in honest] == [False, False]
    assert honest[0]["steps"][0] > 0 and honest[0]["expected_contact"] == (whole[0]["contact_step"], True)
    exact = shared.FreeMotion.first_contact

    def late(self, sc):
        step, touched = exact(self, sc)
        return (step + 300, True) if touched else (step, touched)

    monkeypatch.setattr(shared.FreeMotion, "first_contact", late)
    rows = execute.work_group(items)
    assert [execute.MISPREDICTED in r["warnings"] for r in rows] == [True, False]
    assert rows[0]["steps"] == (0, whole[0]["steps"][1], whole[0]["steps"][2])  # run again from t = 0
    for a, b in zip(whole, rows, strict=True):
        assert [k for k in execute.METRICS if not (a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]))] == []

"""One implementation, two paths: the compiled loop and the same code as plain Python agree to 1e-9.

Also: the loop's tau_hat (MuJoCo's RNE pipeline) equals mj_inverse on the contact-free copy, the
broad phase never drops a penetrating geom, the on-disk cache notices a change to a kernel that a
cached function calls, and `vphri bench` runs and reports its ratio."""

import dataclasses
import json
import os
import shutil
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

import vphri_mj
from vphri_mj.sim import contact
from vphri_mj.sim.jit import DISABLED

DUMP = textwrap.dedent("""
    import dataclasses, sys, numpy as np, vphri_mj
    out = {}
    for name in ("paper-A", "paper-B"):
        cfg = vphri_mj.preset(name)
        cfg = dataclasses.replace(cfg, duration=1.25)  # through the contact and the freeze
        out[name] = vphri_mj.simulate(cfg).recording.array
    np.savez(sys.argv[1], **out)
""")


@pytest.mark.slow
@pytest.mark.skipif(DISABLED, reason="the compiled path is disabled in this process")
def test_compiled_and_interpreted_paths_agree(tmp_path):
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    path = tmp_path / "interpreted.npz"
    subprocess.run([sys.executable, "-c", DUMP, str(path)], env=env, check=True, timeout=600)
    interpreted = np.load(path)
    for name in ("paper-A", "paper-B"):
        cfg = dataclasses.replace(vphri_mj.preset(name), duration=1.25)
        compiled = vphri_mj.simulate(cfg).recording.array
        assert compiled.shape == interpreted[name].shape
        both_nan = np.isnan(compiled) & np.isnan(interpreted[name])
        assert np.array_equal(np.isnan(compiled), np.isnan(interpreted[name]))
        np.testing.assert_allclose(np.where(both_nan, 0, compiled), np.where(both_nan, 0, interpreted[name]),
                                   rtol=1e-9, atol=1e-9)


def test_loop_tau_hat_equals_mj_inverse():
    """The recorded tau_hat against MuJoCo's own mj_inverse on the contact-free copy (armature included)."""
    result = vphri_mj.simulate(dataclasses.replace(vphri_mj.preset("paper-B"), duration=1.25))
    sc = vphri_mj.Scenario(result.config)
    d = mujoco.MjData(sc.inverse.model)
    for k in range(0, result.config.n_steps, 97):
        d.qpos[sc.plant.qpos_idx], d.qvel[sc.plant.dof_idx] = result["q_d"][k], result["qd_d"][k]
        d.qacc[sc.plant.dof_idx] = result["qdd_d"][k]
        mujoco.mj_inverse(sc.inverse.model, d)
        np.testing.assert_allclose(result["tau_hat"][k], d.qfrc_inverse[sc.plant.dof_idx], atol=1e-10)


def test_broad_phase_never_misses_a_penetration():
    """The loop skips MuJoCo's narrow phase for geoms its bound rules out: check the bound on random
    capsule poses against the narrow phase itself."""
    sc = vphri_mj.Scenario(vphri_mj.preset("paper-B"))
    m, d, p = sc.plant.model, mujoco.MjData(sc.plant.model), sc.components.wall[0]
    rng = np.random.default_rng(11)
    fromto = np.zeros(6)
    checked = 0
    for _ in range(400):
        d.qpos[:6] = np.array(sc.cfg.trajectory.q0) + rng.uniform(-0.8, 0.8, 6)
        mujoco.mj_kinematics(m, d)
        for i, g in enumerate(p.arm_geoms):
            xm = d.geom_xmat[g]
            wg = p.part_geom[0]
            bound = contact.penetration_bound(d.geom_xpos[g], (xm[2], xm[5], xm[8]), p.half_len[i], p.radius[i],
                                           d.geom_xpos[wg], d.geom_xmat[wg], p.half[0])
            depth = -mujoco.mj_geomDistance(m, d, g, wg, 0.5, fromto)
            assert depth <= bound + 1e-9
            checked += depth > 0
    assert checked > 20  # the sample did include penetrations


ROW = textwrap.dedent("""
    import numpy as np
    from vphri_mj.sim import recorder
    row = np.zeros(6)
    recorder.record(row, 0.5, np.ones(1), np.ones(1), np.ones(1), np.ones(1), np.array([3.0]))
    print(row[-1])
""")


@pytest.mark.slow
@pytest.mark.skipif(DISABLED, reason="the compiled path is disabled in this process")
def test_cache_notices_a_changed_callee(tmp_path):
    """recorder.record calls kernels.copy; numba compiles the callee into the caller's cache entry. Edit
    kernels.copy in a copy of the package: the cached record must not run the old copy."""
    shutil.copytree(os.path.dirname(vphri_mj.__file__), tmp_path / "vphri_mj",
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(tmp_path))

    def last_column() -> float:
        proc = subprocess.run([sys.executable, "-c", ROW], env=env, cwd=tmp_path, capture_output=True, text=True,
                              check=True, timeout=600)
        return float(proc.stdout)

    assert last_column() == 3.0
    assert last_column() == 3.0  # now from the cache
    kernels = tmp_path / "vphri_mj" / "sim" / "kernels.py"
    text = kernels.read_text()
    assert "        dst[i] = src[i]\n" in text
    kernels.write_text(text.replace("        dst[i] = src[i]\n", "        dst[i] = 2.0 * src[i]\n", 1))
    assert last_column() == 6.0


@pytest.mark.slow
def test_bench_runs_and_reports_the_ratio():
    proc = subprocess.run([sys.executable, "-m", "vphri_mj", "bench", "--json", "--rounds", "1",
                           "--parallel-runs", "2"], capture_output=True, text=True, check=True, timeout=600)
    out = json.loads(proc.stdout)
    assert {"raw_us_per_step", "full_us_per_step", "ratio", "first_call_s", "parallel_speedup", "ratio_cpu",
            "raw_us_per_step_cpu"} <= set(out)
    # One round: the paired ratio is the ratio of that round's two figures.
    assert out["ratio"] == pytest.approx(out["full_us_per_step"] / out["raw_us_per_step"])
    assert out["ratio_of_medians"] == pytest.approx(out["ratio"])
    assert out["raw_us_per_step"] > 0 and out["parallel_speedup"] > 0


def test_the_cache_key_covers_the_compiled_sources_only():
    """Editing the command line or the figures must not recompile the loop; editing a kernel must."""
    from vphri_mj.sim import jit

    names = {os.path.basename(p) for p in jit.SOURCES}
    assert {"kernels.py", "loop.py", "mjc.py", "jit.py"} <= names
    assert not names & {"cli.py", "figures.py", "video.py", "result.py", "sweep.py", "config.py"}


FALLBACK = textwrap.dedent("""
    import warnings, numba.core.caching as c
    for k in c.FunctionCache.__mro__:         # a numba whose private hook moved
        if "_index_key" in vars(k):
            delattr(k, "_index_key")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        import dataclasses, vphri_mj
        from vphri_mj.sim import jit
    assert jit.HOOK_PROBLEMS and any("lacks internals" in str(x.message) for x in w), w
    cfg = dataclasses.replace(vphri_mj.preset("paper-B"), duration=1.15)
    print(repr(vphri_mj.simulate(cfg).summary()["peak_contact_force_N"]))
""")


@pytest.mark.slow
@pytest.mark.skipif(DISABLED, reason="the compiled path is disabled in this process")
def test_missing_numba_hooks_fall_back_with_a_warning_not_stale_code():
    proc = subprocess.run([sys.executable, "-c", FALLBACK], capture_output=True, text=True, timeout=600, check=True)
    fallback_peak = float(proc.stdout.strip())
    cfg = dataclasses.replace(vphri_mj.preset("paper-B"), duration=1.15)
    assert fallback_peak == vphri_mj.simulate(cfg).summary()["peak_contact_force_N"]  # the same code, compiled

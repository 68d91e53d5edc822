"""Parameter sweeps: a base scenario, axes over any scenario key, grid or random sampling.

A sweep file (TOML) or a built-in sweep preset (vphri_mj/sweeps/*.toml)::

    name = "mine"
    base = "paper-B"          # a scenario preset name or a scenario TOML file
    sampling = "grid"         # "grid": every combination; "random": `samples` draws (seeded)
    samples = 20              # random only
    seed = 0                  # random only

    [[axis]]
    key = "case"              # a dotted key as `vphri preset` prints it
    values = ["A", "B"]

    [[axis]]
    keys = ["trajectory.t_final", "duration"]   # keys that move together
    values = [[1.0, 1.0], [2.0, 2.0]]

    [[axis]]
    key = "wall.damping"      # random sampling: uniform between low and high
    low = 0.0
    high = 100.0

The robot as an axis: an axis over the base scenario itself, ``key = "base"`` (then no top-level
``base``), its values preset names or scenario files (relative to the sweep file)::

    [[axis]]
    key = "base"
    values = ["paper-B", "ur5e-B", "panda-B"]

A robot changes the per-joint vectors (their lengths, the derived values of docs/paper-notes.md)
and where the wall stands, so it cannot be one key set on one base: each run's scenario is built
from its own base with the other axes' keys set on top (the base's resolved values, e.g. a derived
Kmax, stay as its base resolved them: one controller per robot, tried at every value of the other
axes). The table's ``base`` column holds each base's label (the preset name, or a file's stem).
Every table, with a base axis or without, says which robot each run drives: ``robot`` (the robot's
name, vphri robots), ``robot_moving_mass_kg`` and ``payload_kg`` (M and m_L of ISO/TS 15066's PFL
formula in the report: vphri_mj.pfl). Every other axis's key must exist in every base (an error
names the axis and the base).

The body part's position as an axis (vphri_mj.risk_map): ``key = "wall.pos"`` with ``grid = { along
= [...], across = [...], up = [...] }``, a grid near the task's flange path, expanded by ``validate``
for each run from its own base's path (its runs' parameters then hold the grid coordinates and
``wall.pos``, ``wall.euler``); the report is the risk map. ``with_base`` (``vphri sweep --base``)
replaces the base scenario of a sweep without a base axis, e.g. to run the risk map on any robot.

Before anything runs or is written, every run's scenario is built and checked (``validate``): a bad
axis value is refused naming the axis, the value and what is allowed.

A sweep writes only into a directory it made (``--out``, new) or resumes in one it made for the same
sweep; the directory carries a manifest (kind "sweep") listing the files vphri wrote, so a file a
user puts there is never replaced. It holds:

- ``results.csv``: one row per finished run, appended at once (an interrupted sweep loses nothing);
  running the sweep again does only the missing runs, and when all are done the table is rewritten
  in run order, so a resumed sweep ends with the same table as an uninterrupted one. A run that
  raises or goes unstable is recorded as failed, with its error, and the sweep goes on.
- ``sweep.toml`` and ``base.toml``: the whole resolved sweep and its base scenario written out in
  full (with a base axis: ``bases/LABEL.toml``, one per base, and no base.toml);
  ``vphri sweep DIR/sweep.toml --out OTHER`` reruns it and gives the same table.
- ``run.json``: provenance (versions, platform, command, git commit, times) of every session.
- the report (sweep_report) once the sweep is complete.

Runs go to local processes (parallel.Pool) by default, or to a Dask cluster (``scheduler``); the
work function is the same, only the executor differs. Ctrl-C at any moment ends the sweep within a
few seconds: pending runs are cancelled, local workers are stopped, the Dask client is closed.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import json
import logging
import os
import shutil
import tempfile
import time
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .config import ScenarioConfig
from .errors import ConfigError, SimulationError, VphriError, unknown_name
from .outputs import (
    MANIFEST,
    _contents,
    atomic_write_text,
    inside,
    manifest_files,
    refuse_protected,
    safe_name,
    shown,
    umask,
)
from .parallel import hold_sigint, sigint_once
from .scenario_io import _toml_value, dotted_keys, flatten, load_scenario, scenario_from_dict, unflatten

SWEEP_DIR = Path(__file__).resolve().parent / "sweeps"
#: The key of a position grid axis (risk_map): the body part's centre near the task's path.
GRID_KEY = "wall.pos"
SAMPLINGS = ("grid", "random")
#: The key of an axis over the base scenario itself (the robot as an axis).
BASE_KEY = "base"
#: Columns every sweep adds after its parameters: the robot the run drives, as the PFL formula takes it.
ROBOT_COLUMNS = ("robot", "robot_moving_mass_kg", "payload_kg")
#: Where a sweep with a base axis writes its bases out, one file per base label.
BASES_DIR = "bases"
#: Metrics of a run that go into the table (scalars of Result.summary()).
METRICS = ("peak_contact_force_N", "final_contact_force_N", "impact_peak_force_N", "post_impact_peak_force_N",
           "first_contact_time_s", "detection_time_s", "detection_delay_s", "max_penetration_m",
           "impact_normal_speed_m_s", "impact_effective_mass_kg", "impact_closed_form_peak_N",
           "wall_stiffness_N_per_m", "body_region", "iso_transient_limit_N", "iso_quasi_static_limit_N",
           "peak_within_transient_limit", "final_within_quasi_static_limit", "peak_over_transient_limit",
           "free_motion_margin", "saturated_fraction", "worst_body_part", "impact_body_part",
           "valid", "invalid_reason", "within_limits", "verdict",
           "tcp_speed_at_contact_mm_s", "peak_tcp_speed_mm_s")


@dataclasses.dataclass(frozen=True)
class Axis:
    """One sweep axis: the keys it sets and its values (grid) or range (random)."""

    keys: tuple[str, ...]
    values: tuple[tuple, ...] = ()
    low: float | None = None
    high: float | None = None
    #: A position grid near the task's path (risk_map): ((along, values), (across, values), (up, values));
    #: then `keys` are risk_map.COLUMNS and `values` the grid points, expanded per run by ``validate``.
    grid: tuple[tuple[str, tuple[float, ...]], ...] = ()


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    name: str
    base: str
    axes: tuple[Axis, ...]
    sampling: str = "grid"
    samples: int = 10
    seed: int = 0
    description: str = ""
    #: Where it was read from (a file path or "sweep preset NAME"), for messages and sweep.toml's header.
    source: str = ""
    #: `base` as the file gave it (a preset name, or a path before it was resolved).
    base_spec: str = ""
    #: With a base axis: (label, preset name or resolved file path) of every base, in axis order;
    #: `base` is then the first one's. Empty for a sweep with one base.
    bases: tuple[tuple[str, str], ...] = ()

    @property
    def multi_base(self) -> bool:
        return bool(self.bases)


def base_label(spec: str) -> str:
    """A base's label in the table: a preset name as it is, a scenario file by its stem."""
    return Path(spec).stem if spec.endswith(".toml") else spec


def base_configs(sweep: SweepConfig) -> dict[str, ScenarioConfig]:
    """{label: base scenario}; the one base of a plain sweep has the label "". The bases of a base
    axis are loaded here (not when the sweep file is read, so that listing the sweep presets never
    needs them): a base that cannot be loaded, or lacks another axis's key, is a ConfigError naming
    the axis."""
    if not sweep.bases:
        return {"": load_scenario(sweep.base)}
    n = next(i for i, ax in enumerate(sweep.axes, 1) if ax.keys == (BASE_KEY,))
    where = f"{sweep.source}: " if sweep.source else ""
    out = {}
    for label, spec in sweep.bases:
        try:
            out[label] = load_scenario(spec)
        except VphriError as exc:  # a bad file, or an unknown preset name (with the valid ones)
            raise ConfigError(f"{where}axis {n} (base): value {spec!r} is not allowed: {exc}. Nothing was run") \
                from None
        known = set(flatten(out[label]))
        for m, ax in enumerate(sweep.axes, 1):
            for k in ax.keys if not ax.grid else (GRID_KEY,):
                if k != BASE_KEY and k not in known:
                    raise ConfigError(f"{where}axis {m} ({', '.join(ax.keys)}): base {label!r} (axis {n}) has no "
                                      f"{unknown_name('scenario key', k, known)}. Nothing was run")
    return out


def with_base(sweep: SweepConfig, spec: str) -> SweepConfig:
    """`sweep` with its base scenario replaced by `spec` (a preset name or a scenario file; ``vphri
    sweep --base``): the same axes on another robot or task. Written out in sweep.toml and base.toml
    like any base, so the directory resumes with the same base. A sweep with a base axis is refused
    (its bases are its axis), as is a base without one of the axes' keys (ConfigError)."""
    if sweep.multi_base:
        n = next(i for i, ax in enumerate(sweep.axes, 1) if ax.keys == (BASE_KEY,))
        raise ConfigError(f"--base: sweep {sweep.name!r} has an axis over its base scenarios (axis {n}); --base "
                          "replaces the one base of a sweep without one (edit the axis's values instead)")
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"--base: expected a scenario preset name or TOML file, got {spec!r}")
    resolved = str(Path(spec).resolve()) if spec.endswith(".toml") else spec
    try:
        cfg = load_scenario(resolved)
    except VphriError as exc:
        raise ConfigError(f"--base: {exc}") from None
    known = set(flatten(cfg))
    for n, ax in enumerate(sweep.axes, 1):
        for k in ax.keys if not ax.grid else (GRID_KEY,):
            if k not in known:
                import difflib

                close = difflib.get_close_matches(k, known, n=1)
                hint = (" (a scenario without a [task] has no task keys: choose a task base, e.g. a "
                        "<robot>-pick-place-B preset)" if k.startswith("task.") else
                        f" (did you mean {close[0]!r}?)" if close else "")
                raise ConfigError(f"--base {spec}: axis {n} of sweep {sweep.name!r} sets {k!r}, which this base "
                                  f"does not have{hint}")
    description = f"{sweep.description} (base {spec}, given by --base)".strip()
    return dataclasses.replace(sweep, base=resolved, base_spec=spec, description=description)


def _split(params: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """(base label, the other keys) of a run's parameters."""
    return params.get(BASE_KEY, ""), {k: v for k, v in params.items() if k != BASE_KEY}


def sweep_names() -> list[str]:
    return sorted(p.stem for p in SWEEP_DIR.glob("*.toml"))


def load_sweep(spec: str | os.PathLike) -> SweepConfig:
    """A sweep preset name or a sweep TOML file, checked strictly."""
    path = Path(spec)
    if not (path.suffix == ".toml" or path.exists()):
        if str(spec) not in sweep_names():
            raise unknown_name("sweep preset", str(spec), sweep_names())
        path = SWEEP_DIR / f"{spec}.toml"
    if not path.is_file():
        raise ConfigError(f"{path}: sweep file does not exist")
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    try:
        sweep = sweep_from_dict(doc, base_dir=path.parent)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    source = f"sweep preset {spec}" if path.parent == SWEEP_DIR and str(spec) == path.stem else str(path)
    return dataclasses.replace(sweep, source=source)


def sweep_from_dict(doc: dict, base_dir: Path | None = None) -> SweepConfig:
    allowed = {"name", "base", "sampling", "samples", "seed", "axis", "description"}
    for key in doc:
        if key not in allowed:
            import difflib

            close = difflib.get_close_matches(key, allowed, n=1)
            raise ConfigError(f"unknown key {key!r}" + (f"; did you mean {close[0]!r}?" if close else "")
                              + f" (valid: {', '.join(sorted(allowed))})")
    raw_axes = doc.get("axis", [])
    base_axes = [n for n, ax in enumerate(raw_axes if isinstance(raw_axes, list) else [], 1)
                 if isinstance(ax, dict) and (ax.get("key") == BASE_KEY or
                                            (isinstance(ax.get("keys"), list) and BASE_KEY in ax["keys"]))]
    if base_axes:
        bases = _base_axis(raw_axes, base_axes, doc, base_dir)
        base = bases[0][1]
        knowns = {"": set(dotted_keys()) | {BASE_KEY}}  # each base's own keys: checked by base_configs
    else:
        bases = ()
        if "base" not in doc or not isinstance(doc["base"], str):
            raise ConfigError("base: missing (a scenario preset name or TOML file, or an [[axis]] with "
                              "key = \"base\" listing several)")
        base = doc["base"]
    for key in ("name", "description"):
        if key in doc and not isinstance(doc[key], str):
            raise ConfigError(f"{key}: expected a string, got {doc[key]!r}")
    if "name" in doc:
        safe_name("name", doc["name"])  # it names the default output directory
    if not bases:
        if base_dir is not None and base.endswith(".toml") and not Path(base).is_absolute():
            base = str((base_dir / base).resolve())
        knowns = {"": set(flatten(load_scenario(base)))}
    sampling = doc.get("sampling", "grid")
    if sampling not in SAMPLINGS:
        raise ConfigError(f"sampling: must be one of 'grid', 'random', got {sampling!r}")
    samples, seed = doc.get("samples", 10), doc.get("seed", 0)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError(f"samples: must be a whole number >= 1, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ConfigError(f"seed: must be a whole number, got {seed!r}")
    if not isinstance(raw_axes, list) or not raw_axes:
        raise ConfigError("axis: at least one [[axis]] table is needed")
    axes = []
    for n, ax in enumerate(raw_axes, 1):
        where = f"axis {n}"
        if not isinstance(ax, dict):
            raise ConfigError(f"{where}: expected a table [[axis]], got {ax!r}")
        extra = set(ax) - {"key", "keys", "values", "low", "high", "grid"}
        if extra:
            raise ConfigError(f"{where}: unknown key(s) {sorted(extra)} (valid: key or keys, values or low/high, "
                              "or grid with key = \"wall.pos\")")
        if "grid" in ax:
            axes.append(_grid_axis(ax, where, knowns[""]))
            continue
        keys = ax.get("keys", [ax["key"]] if "key" in ax else None)
        if not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
            raise ConfigError(f"{where}: needs key = \"section.name\" or keys = [...]")
        if keys == [BASE_KEY]:
            axes.append(Axis((BASE_KEY,), tuple((label,) for label, _ in bases)))
            continue
        for k in keys:
            known = knowns[""]
            if k not in known:
                raise ConfigError(f"{where}: {unknown_name('scenario key', k, known - {BASE_KEY})}")
        if "values" in ax:
            vals = ax["values"]
            if not isinstance(vals, list) or not vals:
                raise ConfigError(f"{where}: values must be a non-empty list")
            if len(keys) > 1 and not all(isinstance(v, list) and len(v) == len(keys) for v in vals):
                raise ConfigError(f"{where}: each value must list {len(keys)} items, one per key {keys}")
            values = tuple(tuple(v) if len(keys) > 1 else (v,) for v in vals)
            axes.append(Axis(tuple(keys), values))
        elif "low" in ax and "high" in ax:
            if len(keys) != 1 or sampling != "random":
                raise ConfigError(f"{where}: low/high need one key and sampling = 'random'")
            lo, hi = ax["low"], ax["high"]
            if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (lo, hi)) or not lo < hi:
                raise ConfigError(f"{where}: need numbers low < high, got low={lo!r}, high={hi!r}")
            axes.append(Axis(tuple(keys), (), float(lo), float(hi)))
        else:
            raise ConfigError(f"{where}: needs values = [...] or low and high")
    _check_grid_axes(axes)
    return SweepConfig(name=str(doc.get("name", "sweep")), base=base, axes=tuple(axes), sampling=sampling,
                       samples=samples, seed=seed, description=str(doc.get("description", "")),
                       base_spec=doc.get("base", ""), bases=bases)


def _grid_axis(ax: dict, where: str, known: set) -> Axis:
    """A position grid axis (risk_map): key = "wall.pos" and grid = { along, across, up }."""
    from . import risk_map

    if ax.get("key") != GRID_KEY or set(ax) - {"key", "grid"}:
        raise ConfigError(f"{where}: a grid axis takes key = \"{GRID_KEY}\" and grid = {{ along = [...], across = "
                          "[...], up = [...] }} only (the body part's position near the task's path)")
    if GRID_KEY not in known:
        raise ConfigError(f"{where}: {unknown_name('scenario key', GRID_KEY, known - {BASE_KEY})}")
    grid = risk_map.parse_grid(ax["grid"], where)
    return Axis(risk_map.COLUMNS, tuple(risk_map.grid_points(grid)), grid=tuple(grid.items()))


def _check_grid_axes(axes: list[Axis]) -> None:
    """One grid axis at most, and no other axis over what it sets (the body part's pose)."""
    from . import risk_map

    grids = [n for n, ax in enumerate(axes, 1) if ax.grid]
    if len(grids) > 1:
        raise ConfigError(f"axis {grids[1]}: only one axis may be a position grid (axis {grids[0]} is already)")
    if grids:
        for n, ax in enumerate(axes, 1):
            clash = set(ax.keys) & set(risk_map.SETS)
            if clash and not ax.grid:
                raise ConfigError(f"axis {n}: {sorted(clash)[0]} is set by the position grid of axis {grids[0]} "
                                  "(the body part's centre on the grid, its yaw along the path); remove one")


def _base_axis(raw_axes: list, numbers: list[int], doc: dict, base_dir: Path | None) -> tuple[tuple[str, str], ...]:
    """The bases of an axis over the base scenario: ((label, preset name or resolved file path), ...);
    they are loaded (and checked) by ``base_configs``, before the first run."""
    n = numbers[0]
    where = f"axis {n} (base)"
    if len(numbers) > 1:
        raise ConfigError(f"axis {numbers[1]}: only one axis may be over the base scenario (axis {n} is already)")
    if "base" in doc:
        raise ConfigError(f"base: give the base scenario once: either base = ... or the base axis ({where}), "
                          f"not both (base = {doc['base']!r})")
    ax = raw_axes[n - 1]
    if "keys" in ax or set(ax) - {"key", "values"}:
        raise ConfigError(f"{where}: an axis over the base scenario takes key = \"base\" and values = [...] only "
                          "(its bases cannot move together with other keys or be drawn from a range)")
    vals = ax.get("values")
    if not isinstance(vals, list) or not vals:
        raise ConfigError(f"{where}: values must be a non-empty list of scenario preset names or TOML files")
    out: list[tuple[str, str]] = []
    for v in vals:
        if not isinstance(v, str) or not v:
            raise ConfigError(f"{where}: value {v!r} is not a scenario preset name or TOML file")
        spec = v
        if base_dir is not None and spec.endswith(".toml") and not Path(spec).is_absolute():
            spec = str((base_dir / spec).resolve())
        label = base_label(spec)
        safe_name(f"{where}: the label of {v!r}", label)
        clash = next((w for w, (lab, _) in zip(vals, out, strict=False) if lab == label), None)
        if clash is not None:
            raise ConfigError(f"{where}: values {clash!r} and {v!r} have the same label {label!r} in the table "
                              "(a preset name, or a file's stem); rename one")
        out.append((label, spec))
    return tuple(out)


def runs(sweep: SweepConfig) -> list[tuple[str, dict[str, Any]]]:
    """(run id, {dotted key: value}) for every run, in a fixed order."""
    out = []
    if sweep.sampling == "grid":
        grids = [ax.values if ax.values else ((ax.low,), (ax.high,)) for ax in sweep.axes]
        for i, combo in enumerate(itertools.product(*grids)):
            params = {}
            for ax, vals in zip(sweep.axes, combo, strict=True):
                params.update(dict(zip(ax.keys, vals, strict=True)))
            out.append((f"{i:05d}", params))
    else:
        rng = np.random.default_rng(sweep.seed)
        for i in range(sweep.samples):
            params = {}
            for ax in sweep.axes:
                if ax.values:
                    vals = ax.values[int(rng.integers(len(ax.values)))]
                else:
                    vals = (float(rng.uniform(ax.low, ax.high)),)
                params.update(dict(zip(ax.keys, vals, strict=True)))
            out.append((f"{i:05d}", params))
    return out


def _with(base_cfg: ScenarioConfig, params: dict[str, Any]) -> ScenarioConfig:
    """`base_cfg` with dotted keys replaced, validated like a file (ConfigError)."""
    doc = unflatten({**flatten(base_cfg), **params})
    # The run keeps the base's name (a name, never a path); its parameters are in the table's row.
    try:
        return scenario_from_dict(doc)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:  # a value of a kind no check foresaw: still a clean refusal
        raise ConfigError(str(exc)) from None


def scenario_for(base: str, params: dict[str, Any]) -> ScenarioConfig:
    """The base scenario (a preset name or TOML file) with dotted keys replaced (validated like a file)."""
    return _with(load_scenario(base), params)


def _shown(keys: tuple[str, ...], vals: tuple) -> str:
    return f"{keys[0]} = {vals[0]!r}" if len(keys) == 1 else f"{', '.join(keys)} = {list(vals)!r}"


def validate(sweep: SweepConfig) -> list[tuple[str, dict[str, Any], ScenarioConfig]]:
    """Build and check every run's scenario before anything runs: (run id, params, scenario) in run order.

    Grid: every combination; random: every drawn sample, and both ends of a low/high range. A refusal is
    a ConfigError naming the axis (its number and keys), the value, what is allowed and how many runs
    have it; a value refused only in some combinations names the first such run and its axis values. Run
    ids become file names, so they are checked with ``safe_name`` too. The stability check of the
    timestep (it needs the built model) stays per run: an unstable combination is a finding of the
    sweep (a failed run with its reason), not a bad file."""
    where = f"{sweep.source}: " if sweep.source else ""
    cfgs = base_configs(sweep)

    def alone(n: int, ax: Axis, vals: tuple, what: str, count: str, every: bool) -> None:
        """Refuse `vals` of axis n if a base refuses it (`every`: if every base refuses it)."""
        if ax.keys == (BASE_KEY,) or ax.grid:
            return  # the bases were loaded and checked with the sweep file; a grid is placed per run
        refused = []
        for label, cfg in cfgs.items():
            try:
                _with(cfg, dict(zip(ax.keys, vals, strict=True)))
            except ConfigError as exc:
                refused.append((label, exc))
        if refused and (len(refused) == len(cfgs) or not every):
            label, exc = refused[0]
            on = "" if not label else ("; refused by every base, e.g. " if len(refused) == len(cfgs) else
                                       "; refused by base ") + repr(label)
            raise ConfigError(f"{where}axis {n} ({', '.join(ax.keys)}): {what} {_shown(ax.keys, vals)} is not "
                              f"allowed ({count}{on}): {exc}. Nothing was run") from None

    for n, ax in enumerate(sweep.axes, 1):
        if not ax.values:
            alone(n, ax, (ax.low,), "low end", "samples are drawn up to it", every=False)
            alone(n, ax, (ax.high,), "high end", "samples are drawn up to it", every=False)
    plan = runs(sweep)
    placer = _Placer(sweep, cfgs, where) if any(ax.grid for ax in sweep.axes) else None
    out, failed = [], []
    for k, (rid, params) in enumerate(plan):
        safe_name("run id", rid)
        label, rest = _split(params)
        try:
            if placer is None:
                out.append((rid, params, _with(cfgs[label], rest)))
            else:
                params = placer.place(label, params)
                plan[k] = (rid, params)
                out.append((rid, params, _with(cfgs[label], placer.others(_split(params)[1]))))
        except ConfigError as exc:
            failed.append((rid, params, exc))
    if failed:
        failed_ids = {r for r, _, _ in failed}
        rid, params, exc = failed[0]
        for n, ax in enumerate(sweep.axes, 1):  # blame an axis whose value fails alone and wherever it is used
            vals = tuple(params[k] for k in ax.keys)
            having = {r for r, p in plan if tuple(p[k] for k in ax.keys) == vals}
            if having <= failed_ids:
                alone(n, ax, vals, "value", f"{len(having)} of {len(plan)} runs have it", every=True)
        parts = "; ".join(f"axis {n} {_shown(ax.keys, tuple(params[k] for k in ax.keys))}"
                          for n, ax in enumerate(sweep.axes, 1))
        raise ConfigError(f"{where}run {rid} ({parts}): this combination of axis values is not allowed "
                          f"({len(failed)} of {len(plan)} runs are refused): {exc}. Nothing was run")
    from .assets import model_path

    for model in sorted({cfg.model for _, _, cfg in out}):
        try:
            model_path(model)
        except VphriError as exc:
            raise ConfigError(f"{where}model: {exc}. Nothing was run") from None
    return out


class _Placer:
    """The position grid's expansion (risk_map): each run's body part placed on its own base's flange
    path, the path computed once per robot and task (not per speed, body region or case)."""

    def __init__(self, sweep: SweepConfig, cfgs: dict[str, ScenarioConfig], where: str):
        from . import risk_map

        self.rm = risk_map
        self.cfgs = cfgs
        self.n = next(n for n, ax in enumerate(sweep.axes, 1) if ax.grid)
        self.where = where
        self.paths: dict[tuple[str, str], tuple[Any, tuple[float, ...]]] = {}

    def others(self, rest: dict[str, Any]) -> dict[str, Any]:
        """The run's scenario keys without the grid's coordinates."""
        return {k: v for k, v in rest.items() if k not in self.rm.COLUMNS}

    def place(self, label: str, params: dict[str, Any]) -> dict[str, Any]:
        """The run's parameters with wall.pos and wall.euler after its grid coordinates."""
        rm = self.rm
        shaping = rm.shaping(self.others(_split(params)[1]))  # what moves the path or sizes the body part
        key = (label, json.dumps(shaping, sort_keys=True, default=list))
        if key not in self.paths:
            cfg = _with(self.cfgs[label], shaping)
            try:
                self.paths[key] = (rm.Path3(rm.flange_path(cfg)), cfg.wall.size)
            except ConfigError as exc:
                on = f"base {label!r}: " if label else ""
                raise ConfigError(f"{self.where}axis {self.n} ({GRID_KEY} grid): {on}{exc}. Nothing was run") \
                    from None
        path, size = self.paths[key]
        pos, euler = rm.place(path, size, *(params[c] for c in rm.COLUMNS))
        out: dict[str, Any] = {}
        for k, v in params.items():
            out[k] = v
            if k == rm.COLUMNS[-1]:
                out.update({"wall.pos": pos, "wall.euler": euler})
        return out


def robot_facts(cfg: ScenarioConfig) -> dict[str, Any]:
    """The ROBOT_COLUMNS of a run: the robot's name (vphri robots; a file's stem), its moving mass M and
    payload m_L [kg] as ISO/TS 15066's PFL formula takes them (vphri_mj.pfl.robot_mass: M without what
    the model carries beyond the flange; m_L that plus robot.payload_kg)."""
    from .pfl import robot_mass

    try:
        m = robot_mass(cfg)
    except VphriError:  # the run itself will fail and say why; the robot is named from its spec
        return {"robot": Path(cfg.robot.model).stem, "robot_moving_mass_kg": None, "payload_kg": None}
    return {"robot": m.robot, "robot_moving_mass_kg": round(m.moving_mass_kg, 6),  # [kg], to the mg
            "payload_kg": round(m.payload_kg, 6)}


def work(item: tuple[str, dict[str, Any], ScenarioConfig]) -> dict[str, Any]:
    """One run: the same function on local processes and on Dask workers. Never raises (but a
    KeyboardInterrupt or SystemExit: the end of the process is not a result of the run)."""
    run_id, params, cfg = item
    from .simulation import simulate

    row: dict[str, Any] = {"run_id": run_id, **params}
    row.update(robot_facts(cfg))
    try:
        summary = simulate(cfg).summary()
        row.update({k: summary.get(k) for k in METRICS})
        row["invalid_reason"] = "; ".join(summary["invalid_reasons"])
        row["status"], row["error"] = "ok", ""
    except Exception as exc:  # a failed run is a result, not the end of the sweep
        row.update({k: None for k in METRICS})
        row["status"], row["error"] = "failed", f"{type(exc).__name__}: {exc}"
        # never a measurement: a run that diverged is invalid (validity.py), one the checks refused was not run
        row["valid"] = False
        # one reason: no "; " inside it (the tables join a run's reasons with it, tables.reason_rules)
        row["invalid_reason"] = (f"{'diverged' if isinstance(exc, SimulationError) else 'not run'}: "
                                 + str(exc).replace("; ", ", "))
    return row


class _Notes(logging.Handler):
    """The messages of a run's warnings (the package's log, WARNING and up), each once."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: dict[str, None] = {}

    def emit(self, record):
        self.messages[record.getMessage()] = None


def work_noting_warnings(item: tuple[str, dict[str, Any], ScenarioConfig]) -> dict[str, Any]:
    """``work(item)`` with the run's warnings kept in ``row["warnings"]`` (a list, not a table column)
    instead of printed by the worker: the sweep prints each message once, with the number of runs
    that gave it (a coarse timestep of the base warns in every run of a sweep)."""
    logger = logging.getLogger("vphri_mj")
    notes, saved = _Notes(), (logger.handlers[:], logger.propagate)
    logger.handlers, logger.propagate = [notes], False
    try:
        row = work(item)
    finally:
        logger.handlers, logger.propagate = saved
    row["warnings"] = list(notes.messages)
    return row


def warning_lines(counts: dict[str, int]) -> list[str]:
    """'warning (N runs): message' per message, in the order first seen."""
    return [f"warning ({n} run{'' if n == 1 else 's'}): {m}" for m, n in counts.items()]


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (list, tuple)):
        return json.dumps(list(v))
    if isinstance(v, float):
        return repr(v)
    return str(v)


# --- executors: local processes or a Dask cluster -------------------------------------------------

class LocalExecutor:
    """Local worker processes (parallel.Pool: they ignore Ctrl-C, and stop() ends them within a bound)."""

    def __init__(self, workers: int | None = None):
        from .parallel import executor

        self.pool = executor(workers)

    def submit(self, fn, arg):
        return self.pool.submit(fn, arg)

    def wait_some(self, pending: set, timeout: float) -> tuple[set, set]:
        """(done, not done) as soon as one is done, or after `timeout` seconds."""
        from concurrent.futures import FIRST_COMPLETED, wait

        done, not_done = wait(pending, timeout=timeout, return_when=FIRST_COMPLETED)
        return set(done), set(not_done)

    def finished(self, fut) -> bool:
        return fut.done() and not fut.cancelled() and fut.exception() is None

    def close(self, futures, cancel: bool = False):
        if cancel:
            self.pool.stop()
        else:
            self.pool.shutdown(wait=True)


class DaskExecutor:
    """A Dask cluster (dask.distributed), by scheduler address."""

    #: Bound on closing the client [s]: a round trip to the scheduler, or the scheduler is gone.
    CLOSE_TIMEOUT_S = 5.0

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError("--scheduler needs dask.distributed: pip install 'vphri_mj[dask]'") from None
        try:
            self.client = Client(address, timeout="10s")
        except OSError as exc:
            raise ConfigError(f"--scheduler: cannot reach a Dask scheduler at {address!r} ({exc})") from None

    def submit(self, fn, arg):
        return self.client.submit(fn, arg, pure=False)

    def wait_some(self, pending: set, timeout: float) -> tuple[set, set]:
        """(done, not done) as soon as one is done, or after `timeout` seconds."""
        from distributed import wait

        try:
            done, not_done = wait(list(pending), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return set(), pending
        return set(done), set(not_done)

    def finished(self, fut) -> bool:
        return fut.status == "finished"

    def close(self, futures, cancel: bool = False):
        with hold_sigint(deliver=False):
            if cancel:  # the scheduler forgets the pending runs (a run already on a worker finishes there)
                try:
                    self.client.cancel(futures, force=True)
                except Exception:  # the scheduler may be gone; closing is what matters
                    pass
            try:
                self.client.close(timeout=self.CLOSE_TIMEOUT_S)
            except Exception:  # a timeout or a lost connection: the client is closed anyway
                pass


# --- the sweep directory -----------------------------------------------------------------------------

TABLE, SWEEP_FILE, BASE_FILE, RUN_INFO = "results.csv", "sweep.toml", "base.toml", "run.json"
KIND = "sweep"


def _read_table(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    if not path.exists():
        return [], []
    text = path.read_text()
    if text and not text.endswith("\n"):  # a row cut by an interruption: drop it
        text = text[: text.rfind("\n") + 1]
    reader = csv.DictReader(io.StringIO(text))
    return list(reader.fieldnames or []), list(reader)


def _table_text(columns: list[str], rows: list[dict[str, str]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(columns)
    for r in rows:
        writer.writerow([r.get(c, "") for c in columns])
    return buf.getvalue()


def _rewrite(path: Path, columns: list[str], rows: list[dict[str, str]]) -> None:
    atomic_write_text(path, _table_text(columns, rows))


def _toml(v: Any) -> str:
    """A TOML value; strings with every character TOML does not allow raw escaped."""
    if isinstance(v, str):
        out = []
        for ch in v:
            if ch in '"\\':
                out.append("\\" + ch)
            elif ord(ch) < 0x20 or ord(ch) == 0x7F:
                out.append(f"\\u{ord(ch):04x}")
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return _toml_value(v)


def _comment(text: str) -> str:
    return " ".join(str(text).splitlines())


def base_files(sweep: SweepConfig) -> list[str]:
    """The base scenario file(s) a sweep directory holds, relative to it."""
    if not sweep.multi_base:
        return [BASE_FILE]
    return [f"{BASES_DIR}/{label}.toml" for label, _ in sweep.bases]


def sweep_to_toml(sweep: SweepConfig, base: str = BASE_FILE) -> str:
    """The whole resolved sweep as a sweep file whose base is the scenario file `base` (beside it); with
    a base axis, whose bases are the files of ``base_files`` (beside it)."""
    origin = sweep.source or "a sweep given in Python"
    if sweep.multi_base:
        given = ", ".join(spec for _, spec in sweep.bases)
        lines = ["# The whole sweep as vphri ran it (written by vphri sweep). Its base scenarios are written out",
                 f"# in full in {BASES_DIR}/ beside this file. Rerun it with: vphri sweep {SWEEP_FILE} --out "
                 "NEW_DIRECTORY", f"# Read from: {_comment(origin)}; base scenarios given as: {_comment(given)}",
                 f"name = {_toml(sweep.name)}", f"description = {_toml(sweep.description)}"]
    else:
        lines = ["# The whole sweep as vphri ran it (written by vphri sweep). Its base scenario is written out in",
                 f"# full in {base} beside this file. Rerun it with: vphri sweep {SWEEP_FILE} --out NEW_DIRECTORY",
                 f"# Read from: {_comment(origin)}; base scenario given as: "
                 f"{_comment(sweep.base_spec or sweep.base)}",
                 f"name = {_toml(sweep.name)}", f"description = {_toml(sweep.description)}", f"base = {_toml(base)}"]
    lines.append(f"sampling = {_toml(sweep.sampling)}")
    if sweep.sampling == "random":
        lines += [f"samples = {sweep.samples}", f"seed = {sweep.seed}"]
    for ax in sweep.axes:
        lines += ["", "[[axis]]"]
        lines.append(f"key = {_toml(ax.keys[0])}" if len(ax.keys) == 1 else f"keys = {_toml(list(ax.keys))}")
        if ax.keys == (BASE_KEY,):
            lines.append(f"values = {_toml(base_files(sweep))}")
        elif ax.grid:
            lines[-1] = f"key = {_toml(GRID_KEY)}"
            lines.append("grid = { " + ", ".join(f"{g} = {_toml(list(v))}" for g, v in ax.grid) + " }")
        elif ax.values:
            lines.append(f"values = {_toml([v[0] if len(ax.keys) == 1 else list(v) for v in ax.values])}")
        else:
            lines += [f"low = {_toml(ax.low)}", f"high = {_toml(ax.high)}"]
    return "\n".join(lines) + "\n"


def _resolved_files(sweep: SweepConfig) -> tuple[str, dict[str, str]]:
    """(sweep.toml text, {base file: text}), each checked to read back as the sweep and base(s) that will
    run, so that rerunning sweep.toml is sure to give the same runs (ConfigError otherwise, before
    anything is written)."""
    from .scenario_io import scenario_to_toml

    cfgs = base_configs(sweep)
    specs = dict(sweep.bases) or {"": sweep.base_spec or sweep.base}
    base_texts = {rel: (f"# A base scenario of sweep {_comment(sweep.name)}, in full (given as "
                        f"{_comment(specs[label])}). Written by vphri sweep.\n" + scenario_to_toml(cfg))
                  for rel, (label, cfg) in zip(base_files(sweep), cfgs.items(), strict=True)}
    sweep_text = sweep_to_toml(sweep)
    try:
        backs = [scenario_from_dict(tomllib.loads(text)) for text in base_texts.values()]
        doc = tomllib.loads(sweep_text)
        if sweep.multi_base:  # the files written beside it hold `backs`
            next(ax for ax in doc["axis"] if ax.get("key") == BASE_KEY)["values"] = [s for _, s in sweep.bases]
        else:
            doc["base"] = sweep.base
        sweep_back = sweep_from_dict(doc)
    except (tomllib.TOMLDecodeError, VphriError) as exc:
        raise ConfigError(f"cannot write this sweep out in full ({exc}); nothing was run") from None
    if backs != list(cfgs.values()) or _identity(sweep_back) != _identity(sweep) or sweep_back.name != sweep.name:
        raise ConfigError("cannot write this sweep out in full: its sweep.toml or base.toml would not read back "
                          "equal; nothing was run")
    return sweep_text, base_texts


def _identity(sweep: SweepConfig) -> dict:
    """What decides a sweep's runs and results: its base scenario in full (but its name and
    description), its axes and its sampling."""
    base = {(f"{label}:{k}" if label else k): (list(v) if isinstance(v, tuple) else v)
            for label, cfg in base_configs(sweep).items() for k, v in flatten(cfg).items()
            if k not in ("name", "description")}
    axes = [{"keys": list(ax.keys), "values": [list(v) for v in ax.values], "low": ax.low, "high": ax.high,
             "grid": [[g, list(v)] for g, v in ax.grid]} for ax in sweep.axes]
    doc = {"base": base, "axes": axes, "sampling": sweep.sampling}
    if sweep.sampling == "random":
        doc.update(samples=sweep.samples, seed=sweep.seed)
    return json.loads(json.dumps(doc))  # tuples and lists alike


def _manifest(directory: Path) -> dict | None:
    """A directory's vphri manifest document, or None if it has no valid one."""
    if manifest_files(directory) is None:
        return None
    try:
        doc = json.loads((directory / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):  # pragma: no cover - manifest_files just read it
        return None
    return doc if isinstance(doc, dict) else None


def _record(out: Path, names) -> None:
    """List `names` (files vphri wrote into the sweep directory) in its manifest, beside the ones listed
    before. Only vphri's own files are listed: a file a user put there stays the user's."""
    from . import __version__

    listed = set(manifest_files(out) or []) | set(names)
    files = sorted(f for f in listed if (out / f).is_file())
    doc = {"written_by": "vphri_mj", "version": __version__, "kind": KIND, "files": files}
    atomic_write_text(out / MANIFEST, json.dumps(doc, indent=2) + "\n")


def _check_out(out: Path, sweep: SweepConfig) -> bool:
    """Refuse an --out that is not this sweep's own directory (ConfigError); True if it exists (resume)."""
    refuse_protected(out, "--out", "write a sweep into")
    for name in (TABLE, SWEEP_FILE, *base_files(sweep), RUN_INFO, MANIFEST):
        inside(out, out / name)
    if not out.exists():
        return False
    if not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    doc = _manifest(out)
    if doc is None:
        raise ConfigError(f"--out: refusing to write a sweep into {out}: it is not a directory vphri made for a "
                          f"sweep (no {MANIFEST}); it holds {shown(_contents(out))}. Choose a new directory "
                          "(vphri creates it)")
    if doc.get("kind") != KIND:
        raise ConfigError(f"--out: refusing to write a sweep into {out}: it is a vphri directory of kind "
                          f"{doc.get('kind')!r}, not a sweep directory; it holds {shown(_contents(out))}. "
                          "Choose a new directory")
    listed = set(doc.get("files", []))
    for name in (TABLE, SWEEP_FILE, *base_files(sweep), RUN_INFO):
        if ((out / name).exists() or (out / name).is_symlink()) and name not in listed:
            raise ConfigError(f"--out: refusing to resume the sweep in {out}: {name} is in the way (vphri did not "
                              f"write it: it is not listed in {MANIFEST}). Move it away or choose a new directory")
        if (out / name).is_symlink() or ((out / name).exists() and not (out / name).is_file()):
            raise ConfigError(f"--out: refusing to resume the sweep in {out}: {name} is not a regular file")
    try:
        stored = load_sweep(out / SWEEP_FILE)
        same = _identity(stored) == _identity(sweep)
    except VphriError as exc:
        raise ConfigError(f"--out: cannot resume the sweep in {out}: its {SWEEP_FILE} cannot be read ({exc}). "
                          "Choose a new directory") from None
    if not same:
        a, b = _identity(stored), _identity(sweep)
        what = next((f"base scenario key {k!r} ({b['base'].get(k)!r} here, {a['base'].get(k)!r} there)"
                     for k in sorted(set(a["base"]) | set(b["base"])) if a["base"].get(k) != b["base"].get(k)),
                    "axes or sampling")
        raise ConfigError(f"--out: {out} holds another sweep's results ({what} differ from {out / SWEEP_FILE}); "
                          "use another --out")
    return True


def _create(out: Path, texts: tuple[str, dict[str, str]], columns: list[str]) -> None:
    """Make the sweep directory all at once: sweep.toml, the base file(s), the table's header and the
    manifest are written into a temporary directory beside `out`, which then takes `out`'s name."""
    sweep_text, base_texts = texts
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        os.chmod(tmp, 0o777 & ~umask())
        for rel, text in base_texts.items():
            (tmp / rel).parent.mkdir(exist_ok=True)
            atomic_write_text(tmp / rel, text)
        atomic_write_text(tmp / SWEEP_FILE, sweep_text)
        atomic_write_text(tmp / TABLE, ",".join(columns) + "\n")
        _record(tmp, [*base_texts, SWEEP_FILE, TABLE])
        if out.exists() or out.is_symlink():
            raise ConfigError(f"--out: {out} appeared while the sweep was being set up; choose another directory")
        os.rename(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _sessions(out: Path) -> list:
    try:
        doc = json.loads((out / RUN_INFO).read_text(encoding="utf-8"))
        return list(doc["sessions"])
    except (OSError, ValueError, KeyError, TypeError):
        return []


def _write_run_info(out: Path, sweep: SweepConfig, sessions: list) -> None:
    doc = {"kind": "sweep", "sweep": sweep.name, "sweep_file": SWEEP_FILE, "sessions": sessions}
    atomic_write_text(out / RUN_INFO, json.dumps(doc, indent=2) + "\n")
    _record(out, [RUN_INFO])


def _write_report(sweep: SweepConfig, rows: list[dict], out: Path, log: Callable[[str], None]) -> dict:
    """The report (sweep_report.report) written into a temporary directory inside `out`, then moved
    file by file into `out`: a file vphri did not write is never replaced (its new version is skipped,
    with a message). Returns {name: path}."""
    from .sweep_report import report

    tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
    try:
        written = report(sweep, rows, tmp)
        listed = set(manifest_files(out) or [])
        moved, skipped = [], []
        files = sorted(p.relative_to(tmp).as_posix() for p in tmp.rglob("*") if p.is_file())
        targets = {rel: inside(out, out / rel) for rel in files}  # every path checked before any is written
        with hold_sigint():  # moved and listed in the manifest together
            for rel in files:
                target = out / rel
                if (target.exists() or target.is_symlink()) and rel not in listed:
                    skipped.append(rel)
                    continue
                targets[rel].parent.mkdir(parents=True, exist_ok=True)
                os.replace(tmp / rel, target)
                moved.append(rel)
            _record(out, moved)
        if skipped:
            log(f"sweep {sweep.name}: not replacing {', '.join(skipped)} in {out}: vphri did not write "
                f"{'it' if len(skipped) == 1 else 'them'} (move {'it' if len(skipped) == 1 else 'them'} away "
                "and rerun the sweep command to get the report's version)")
        out_paths = {}
        for name, p in written.items():
            rel = Path(p).resolve().relative_to(tmp.resolve()).as_posix()
            if rel in moved:
                out_paths[name] = str(out / rel)
        return out_paths
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# --- running -----------------------------------------------------------------------------------------

def run_sweep(sweep: SweepConfig, out: str | os.PathLike, workers: int | None = None, scheduler: str | None = None,
              max_runs: int | None = None, progress: Callable[[int, int], None] | None = None,
              log: Callable[[str], None] = print, command: list[str] | None = None) -> dict:
    """Run the missing runs of `sweep` into `out`/results.csv; returns a closing summary.

    Before anything runs or is written: every run's scenario is built and checked (``validate``), and
    `out` must be new (it is then made, with sweep.toml, base.toml and the table's header) or this
    sweep's own directory (resumed). A Ctrl-C at any moment ends the session within a few seconds
    (``summary["interrupted"]``): finished runs stay in the table, running ones are redone next time.
    A Ctrl-C before the directory exists raises KeyboardInterrupt (nothing was written)."""
    # The first Ctrl-C raises KeyboardInterrupt and later ones are only counted, so that the clean-up
    # after an interruption (stopping the workers, recording the session) is never cut short.
    with sigint_once() as intr:
        return _session(sweep, Path(out), workers, scheduler, max_runs, progress, log, command, intr)


def _session(sweep, out: Path, workers, scheduler, max_runs, progress, log, command, intr) -> dict:
    from .provenance import model_record, now, run_info

    plan = validate(sweep)
    param_keys = list(dict.fromkeys(k for _, p, _ in plan for k in p))
    extra = list(ROBOT_COLUMNS)  # every row names its robot (issue 20)
    columns = ["run_id", *param_keys, *extra, "status", "error", *METRICS]  # no timings: deterministic
    table_path = out / TABLE
    resume = _check_out(out, sweep)
    texts = None if resume else _resolved_files(sweep)
    if resume:
        header, existing = _read_table(table_path)
        if header and header != columns:
            raise ConfigError(f"{table_path} holds another sweep's results (columns differ); use another --out")
        planned = {rid: p for rid, p, _ in plan}
        for row in existing:
            expected = planned.get(row["run_id"])
            if expected is None or any(row.get(k) != _cell(v) for k, v in expected.items()):
                raise ConfigError(f"{table_path}: run {row['run_id']} was made with other parameters; use another "
                                  "--out")
    else:
        header, existing = [], []
    done = {row["run_id"] for row in existing}
    todo = [(rid, p, cfg) for rid, p, cfg in plan if rid not in done]
    if max_runs is not None:
        todo = todo[:max_runs]
    if intr.signalled:  # a Ctrl-C whose KeyboardInterrupt was swallowed (see SigintHold): nothing written yet
        raise KeyboardInterrupt

    t0 = time.perf_counter()
    session = run_info(started_at=now(), wall_time_s=0.0, forced=False, command=command, sweep=sweep.name,
                       workers=None if scheduler else (workers or _default_workers()), scheduler=scheduler,
                       max_runs=max_runs, runs_planned=len(plan), runs_done_before=len(existing),
                       runs_done=0, runs_failed=0, status="running",
                       robot_models={m: model_record(m) for m in sorted({cfg.model for _, _, cfg in plan})})
    previous = _sessions(out) if resume else []  # run.json keeps a record of every session
    counts: dict[str, Any] = {"done": 0, "failed": 0, "warnings": {}}  # warnings: message -> runs
    interrupted, finished, rows, report_paths, failure = False, False, [], {}, None
    try:
        if not resume:
            _create(out, texts, columns)
        else:
            text = table_path.read_text() if table_path.exists() else ""
            if not header or not text.endswith("\n"):
                _rewrite(table_path, columns, existing)  # no table or header, or a row cut by an interruption
            _record(out, [TABLE])
        _write_run_info(out, sweep, previous + [session])
        if todo:
            _execute(todo, columns, table_path, workers, scheduler, progress, counts)
        if intr.signalled:
            raise KeyboardInterrupt
        with hold_sigint():  # the final table is written whole (atomic_write_text) or not at all
            _, rows = _read_table(table_path)
            finished = len({r["run_id"] for r in rows}) == len(plan)
            if finished:
                _rewrite(table_path, columns, sorted(rows, key=lambda r: r["run_id"]))
        if finished:
            report_paths = _write_report(sweep, rows, out, log)
    except KeyboardInterrupt:
        if not (out / MANIFEST).exists():
            raise  # interrupted while the directory was being made: nothing was left behind
        interrupted = True
    except Exception as exc:
        if not (out / MANIFEST).exists():
            raise
        failure = exc
    with hold_sigint(deliver=False) as held:  # the session's record is written, whatever comes
        interrupted = interrupted or intr.signalled
        _, rows = _read_table(table_path)
        finished = len({r["run_id"] for r in rows}) == len(plan)
        seconds = time.perf_counter() - t0
        complete = finished and not interrupted
        session.update(wall_time_s=seconds, runs_done=counts["done"], runs_failed=counts["failed"],
                       status="interrupted" if interrupted else ("complete" if complete else "partial"))
        if failure is not None:
            session.update(status="failed", error=f"{type(failure).__name__}: {failure}")
        _write_run_info(out, sweep, previous + [session])
    if failure is not None:
        raise failure
    interrupted = interrupted or held.received or intr.signalled
    complete = finished and not interrupted
    summary = {"sweep": sweep.name, "runs": len(plan), "done_now": counts["done"], "failed_now": counts["failed"],
               "done_total": len(rows), "failed_total": sum(r["status"] != "ok" for r in rows),
               "complete": complete, "interrupted": interrupted, "seconds": seconds, "results": str(table_path)}
    if report_paths:
        summary["report"] = report_paths
    summary["warnings"] = dict(counts["warnings"])  # the runs' warnings: message -> runs (warning_lines)
    return summary


def _default_workers() -> int:
    from .parallel import default_workers

    return default_workers()


def _execute(todo, columns, table_path: Path, workers, scheduler, progress, counts: dict) -> None:
    """Run `todo` on the executor, appending each finished run to the table at once. While the runs
    go, Ctrl-C only sets a flag (``hold_sigint``), polled between results: a KeyboardInterrupt is never
    raised inside concurrent.futures' or Dask's own code (where it could leave a lock taken that their
    threads need). On Ctrl-C (or an error), keep the runs that finished but were not written yet, stop
    the executor within a bound, and raise KeyboardInterrupt. Counts go to `counts` as they grow."""
    executor = DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)
    futures: list = []
    written: set[str] = set()
    ok = False
    with table_path.open("a", newline="") as f, hold_sigint(deliver=False) as held:
        writer = csv.writer(f)

        def write(row):
            writer.writerow([_cell(row.get(c)) for c in columns])
            f.flush()
            os.fsync(f.fileno())
            written.add(row["run_id"])
            counts["done"] += 1
            counts["failed"] += row["status"] != "ok"
            for message in row.get("warnings") or ():
                counts["warnings"][message] = counts["warnings"].get(message, 0) + 1

        try:
            for item in todo:
                if held.received:
                    break
                futures.append(executor.submit(work_noting_warnings, item))
            order = {fut: i for i, fut in enumerate(futures)}
            pending = set(futures)
            while pending and not held.received:
                done, pending = executor.wait_some(pending, POLL_S)
                for fut in sorted(done, key=order.__getitem__):
                    try:
                        row = fut.result()
                    except Exception as exc:  # work() never raises: the worker itself was lost
                        raise SimulationError(
                            f"a sweep worker ended abruptly ({type(exc).__name__}: {exc}), e.g. killed or out of "
                            f"memory; the {counts['done']} runs finished so far are kept in {table_path}: run the "
                            "same command again to do the others") from None
                    write(row)
                    if progress:
                        progress(counts["done"], len(todo))
            ok = not held.received
        finally:
            if not ok:
                for fut in futures:  # finished while we were interrupted: keep them
                    try:
                        if executor.finished(fut):
                            row = fut.result()
                            if row["run_id"] not in written:
                                write(row)
                    except Exception:  # a lost future is a run to redo, nothing more
                        pass
            executor.close(futures, cancel=not ok)
    if not ok:
        raise KeyboardInterrupt


#: How often the loop looks for a Ctrl-C while it waits for runs [s] (results themselves come at once).
POLL_S = 0.2

"""A run's result: the recording, its summary metrics (analysis.summary), and writing them to disk atomically."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np

from ..core import provenance
from ..core.outputs import atomic_write, atomic_write_text
from ..robots import assets
from ..robots.program import task as program_task
from ..scenario.config import ScenarioConfig
from ..scenario.write import scenario_to_toml
from ..sim.recording import Recording
from . import contact_pressure as pressure_series
from .record import clean
from .summarize import FINAL_WINDOW, IMPACT_WINDOW, run_fields, summarize
from .summary import Summary

__all__ = ["FINAL_WINDOW", "IMPACT_WINDOW", "Result"]


class Result:
    """The recorded time series of a run (``result["q"]``) and its metrics (``summary_record``, typed;
    ``summary()``, the same as a dict)."""

    def __init__(self, cfg: ScenarioConfig, recording: Recording, spring_capacity: np.ndarray,
                 torque_limit: np.ndarray, impact: dict | None = None, parts: list[dict] | None = None,
                 failure: str | None = None, pressure: dict | None = None):
        self.config = cfg
        #: Each body part's contact area and peak pressure per step (analysis.contact_pressure.series; post-run
        #: columns of timeseries.csv, and result["<part>_peak_pressure"]).
        self.pressure = pressure or {}
        #: The SimulationError's message of a run that diverged (its recording stops there): an invalid run.
        self.failure = failure
        self.recording = recording
        self.spring_capacity = spring_capacity
        self.torque_limit = torque_limit
        self.impact = impact or {}
        #: Each body part's record (analysis.impact.body_parts), in the summary as ``body_parts``.
        self.parts = parts or []
        #: How the run was made (run.simulate fills it): start time, wall time, and the checks
        #: that ``force`` overrode. Written as run.json by ``save``.
        self.provenance: dict = {}
        self._summary: Summary | None = None  # summary_record's, made on its first use

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.recording:
            for column, _, values in pressure_series.columns(self.pressure):
                if column == name:
                    return values
        return self.recording[name]

    @property
    def t(self) -> np.ndarray:
        return self.recording["t"]

    @property
    def summary_record(self) -> Summary:
        """The run's metrics as a typed record (analysis.summary; analysis.summarize computes it), computed once,
        on first use. Where the run was made (``provenance``, which simulate fills after the Result is made, and
        a caller may replace) is read again at each use: a change of it changes those fields of the cached
        record, nothing else."""
        run = run_fields(self.provenance, self.config.timestep)
        cached = self._summary
        if cached is None:
            cached = summarize(self)
        elif any(getattr(cached, k) != v for k, v in run.items()):
            cached = dataclasses.replace(cached, **run)
        self._summary = cached
        return cached

    def summary(self) -> dict:
        """Metrics of the run (JSON-ready; None where a quantity does not exist): summary.json, the typed
        ``summary_record`` as a dict (a new one at each call: changing it changes nothing else)."""
        return self.summary_record.to_dict()

    def save(self, directory: str | os.PathLike) -> Path:
        """Write into `directory`, each file atomically: timeseries.csv (units in the header),
        summary.json, scenario.toml (the whole resolved scenario: ``vphri run DIR/scenario.toml``
        reproduces summary.json) and run.json (what produced it: versions, platform, command, times)."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        cols = self.recording.columns() + pressure_series.columns(self.pressure)  # post-run columns last
        header = ",".join(f"{name} [{unit}]" for name, unit, _ in cols)
        table = np.column_stack([c for _, _, c in cols]) if cols else np.zeros((0, 0))
        atomic_write(directory / "timeseries.csv",
                     lambda f: np.savetxt(f, table, delimiter=",", header=header, comments="", fmt="%.9g"))
        atomic_write_text(directory / "summary.json", json.dumps(self.summary(), indent=2) + "\n")
        atomic_write_text(directory / "scenario.toml", scenario_to_toml(self.config, provenance=True))
        info = provenance.run_info(started_at=self.provenance.get("started_at", provenance.now()),
                                   wall_time_s=self.provenance.get("wall_time_s", 0.0),
                                   forced=self.provenance.get("forced", False),
                                   checks_overridden=list(self.provenance.get("checks_overridden", [])),
                                   scenario=self.config.name, case=self.config.case,
                                   robot_model=assets.model_record(self.config.robot.model),
                                   **program_provenance(self.config))
        atomic_write_text(directory / "run.json", json.dumps(clean(info), indent=2) + "\n")
        return directory


def program_provenance(cfg) -> dict:
    """{"program": robots.program.task.record} of a robot program task (its file and SHA-256); {} for any other."""
    task = getattr(cfg, "task", None)
    if task is None or task.program is None:
        return {}
    return {"program": program_task.record(task.program)}

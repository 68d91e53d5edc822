"""A robot program alone as a scenario (``vphri run pick.script --robot ur5e``): the program's moves from the
robot's home keyframe, the scenario's defaults for everything else."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..core.errors import ConfigError
from ..robots.derive import home as robot_home
from ..robots.registry import robot
from . import config as C
from .fields import DEFAULT_ROBOT
from .toml import resolve_program, scenario_from_dict


def program_scenario(script: str | Path, robot_name: str | None = None,
                     overrides: dict[str, Any] | None = None) -> C.ScenarioConfig:
    """A robot program alone (``vphri run pick.script``): the program from the robot's home keyframe
    (robots.derive.home) on `robot_name` (default: the package's default robot), everything else the scenario's
    defaults (case B, the robot's bundled scene), no body part and no wall (free motion); `overrides` as --set."""
    path = Path(script)
    name = robot_name or DEFAULT_ROBOT
    if name.endswith(".xml"):  # a robot's own MJCF, from here
        name = str(Path(name).expanduser().resolve())
    stem = "".join(c if c.isalnum() or c in "-_." else "-" for c in path.stem) or "program"
    doc: dict[str, Any] = {"name": stem, "description": f"the robot program {path.name} alone on the {name}",
                           "task": {"home": list(robot_home(robot(name))), "program": str(path)},
                           "robot": {"model": name}, "wall": {"enabled": False}}
    try:
        for key, value in (overrides or {}).items():
            section, _, field_name = key.rpartition(".")
            target = doc.setdefault(section, {}) if section else doc
            if not isinstance(target, dict):
                raise ConfigError(f"--set {key}: [{section}] is not a table")
            target[field_name] = value
        resolve_program(doc, Path.cwd())
        return scenario_from_dict(doc)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None

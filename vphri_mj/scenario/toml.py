"""Scenario files: TOML (the standard library's tomllib) to ScenarioConfig and back.

Loading is strict: an unknown key is rejected with the closest valid one, a wrong type or an
out-of-range value with the file, the dotted key, the value and what is allowed. Presets are TOML
files shipped in vphri_mj/presets/ and go through the same loader as a user's file.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import tomllib
from pathlib import Path
from typing import Any

from ..core.errors import ConfigError, unknown_name
from ..human.covers import parse_covers
from ..human.surfaces import parse_surfaces
from ..robots.assets import robot_names
from . import config as C
from . import parts as scenario_parts

PRESET_DIR = Path(__file__).resolve().parents[1] / "presets"

#: TOML table -> config class.
SECTIONS: dict[str, type] = {
    "trajectory": C.TrajectoryConfig,
    "robot": C.RobotConfig,
    "joint": C.JointConfig,
    "controller": C.ControllerConfig,
    "wall": scenario_parts.WallConfig,
    "detection": C.DetectionConfig,
    "sensors": C.SensorConfig,
    "task": C.TaskConfig,
    "validity": C.ValidityConfig,
    "safety": C.SafetyConfig,
}
TOP_LEVEL = ("name", "description", "case", "duration", "timestep", "model")
#: The array of tables of more body parts ([[body]], each a BodyConfig); dotted keys `body.<name>.<key>`.
BODY = "body"
#: The array of tables of soft covers on robot links ([[cover]], human.covers.parse_covers; errors name
#: cover.<n>.<key>, n counting the tables from 1).
COVER = "cover"
#: The array of tables of robot contact surfaces ([[surface]], human.surfaces.parse_surfaces); errors
#: name `surface.<n>.<key>`, n counting the tables from 1.
SURFACE = "surface"
#: Fields that exist only in Python (not in files).
PYTHON_ONLY = {("joint", "custom")}


def preset_names() -> list[str]:
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def preset_path(name: str) -> Path:
    if name not in preset_names():  # a name, never a path into or out of the preset folder
        raise unknown_name("preset", name, preset_names())
    return PRESET_DIR / f"{name}.toml"


def is_file_spec(spec: str | Path) -> bool:
    """Whether a scenario argument names a file (rather than a preset)."""
    path = Path(spec)
    try:
        exists = path.exists()
    except OSError:  # a name the system cannot even look up (too long): not a file here
        exists = False
    return path.suffix == ".toml" or exists or "/" in str(spec) or "\\" in str(spec)


def load_scenario(spec: str | Path, overrides: dict[str, Any] | None = None) -> C.ScenarioConfig:
    """A preset name or a TOML file path, with optional dotted-key overrides (``--set``)."""
    if is_file_spec(spec):
        return load_scenario_file(Path(spec), overrides)
    return load_scenario_file(preset_path(str(spec)), overrides)


def dotted_keys() -> list[str]:
    """Every key a scenario file can set, dotted as `vphri preset` prints them."""
    keys = list(TOP_LEVEL)
    for section, cls in SECTIONS.items():
        keys += [f"{section}.{f.name}" for f in dataclasses.fields(cls) if (section, f.name) not in PYTHON_ONLY]
    return keys


def body_key(key: str) -> tuple[str, str] | None:
    """(name, field) of a dotted key `body.<name>.<field>` of a [[body]] table; None for other keys."""
    parts = key.split(".")
    if len(parts) == 3 and parts[0] == BODY and parts[2] in _fields(scenario_parts.BodyConfig) and parts[2] != "name":
        return parts[1], parts[2]
    return None


#: The arrays of tables a scenario file can hold: `--set` replaces one whole (``cover=[{...}, {...}]``) or sets a
#: key of one of its tables (``body.<name>.<key>``; ``cover.<n>.<key>`` and ``surface.<n>.<key>``, n from 1).
ARRAYS = (BODY, COVER, SURFACE)


def item_key(key: str) -> tuple[str, int, str] | None:
    """(array, n, field) of a dotted key `cover.<n>.<field>` or `surface.<n>.<field>` (n counting the tables
    from 1, as their errors do); None for other keys."""
    parts = key.split(".")
    if len(parts) == 3 and parts[0] in (COVER, SURFACE) and parts[1].isdigit() and int(parts[1]) >= 1 and parts[2]:
        return parts[0], int(parts[1]), parts[2]
    return None


def parse_set(items: list[str] | None) -> dict[str, Any]:
    """``KEY=VALUE`` strings (``vphri run --set``) as {dotted key: value}, the value parsed as TOML
    (``0.5``, ``[1, 2, 3]``, ``true``, ``"text"``, ``[{links = ["wrist_3_link"], thickness_mm = 5}]``); a bare
    word such as ``A`` or ``hand`` is taken as a string. Every table a file can hold is reached: a key of a
    table (``wall.damping``), a whole array of tables (``cover``, ``surface``, ``body``) and a key of one of its
    tables (``body.<name>.<key>``, ``cover.<n>.<key>``, ``surface.<n>.<key>``). Unknown keys are refused with
    the closest valid one."""
    out: dict[str, Any] = {}
    valid = dotted_keys() + list(ARRAYS)
    for item in items or []:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. --set wall.damping=40")
        if key not in valid and body_key(key) is None and item_key(key) is None:
            raise ConfigError(f"--set {key}: unknown key{_closest(key, valid)} (valid keys: `vphri preset NAME` "
                              "prints them; a whole array of tables: body, cover, surface, e.g. --set "
                              "'cover=[{links = [\"wrist_3_link\"], thickness_mm = 5, shore_a = 30, material = "
                              "\"solid\"}]'; a key of one of its tables: body.<name>.<key>, cover.<n>.<key>, "
                              "surface.<n>.<key>, n from 1)")
        text = text.strip()
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            if not text or not re.fullmatch(r"[^\[\]{}\"'=,\s]+", text):
                raise ConfigError(f"--set {key}: {text!r} is not a TOML value (numbers, [lists], true/false, "
                                  '"strings")') from None
            value = text  # a bare word: a string
        out[key] = value
    return out


def _resolve_model(doc: dict[str, Any], base_dir: Path) -> None:
    """A model given as a file path (robot.model, or the top-level `model` of older files) is read
    relative to the scenario file; the error names the resolved path. A bundled name ('ur5e', or a
    robot's file 'ur3/ur3') is left as it is."""
    robot = doc.get("robot")
    for key, table in (("model", doc), ("robot.model", robot if isinstance(robot, dict) else {})):
        model = table.get("model")
        if not isinstance(model, str) or not (model.endswith(".xml") or "\\" in model or
                                              ("/" in model and model.split("/")[0] not in _robot_folders())):
            continue
        if any(ord(c) < 32 for c in model):
            raise ConfigError(f"{key}: {model!r} is not a file path (it holds control characters)")
        try:
            path = Path(model).expanduser()
            resolved = (path if path.is_absolute() else base_dir / path).resolve()
            found = resolved.is_file()
        except (OSError, RuntimeError, ValueError) as exc:
            raise ConfigError(f"{key}: {model!r} is not a usable file path ({exc})") from None
        if not found:
            raise ConfigError(f"{key}: the MJCF file {model!r} does not exist (resolved to {resolved}, relative to "
                              "the scenario file's folder)")
        table["model"] = str(resolved)


def resolve_program(doc: dict[str, Any], base_dir: Path) -> None:
    """task.program, a file path, is read relative to the scenario file (robots.program.task says if it is not
    there)."""
    task = doc.get("task")
    program = task.get("program") if isinstance(task, dict) else None
    if isinstance(program, str) and program.strip() and not any(ord(c) < 32 for c in program):
        path = Path(program).expanduser()
        task["program"] = str(path if path.is_absolute() else (base_dir / path).resolve())


def _robot_folders() -> list[str]:
    return robot_names()


def load_scenario_file(path: str | Path, overrides: dict[str, Any] | None = None) -> C.ScenarioConfig:
    path = Path(path)
    try:
        found = path.is_file()
    except OSError as exc:
        raise ConfigError(f"{path}: not a usable scenario file path ({exc.strerror})") from None
    if not found:
        raise ConfigError(f"{path}: scenario file does not exist")
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    try:
        for key, value in (overrides or {}).items():
            if body_key(key) is not None:
                _set_body(doc, key, value)
                continue
            if item_key(key) is not None:
                _set_item(doc, key, value)
                continue
            if key in ARRAYS and not (isinstance(value, list) and all(isinstance(t, dict) for t in value)):
                raise ConfigError(f"--set {key}: expected an array of tables, e.g. {key}=[{{...}}, {{...}}] "
                                  f"(each {{...}} one [[{key}]] table, an inline table), got {value!r}")
            section, _, name = key.rpartition(".")
            target = doc.setdefault(section, {}) if section else doc
            if not isinstance(target, dict):
                raise ConfigError(f"--set {key}: [{section}] is not a table in the file")
            target[name] = value
        _resolve_model(doc, path.resolve().parent)
        resolve_program(doc, path.resolve().parent)
        return scenario_from_dict(doc)
    except ConfigError as exc:
        message = str(exc)
        key = _set_of(message.partition(": ")[0], overrides or {})
        if key is not None:  # the user's --set, not the file: name it so
            where = f"the preset {path.stem}" if path.resolve().parent == PRESET_DIR.resolve() else str(path)
            raise ConfigError(f"--set {key}={overrides[key]!r} on {where}: {message}") from None
        raise ConfigError(f"{path}: {message}") from None


def _set_of(where: str, overrides: dict[str, Any]) -> str | None:
    """The --set key a message's dotted key comes from: that key (wall.euler[0]: wall.euler), or the array of
    tables it set whole (cover.1.links: cover), or the table's key it set (cover.1.links); None: the file's."""
    key = re.sub(r"\[\d+\]$", "", where)
    if key in overrides:
        return key
    head = key.split(".")[0].split("[")[0]
    return head if head in ARRAYS and head in overrides else None


def _set_item(doc: dict[str, Any], key: str, value: Any) -> None:
    """--set cover.<n>.<field>=VALUE (or surface.<n>...) on the file's n-th such table, counting from 1."""
    array, n, field = item_key(key)  # type: ignore[misc]
    tables = doc.get(array, [])
    count = len(tables) if isinstance(tables, list) else 0
    if not 1 <= n <= count:
        raise ConfigError(f"--set {key}: the scenario has {count} [[{array}]] table{'' if count == 1 else 's'}"
                          f"{f' ({array}.1 to {array}.{count})' if count > 1 else f' ({array}.1)' if count else ''};"
                          f" add one with --set '{array}=[{{...}}]' (the whole array)")
    tables[n - 1][field] = value


def _set_body(doc: dict[str, Any], key: str, value: Any) -> None:
    """--set body.<name>.<field>=VALUE on the file's [[body]] table of that name."""
    name, field = body_key(key)  # type: ignore[misc]
    tables = doc.get(BODY, [])
    found = [t for t in tables if isinstance(t, dict) and t.get("name") == name] if isinstance(tables, list) else []
    if not found:
        names = [t.get("name") for t in tables if isinstance(t, dict)] if isinstance(tables, list) else []
        raise ConfigError(f"--set {key}: the scenario has no [[body]] named {name!r} (its body parts: "
                          f"{', '.join(map(repr, names)) or 'none'})")
    found[0][field] = value


def _fields(cls) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls)}


def _closest(key: str, valid) -> str:
    close = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    return f"; did you mean {close[0]!r}?" if close else ""


def _check_type(where: str, value: Any, annotation: Any) -> Any:
    """Check a TOML value against a field annotation (as a string from `from __future__ import annotations`)."""
    ann = annotation if isinstance(annotation, str) else str(annotation)
    if ann.startswith("tuple[tuple"):  # a list of lists of numbers (task.waypoints, task.joints)
        number = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)  # noqa: E731
        if not isinstance(value, list) or not value or not all(
                isinstance(row, (list, tuple)) and all(number(v) for v in row) for row in value):
            raise ConfigError(f"{where}: expected a list of lists of numbers, got {value!r}")
        return tuple(tuple(float(v) for v in row) for row in value)
    if ann.startswith("tuple[str"):
        if not isinstance(value, list) or not value or not all(isinstance(v, str) and v for v in value):
            raise ConfigError(f"{where}: expected a list of names, got {value!r}")
        return tuple(value)
    if ann.startswith("tuple") and isinstance(value, (int, float)) and not isinstance(value, bool) and \
            ann.endswith("| float"):
        return float(value)  # one number for every joint
    if ann.startswith("tuple"):
        if not isinstance(value, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                  for v in value):
            raise ConfigError(f"{where}: expected a list of numbers, got {value!r}")
        return tuple(float(v) for v in value)
    if ann == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if ann == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected a whole number, got {value!r}")
        return value
    if ann == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if ann == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def scenario_from_dict(doc: dict[str, Any]) -> C.ScenarioConfig:
    """Build and validate a ScenarioConfig from a nested dict (a parsed TOML document)."""
    valid_top = set(TOP_LEVEL) | set(SECTIONS) | {BODY, COVER, SURFACE}
    for key in doc:
        if key not in valid_top:
            raise ConfigError(f"unknown key {key!r}{_closest(key, valid_top)} (valid: {', '.join(sorted(valid_top))})")
    top_fields = _fields(C.ScenarioConfig)
    kwargs: dict[str, Any] = {}
    for key in TOP_LEVEL:
        if key in doc:
            kwargs[key] = _check_type(key, doc[key], top_fields[key].type.replace(" | None", ""))
    if "trajectory" not in doc and "task" not in doc:
        raise ConfigError("missing table [trajectory] (needs at least q0 and qf) or [task] (home and waypoints, or "
                          "home and program)")
    if "trajectory" in doc and "task" in doc:
        raise ConfigError("[trajectory] and [task] both given: a scenario moves by one of them (a task's trajectory "
                          "is derived from it); delete one")
    for section, cls in SECTIONS.items():
        if section not in doc:
            continue
        table = doc[section]
        if not isinstance(table, dict):
            raise ConfigError(f"{section}: expected a table [{section}], got {table!r}")
        fields = {k: f for k, f in _fields(cls).items() if (section, k) not in PYTHON_ONLY}
        for key in table:
            if key not in fields:
                hint = (f"; '{key}' is a top-level key: keys after a [table] header belong to that table, "
                        "so put it above the first table" if key in valid_top else _closest(key, fields))
                raise ConfigError(f"unknown key '{section}.{key}'{hint} (valid in [{section}]: {', '.join(fields)})")
        values = {k: _check_type(f"{section}.{k}", v, fields[k].type.replace(" | None", "")) for k, v in table.items()}
        if section == "joint" and "rotor_inertia" in table:
            values["rotor_inertia"] = _check_type("joint.rotor_inertia", table["rotor_inertia"], "tuple")
        if section == "trajectory":
            for req in ("q0", "qf"):
                if req not in values:
                    raise ConfigError(f"trajectory.{req}: missing (one angle per joint of the robot [rad])")
        if section == "task":
            for req, what in (("home", "one angle per joint of the robot [rad]"),
                              ("waypoints", "a list of flange positions [x, y, z] in the world frame [m], or "
                                            "task.program, a robot program")):
                if req not in values and not (req == "waypoints" and "program" in values):
                    raise ConfigError(f"task.{req}: missing ({what})")
        try:
            kwargs[section] = cls(**values)
        except TypeError as exc:  # pragma: no cover - guarded by the key checks above
            raise ConfigError(f"[{section}]: {exc}") from None
    if BODY in doc:
        kwargs["bodies"] = _bodies(doc[BODY])
    if COVER in doc:
        kwargs["covers"] = parse_covers(doc[COVER])
    if SURFACE in doc:
        kwargs["surface"] = parse_surfaces(doc[SURFACE])
    if "wall" in kwargs:
        scenario_parts.check_metres("wall", kwargs["wall"])
    for body in kwargs.get("bodies", ()):
        scenario_parts.check_metres(f"body.{body.name}", body)
    return C.ScenarioConfig(**kwargs)


def _bodies(tables: Any) -> tuple[scenario_parts.BodyConfig, ...]:
    """The [[body]] tables, each checked like [wall] (errors name body.<name>.<key>, or body[i])."""
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise ConfigError(f"body: expected [[body]] tables (an array of tables), got {tables!r}")
    fields = _fields(scenario_parts.BodyConfig)
    out = []
    for i, table in enumerate(tables):
        where = f"body.{table['name']}" if isinstance(table.get("name"), str) and table["name"] else f"body[{i}]"
        for key in table:
            if key not in fields:
                raise ConfigError(f"unknown key '{where}.{key}'{_closest(key, fields)} (valid in [[body]]: "
                                  f"{', '.join(fields)})")
        values = {k: _check_type(f"{where}.{k}", v, fields[k].type.replace(" | None", "")) for k, v in table.items()}
        out.append(scenario_parts.BodyConfig(**values))
    return tuple(out)


